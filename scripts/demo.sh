#!/usr/bin/env bash
# The README's first command: install, build, replay the sample bag through the whole
# pipeline headless, write OUTPUT/composite.mp4. Usage: scripts/demo.sh [BAG] [OUTPUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
BAG=${1:-$PWD/bags/walker.bag}
OUTPUT=${2:-$PWD/output}
bash scripts/build.sh
bash scripts/fiv_run_demo.sh "$BAG" "$OUTPUT" "${BUILD:-build}"
