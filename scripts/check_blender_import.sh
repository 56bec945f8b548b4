#!/usr/bin/env bash
# The export for Blender end to end, by hand (Blender is not a dependency of the package and is
# not installed by install_deps.sh: `apt-get install blender` for this check; Debian 12 has 3.4):
#   1. pipeline.launch export_dir:= on BAG (offline lockstep) into OUT/export (--batch: fiv_batch
#      --export, no ROS master);
#   2. fiv_export_check reads every exported file back;
#   3. Blender headless imports the frame range FIRST..LAST (scripts/blender_import_fiv.py) and
#      renders the frames RENDER (Cycles, CPU) over the exported images;
#   4. the renders side by side -> OUT/blender_frames.png (docs/export/ holds one).
# usage: scripts/check_blender_import.sh [--batch] BUILD_DIR BAG OUT [FIRST LAST RENDER] [roslaunch args...]
#   defaults: FIRST 5, LAST 28, RENDER "8,14,20,26"
set -uo pipefail
BATCH=0
if [ "${1:-}" = "--batch" ]; then BATCH=1; shift; fi
if [ $# -lt 3 ]; then
  echo "usage: $0 [--batch] BUILD_DIR BAG OUT [FIRST LAST RENDER] [roslaunch args...]" >&2
  exit 2
fi
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(realpath "$1") BAG=$(realpath "$2") OUT=$(realpath -m "$3")
FIRST=${4:-5} LAST=${5:-28} RENDER=${6:-8,14,20,26}
shift $(( $# < 6 ? $# : 6 ))
export PATH=/usr/bin:/bin:$PATH
command -v blender > /dev/null || { echo "check_blender_import: no blender (apt-get install blender)" >&2; exit 1; }
mkdir -p "$OUT"
rm -rf "$OUT/export" "$OUT/renders"
set +u
source "$BUILD/devel/setup.bash"
set -u
if [ $BATCH = 1 ]; then
  "$BUILD/devel/lib/fluid_in_video/fiv_batch" --bag "$BAG" --out "$OUT" --export "$OUT/export" || exit 1
else
  bash "$SRC/scripts/fiv_run_demo.sh" "$BAG" "$OUT" "$BUILD" export_dir:="$OUT/export" "$@" || exit 1
fi
"$BUILD/devel/lib/fluid_in_video/fiv_export_check" --dir "$OUT/export" --require camera,image --min_objects 1 || exit 1
SECONDS=0
blender -b --python-exit-code 2 --python "$SRC/scripts/blender_import_fiv.py" -- --dir "$OUT/export" \
  --first "$FIRST" --last "$LAST" --render "$OUT/renders" --render-frames "$RENDER" --samples 16 \
  --save "$OUT/scene.blend" > "$OUT/blender.log" 2>&1
rc=$?
grep -E "blender_import_fiv|Error|error" "$OUT/blender.log" | grep -v "^Fra:" | tail -n 20
[ $rc = 0 ] || { echo "check_blender_import: blender exited $rc (see $OUT/blender.log)" >&2; exit 1; }
echo "check_blender_import: Blender imported and rendered in ${SECONDS} s"
/usr/bin/python3 - "$OUT/renders" "$OUT/blender_frames.png" "$RENDER" <<'PY'
import sys, cv2, numpy as np
folder, out, frames = sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3].split(',')]
tiles = []
for f in frames:
    img = cv2.imread('%s/render_%06d.png' % (folder, f))
    if img is None:
        sys.exit('no render of frame %d' % f)
    cv2.putText(img, 'frame %d' % f, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    tiles.append(img)
rows = [np.hstack(tiles[i:i + 2]) for i in range(0, len(tiles) - len(tiles) % 2, 2)] or [np.hstack(tiles)]
cv2.imwrite(out, np.vstack(rows))
print('check_blender_import: %d renders -> %s' % (len(tiles), out))
PY
