#!/usr/bin/env bash
# Runs the pipeline headless on a bag and reports the video it wrote.
#   scripts/fiv_run_demo.sh BAG OUTPUT_DIR BUILD_DIR [extra roslaunch args, e.g. video_name:=composite]
# BUILD_DIR: a build folder, or a devel / install space (catkin_make install, cmake --install).
# Sources BUILD/devel/setup.bash (or BUILD/setup.bash), runs `roslaunch fluid_in_video pipeline.launch bag:=BAG
# output_dir:=OUTPUT gui:=false` (offline lockstep: every pair, the launch ends with the bag),
# shows the player's progress while it runs and the run summary at the end, then checks the video
# exists and prints its frame count (ffprobe) and path. Exit status 1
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
# A build folder (BUILD/devel/setup.bash), or a devel or install space (BUILD/setup.bash).
SETUP=$BUILD/devel/setup.bash
[ -f "$SETUP" ] || SETUP=$BUILD/setup.bash
if [ ! -f "$SETUP" ]; then
  echo "run_demo: neither $BUILD/devel/setup.bash nor $BUILD/setup.bash found: build first (scripts/build.sh)" >&2
  exit 1
fi
set +u  # setup.bash is not -u clean
# shellcheck disable=SC1090
source "$SETUP"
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
rm -f "$OUTPUT/summary.txt"
# The whole log to $LOG; the player's progress (frame i/N, fps, ETA every few seconds), errors and
# the video writer's lines to the terminal as they come.
roslaunch -p "$PORT" fluid_in_video pipeline.launch bag:="$BAG" output_dir:="$OUTPUT" gui:=false "$@" 2>&1 |
  tee "$LOG" | sed -u 's/\x1b\[[0-9;]*m//g' |
  grep --line-buffered -E "fiv_lockstep_player: (frame [0-9]+/|done|[0-9]+ frames from)|video_writer\]|ERROR|FATAL"
rc=${PIPESTATUS[0]}
elapsed=$SECONDS
if [ -s "$OUTPUT/summary.txt" ]; then
  echo "run_demo: summary ($OUTPUT/summary.txt)"
  cat "$OUTPUT/summary.txt"
fi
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
