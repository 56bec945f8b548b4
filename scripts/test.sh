#!/usr/bin/env bash
# The README's second command: install, build, run every test. Last line: ctest's summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cmake --build "${BUILD:-build}" --target tests -- -j"${JOBS:-$(nproc)}"
bash scripts/run_tests.sh "${BUILD:-build}"
