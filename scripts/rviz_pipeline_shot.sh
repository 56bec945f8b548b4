#!/usr/bin/env bash
# Screenshot of rviz (config/fiv.rviz) while the whole pipeline runs on a bag, under Xvfb.
#   scripts/rviz_pipeline_shot.sh BUILD_DIR BAG OUT.png [seconds before the shot, default 45]
set -uo pipefail
BUILD=$(realpath "$1"); BAG=$(realpath "$2"); OUT=$(realpath -m "$3"); WAIT=${4:-45}
export PATH=/usr/bin:/bin:$PATH
DISP=:$((90 + RANDOM % 9))
Xvfb "$DISP" -screen 0 1280x900x24 +extension GLX -nolisten tcp > /dev/null 2>&1 &
XPID=$!
trap 'kill $XPID 2>/dev/null' EXIT
sleep 2
DISPLAY=$DISP bash "$(dirname "$0")/fiv_run_demo.sh" "$BAG" /tmp/fiv_rviz_shot_run "$BUILD" gui:=true > /tmp/fiv_rviz_shot.log 2>&1 &
RUN=$!
sleep "$WAIT"
DISPLAY=$DISP import -window root "$OUT.full.png"
/usr/bin/convert "$OUT.full.png" -resize 960x -colors 192 PNG8:"$OUT"
rm -f "$OUT.full.png"
wait $RUN
ls -la "$OUT"
