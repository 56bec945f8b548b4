#!/usr/bin/env bash
# The end-to-end table of docs/evaluation.md: scripts/fiv_eval_pipeline.sh on the two sample bags
# and the three lamp scenes, one after the other (each pipeline run uses both cores).
#
#   scripts/fiv_eval_all.sh BUILD OUT_ROOT [pipeline.launch arg:=value ...]
#
# Makes the ground-truth and lamp-scene bags first (make fiv_synthetic_gt fiv_eval_bags), leaves
# OUT_ROOT/<scene>/ (see fiv_eval_pipeline.sh), OUT_ROOT/report.md (every scene's tables) and
# OUT_ROOT/tables.md (the cross-scene tables and the issue's targets: scripts/fiv_eval_table.py).
set -uo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,9p' "$0" >&2
  exit 2
fi
BUILD=$(cd "$1" && pwd); OUT=$2
shift 2
HERE=$(cd "$(dirname "$0")" && pwd)
make -C "$BUILD" -j2 fiv_score_pipeline fiv_synthetic_gt fiv_eval_bags > /dev/null || exit 1
mkdir -p "$OUT"
rc=0
: > "$OUT/report.md"
for scene in walker two_objects lamp_walker hall_objects creature_box; do
  case $scene in
    walker|two_objects) in_bag=$HERE/../bags/$scene.bag; gt_bag=$BUILD/bags/${scene}_gt.bag ;;
    *) in_bag=$BUILD/eval_bags/$scene.bag; gt_bag=$BUILD/eval_bags/${scene}_gt.bag ;;
  esac
  bash "$HERE/fiv_eval_pipeline.sh" "$BUILD" "$scene" "$in_bag" "$gt_bag" "$OUT/$scene" "$@" || rc=1
  if [ -f "$OUT/$scene/report.md" ]; then
    cat "$OUT/$scene/report.md" >> "$OUT/report.md"
    echo >> "$OUT/report.md"
  fi
done
/usr/bin/python3 "$HERE/fiv_eval_table.py" "$OUT" walker two_objects:crate,ball lamp_walker hall_objects:crate,ball \
  creature_box > "$OUT/tables.md" || rc=1
exit $rc
