#!/usr/bin/env bash
# Installs what is missing and builds the package out of source into BUILD (default build/).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
JOBS=${JOBS:-$(nproc)}
# Debian's ROS must run with the system python, whatever a user's PATH puts first.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
bash scripts/install_deps.sh
first_configure=0
if [ ! -f "$BUILD/Makefile" ]; then
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3
  first_configure=1
fi
cmake --build "$BUILD" -- -j"$JOBS"
# catkin caches the test environment's PYTHONPATH at configure time, before the generated
# message modules exist: configure once more after the first build so Python tests find them.
if [ "$first_configure" = 1 ]; then
  cmake "$BUILD" > /dev/null
fi
