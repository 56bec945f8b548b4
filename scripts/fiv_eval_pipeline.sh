#!/usr/bin/env bash
# End-to-end scoring of one synthetic scene (docs/evaluation.md): runs
# launch/record_pipeline.launch on the input bag (a master of its own on a free port), then
# fiv_score_pipeline against the ground-truth bag.
#
#   scripts/fiv_eval_pipeline.sh BUILD NAME INPUT.bag GT.bag OUT_DIR [pipeline.launch arg:=value ...]
#
# OUT_DIR gets pipeline_outputs.bag, composite.mp4, stats.md, launch.log, summary.txt (key value),
# frames.csv (per frame) and report.md (the tables of docs/evaluation.md). Exit status: the scorer's.
set -euo pipefail
if [ $# -lt 5 ]; then
  sed -n '2,10p' "$0" >&2
  exit 2
fi
BUILD=$(cd "$1" && pwd); NAME=$2; INPUT=$(realpath "$3"); GT=$(realpath "$4"); OUT=$5
shift 5
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
export PATH=/usr/bin:/bin:$PATH
set +u
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
PORT=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://localhost:$PORT
rm -f "$OUT/pipeline_outputs.bag"
start=$(date +%s)
roslaunch -p "$PORT" fluid_in_video record_pipeline.launch bag:="$INPUT" output_dir:="$OUT" "$@" > "$OUT/launch.log" 2>&1
echo "fiv_eval_pipeline: $NAME: pipeline.launch took $(( $(date +%s) - start )) s"
if [ ! -f "$OUT/pipeline_outputs.bag" ]; then
  echo "fiv_eval_pipeline: $NAME: no recording (see $OUT/launch.log)" >&2
  exit 1
fi
# The scorer reads the recording under the launch's ns:= and camera:= (record_pipeline.launch).
NAMES=()
for a in "$@"; do
  case "$a" in ns:=*) NAMES+=(--ns "${a#ns:=}");; camera:=*) NAMES+=(--camera "${a#camera:=}");; esac
done
"$BUILD/devel/lib/fluid_in_video/fiv_score_pipeline" --recorded "$OUT/pipeline_outputs.bag" --gt "$GT" --name "$NAME" \
  --summary "$OUT/summary.txt" --csv "$OUT/frames.csv" --markdown "$OUT/report.md" ${NAMES[@]+"${NAMES[@]}"}
