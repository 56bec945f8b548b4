#!/usr/bin/env bash
# rviz screenshot of /fiv/object_mesh markers under Xvfb (docs/completion_rviz.png): the
# completion node fed by smoke_publisher.py (a translating sphere's visible half with
# velocities, masks and camera_info).
#   src/tools/completion/rviz_completion_shot.sh BUILD_DIR OUT.png
set -uo pipefail
BUILD=$(realpath "$1"); OUT=$(realpath -m "$2"); HERE=$(dirname "$(realpath "$0")")
SCREEN=960x720x24
# shellcheck disable=SC1091
source "$HERE/../../../scripts/headless_ros_env.sh"
rosrun fluid_in_video completion_node __name:=completion > /dev/null 2>&1 & pids+=($!)
DISPLAY=$DISP rosrun rviz rviz -d "$HERE/../../../config/completion.rviz" > /tmp/fiv_completion_rviz.log 2>&1 & pids+=($!)
sleep 8
/usr/bin/python3 "$HERE/smoke_publisher.py" ${FIV_SHOT_FRAMES:-6} & pids+=($!)
sleep ${FIV_SHOT_WAIT:-40}
DISPLAY=$DISP import -window root "$OUT"
ls -la "$OUT"
