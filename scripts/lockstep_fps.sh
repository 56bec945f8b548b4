#!/usr/bin/env bash
# Lockstep frame rate of pipeline.launch on a bag, for one or more builds in turn (a same-run
# ratio: run it under `flock /work/tools/bench.lock` on a shared machine).
#   scripts/lockstep_fps.sh BAG RUNS BUILD_DIR [BUILD_DIR ...] [-- roslaunch args]
# For each run and build (interleaved): frames played / wall seconds from the player's first
# frame to its "done" line (start-up excluded), from the launch log.
set -uo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 BAG RUNS BUILD_DIR [BUILD_DIR ...] [-- roslaunch args]" >&2
  exit 2
fi
BAG=$(realpath "$1"); RUNS=$2; shift 2
BUILDS=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do BUILDS+=("$(realpath "$1")"); shift; done
[ $# -gt 0 ] && shift
export PATH=/usr/bin:/bin:$PATH
OUT=$(mktemp -d)
for run in $(seq 1 "$RUNS"); do
  for b in "${BUILDS[@]}"; do
    PORT=$((20000 + RANDOM % 20000))
    LOG=$OUT/run.log
    (set +u; source "$b/devel/setup.bash"; export ROS_MASTER_URI=http://localhost:$PORT
     roslaunch -p "$PORT" fluid_in_video pipeline.launch bag:="$BAG" output_dir:="$OUT/video" "$@" > "$LOG" 2>&1)
    rc=$?
    # [ INFO] [WALL, SIM]: fiv_lockstep_player: ... lines
    t0=$(grep -m1 "fiv_lockstep_player: [0-9]* frames from" "$LOG" | sed -E 's/.*\[ *INFO\] \[([0-9.]+).*/\1/')
    t1=$(grep -m1 "fiv_lockstep_player: done" "$LOG" | sed -E 's/.*\[ *INFO\] \[([0-9.]+).*/\1/')
    n=$(grep -m1 "fiv_lockstep_player: done" "$LOG" | sed -E 's/.*done, ([0-9]+) of.*/\1/')
    if [ -z "$t0" ] || [ -z "$t1" ] || [ -z "$n" ]; then
      echo "run $run $b: no player timing (rc $rc), log kept in $LOG" >&2
      exit 1
    fi
    awk -v b="$b" -v r="$run" -v n="$n" -v t0="$t0" -v t1="$t1" \
      'BEGIN { printf "run %s  %-45s %3d frames  %7.1f s  %.3f fps\n", r, b, n, t1 - t0, n / (t1 - t0) }'
  done
done
rm -rf "$OUT"
