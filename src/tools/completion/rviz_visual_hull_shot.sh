#!/usr/bin/env bash
# rviz screenshot of the visual-hull nodelet's /fiv/markers/completion under Xvfb
# (docs/completion_visual_hull_rviz.png): visual_hull_node fed, in lockstep, by
# visual_hull_bag_report.py with the rostest's synthetic four-camera bag (a textured sphere
# translating at (0.4, -0.2, 0.1) m/s; make it with `make visual_hull_test_bag` in BUILD_DIR).
# rviz uses config/completion.rviz with the fixed frame fiv_world (z up) and the view on the sphere.
#   src/tools/completion/rviz_visual_hull_shot.sh BUILD_DIR OUT.png [BAG]
set -uo pipefail
BUILD=$(realpath "$1"); OUT=$(realpath -m "$2"); HERE=$(dirname "$(realpath "$0")")
BAG=$(realpath "${3:-$BUILD/test_data/visual_hull_sphere.bag}")
SCREEN=960x720x24
# shellcheck disable=SC1091
source "$HERE/../../../scripts/headless_ros_env.sh"
RVIZ=$(mktemp --suffix=.rviz)
sed -e 's/Fixed Frame: stereo_left_optical/Fixed Frame: fiv_world/' -e 's/Plane: XZ/Plane: XY/' \
    -e 's/Offset: {X: 0, Y: 0.4, Z: 1.5}/Offset: {X: 0, Y: 0, Z: 0}/' \
    -e 's/Focal Point: {X: 0.0, Y: 0.0, Z: 1.5}/Focal Point: {X: 0.2, Y: -0.1, Z: 0.65}/' \
    -e 's/Distance: 1.6/Distance: 2.2/' -e 's/Pitch: -0.5/Pitch: 0.45/' \
    -e 's/Name: object_mesh (green measured, orange completed) + velocity arrows/Name: visual hull (green measured, orange not) + velocity arrows/' \
    "$HERE/../../../config/completion.rviz" > "$RVIZ"
"$BUILD/devel/lib/fluid_in_video/visual_hull_node" __name:=visual_hull __ns:=fiv _background_frames:=3 _camera_namespace:=/ _marker_scale:=${FIV_SHOT_SCALE:-0.5} \
  > /tmp/fiv_visual_hull_shot_node.log 2>&1 & pids+=($!)
DISPLAY=$DISP rosrun rviz rviz -d "$RVIZ" > /tmp/fiv_visual_hull_rviz.log 2>&1 & pids+=($!)
sleep 10
/usr/bin/python3 "$HERE/visual_hull_bag_report.py" "$BAG" | tail -3
sleep ${FIV_SHOT_WAIT:-5}
DISPLAY=$DISP import -window root "$OUT"
rm -f "$RVIZ"
ls -la "$OUT"
