#!/usr/bin/env bash
# Runs the pipeline headless on a bag and reports the video it wrote.
#   scripts/run_demo.sh BAG OUTPUT_DIR BUILD_DIR [extra roslaunch args, e.g. video_name:=composite]
# Sources BUILD/devel/setup.bash, runs `roslaunch fluid_in_video pipeline.launch bag:=BAG
# output_dir:=OUTPUT gui:=false` (offline lockstep: every pair, the launch ends with the bag),
# then checks the video exists and prints its frame count (ffprobe) and path. Exit status 1
# when the bag is missing, the launch fails or no video with at least one frame was written.
set -uo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 BAG OUTPUT_DIR BUILD_DIR [roslaunch args...]" >&2
  exit 2
fi
BAG=$(realpath -m "$1")
OUTPUT=$(realpath -m "$2")
BUILD=$(realpath -m "$3")
shift 3
export PATH=/usr/bin:/bin:$PATH   # Debian's ROS needs the system python

if [ ! -f "$BAG" ]; then
  echo "run_demo: no bag at $BAG (make one with fiv_synth or fiv_make_bag)" >&2
  exit 1
fi
if [ ! -f "$BUILD/devel/setup.bash" ]; then
  echo "run_demo: $BUILD/devel/setup.bash not found: build first (scripts/build.sh)" >&2
  exit 1
fi
set +u  # setup.bash is not -u clean
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
mkdir -p "$OUTPUT"

# Which video: video_name:=... among the extra args, else the launch default.
NAME=composite
for a in "$@"; do
  case "$a" in video_name:=*) NAME=${a#video_name:=} ;; esac
done
VIDEO="$OUTPUT/$NAME.mp4"
rm -f "$VIDEO"

# A private master port, so a running roscore or another run does not interfere.
PORT=$((20000 + RANDOM % 20000))
export ROS_MASTER_URI=http://localhost:$PORT
LOG="$OUTPUT/pipeline.log"
echo "run_demo: roslaunch fluid_in_video pipeline.launch bag:=$BAG output_dir:=$OUTPUT gui:=false $* (log: $LOG)"
SECONDS=0
roslaunch -p "$PORT" fluid_in_video pipeline.launch bag:="$BAG" output_dir:="$OUTPUT" gui:=false "$@" > "$LOG" 2>&1
rc=$?
elapsed=$SECONDS
grep -E "fiv stats|fiv_lockstep_player: done|video_writer\]|ERROR|FATAL" "$LOG" | sed 's/\x1b\[[0-9;]*m//g' | tail -n 20
if [ $rc -ne 0 ]; then
  echo "run_demo: roslaunch failed (exit $rc), see $LOG" >&2
  exit 1
fi
if [ ! -s "$VIDEO" ]; then
  echo "run_demo: no video written at $VIDEO, see $LOG" >&2
  exit 1
fi
FRAMES=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$VIDEO")
if ! [[ "$FRAMES" =~ ^[0-9]+$ ]] || [ "$FRAMES" -lt 1 ]; then
  echo "run_demo: $VIDEO is not a readable video (ffprobe: '$FRAMES')" >&2
  exit 1
fi
echo "run_demo: $FRAMES frames in $VIDEO (pipeline ${elapsed} s)"
