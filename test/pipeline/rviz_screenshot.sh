#!/usr/bin/env bash
# Screenshot of rviz with config/fiv.rviz under Xvfb (docs/rviz.png): a demo object mesh and
# background published by publish_demo_mesh.py, turned into markers by mesh_markers_node, and a
# bag's left images looped onto /stereo/left/image_rect_color.
#   test/pipeline/rviz_screenshot.sh BUILD_DIR BAG OUT.png
set -uo pipefail
BUILD=$(realpath "$1"); BAG=$(realpath "$2"); OUT=$(realpath -m "$3")
SCREEN=1280x900x24
# shellcheck disable=SC1091
source "$(dirname "$0")/../../scripts/headless_ros_env.sh"
rosrun fluid_in_video mesh_markers_node __name:=fiv_mesh_markers > /dev/null 2>&1 & pids+=($!)
python3 "$(dirname "$0")/publish_demo_mesh.py" & pids+=($!)
rosbag play -q -l "$BAG" /stereo/left/image_raw:=/stereo/left/image_rect_color > /dev/null 2>&1 & pids+=($!)
DISPLAY=$DISP rosrun rviz rviz -d "$(rospack find fluid_in_video)/config/fiv.rviz" > /tmp/fiv_rviz_shot.log 2>&1 & pids+=($!)
sleep ${FIV_SHOT_WAIT:-60}
DISPLAY=$DISP import -window root "$OUT.full.png"
/usr/bin/convert "$OUT.full.png" -resize 960x -colors 128 PNG8:"$OUT"
rm -f "$OUT.full.png"
ls -la "$OUT"
