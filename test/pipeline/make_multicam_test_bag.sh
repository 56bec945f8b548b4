#!/bin/bash
# Small multicam bag for pipeline_swap_multicam.test (input:=multicam):
#   make_multicam_test_bag.sh FIV_MAKE_MULTICAM_BAG DATA_ROOT OUT.bag [BACKGROUND_FRAMES=30] [FRAMES=3]
# DATA_ROOT is shared/data/multicam_room (cam1..cam4 with video.avi, background.avi, config.xml).
# The first BACKGROUND_FRAMES frames of each background.avi (ffmpeg, PNG folder; the whole clip
# has 132: 132 lockstep frames at ~0.3 s each made the test 97 s) and FRAMES video frames,
# 25 fps (the clips' real rate), JPEG images (the lockstep player decodes them).
# config/visual_hull.yaml builds its background model from the first 30 frames.
set -euo pipefail
tool=$1 root=$2 out=$3 nbg=${4:-30} nframes=${5:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=()
for cam in "$root"/cam*; do
  [ -f "$cam/video.avi" ] || continue
  name=$(basename "$cam")
  mkdir -p "$tmp/$name"
  ffmpeg -v error -nostdin -i "$cam/background.avi" -frames:v "$nbg" "$tmp/$name/%04d.png"
  args+=(--camera "$cam/video.avi,$cam/config.xml,$tmp/$name")
done
[ ${#args[@]} -gt 0 ] || { echo "make_multicam_test_bag: no cam*/video.avi under $root" >&2; exit 1; }
"$tool" --output "$out" "${args[@]}" --truncate --fps 25 --max_frames "$nframes" --image_compression jpeg
