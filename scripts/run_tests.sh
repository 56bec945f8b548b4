#!/usr/bin/env bash
# Runs every test of a built tree; the last line printed is ctest's summary.
set -uo pipefail
BUILD=${1:-build}
export PATH=/usr/bin:/bin:$PATH
# shellcheck disable=SC1091
set +u
source "$BUILD/devel/setup.bash"
set -u
cd "$BUILD"
# rostest starts its own master on a random port: tests may run two at a time.
ctest --output-on-failure -j2 > ctest.log 2>&1
rc=$?
# Failures in full, then the summary as the very last line.
grep -vE "^\s*$" ctest.log | grep -vE "tests passed|tests failed out of" | tail -n 200
grep -E "tests passed|tests failed out of" ctest.log | tail -n 1
exit $rc
