#!/usr/bin/env bash
# ctest batch_walker_frames: fiv_batch on the first N pairs of walker.bag (no ROS master).
# Asserts: exit 0, OUT/composite.mp4 has exactly N frames (ffprobe counts the decoded frames),
# OUT/stats.md has a row for every stage with N frames each (processed + dropped), and the fluid changed pixels of
# the last frame (the composite is not the input passed through).
set -euo pipefail
exe=$1 bag=$2 n=$3
out=$(mktemp -d /tmp/fiv_batch_test.XXXXXX)
trap 'rm -rf "$out"' EXIT
export PATH=/usr/bin:$PATH
"$exe" --bag "$bag" --out "$out" --frames "$n" 2>"$out/stderr.txt" || { tail -20 "$out/stderr.txt"; echo "FAIL: fiv_batch exit code"; exit 1; }
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$out/composite.mp4")
[ "$frames" = "$n" ] || { echo "FAIL: composite.mp4 has $frames frames, expected $n"; exit 1; }
for s in segmentation stereo scene_flow completion fluid compositor video_writer; do
  row=$(grep -E "^\| $s \|" "$out/stats.md") || { echo "FAIL: stats.md has no row for $s"; cat "$out/stats.md"; exit 1; }
  f=$(echo "$row" | awk -F'|' '{gsub(/ /,"",$3); gsub(/ /,"",$4); print $3 + $4}')
  [ "$f" = "$n" ] || { echo "FAIL: stage $s saw $f frames (processed + dropped), expected $n"; exit 1; }
done
# The compositor must not have dropped (passed through) any frame.
dropped=$(grep -E "^\| compositor \|" "$out/stats.md" | awk -F'|' '{gsub(/ /,"",$4); print $4}')
[ "$dropped" = "0" ] || { echo "FAIL: compositor dropped $dropped frames"; exit 1; }
# Fluid visible: the last composite frame differs from the input left image in > 1 % of pixels.
/usr/bin/python3 - "$bag" "$out/composite.mp4" "$n" <<'PY'
import sys, rosbag, numpy as np, cv2
bag, mp4, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
imgs = [m for _, m, _ in rosbag.Bag(bag).read_messages(topics=['/stereo/left/image_raw'])][:n]
src = np.frombuffer(imgs[-1].data, np.uint8).reshape(imgs[-1].height, imgs[-1].width, 3)
cap = cv2.VideoCapture(mp4); last = None
while True:
    ok, f = cap.read()
    if not ok: break
    last = f
last = cv2.cvtColor(last, cv2.COLOR_BGR2RGB)
diff = np.abs(last.astype(int) - src.astype(int)).max(axis=2) > 40
frac = diff.mean()
print("changed pixel fraction of the last frame: %.3f" % frac)
sys.exit(0 if frac > 0.01 else 1)
PY
echo "PASS: $n frames in composite.mp4, every stage in stats.md"
cat "$out/stats.md"
