#!/usr/bin/env bash
# ctest pipeline_launch_args: pipeline.launch's export_dir, max_disparity, estimate_gravity and
# per-stage config arguments reach the nodes' parameters (roslaunch --dump-params: nothing runs),
# and leaving them out keeps the stage launch files' defaults.
set -uo pipefail
tmp=$(mktemp -d /tmp/fiv_launch_args.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
export PATH=/usr/bin:/bin:$PATH
printf 'smoothness_lambda: 17\n' > "$tmp/stereo.yaml"
printf 'bc_lambda: 9.5\n' > "$tmp/segmentation.yaml"
printf 'viscosity: 0.25\n' > "$tmp/fluid.yaml"
printf 'ior: 1.5\n' > "$tmp/compositor.yaml"
dump() { roslaunch --dump-params fluid_in_video pipeline.launch bag:=/nonexistent.bag output_dir:="$tmp/out" "$@" 2>&1; }
fail=0
expect() {  # expect <dump> <key> <value>
  local got
  got=$(echo "$1" | sed -n "s|^$2: ||p")
  if [ "$got" = "$3" ]; then echo "ok: $2 = $3"; else echo "FAIL: $2 = '$got', expected '$3'"; fail=1; fi
}
with=$(dump export_dir:="$tmp/export" max_disparity:=48 estimate_gravity:=true stereo_config:="$tmp/stereo.yaml" \
            segmentation_config:="$tmp/segmentation.yaml" fluid_config:="$tmp/fluid.yaml" compositor_config:="$tmp/compositor.yaml")
expect "$with" /fiv/fiv_exporter/export_dir "$tmp/export"
expect "$with" /fiv/fiv_player/wait_topic fiv_exporter/written
expect "$with" /fiv/stereo/max_disparity 48
expect "$with" /fiv/stereo/smoothness_lambda 17
expect "$with" /fiv/segmentation/bc_lambda 9.5
expect "$with" /fiv/fiv_fluid/viscosity 0.25
expect "$with" /fiv/compositor/ior 1.5
expect "$with" /fiv/fiv_floor_plane/override_existing false
without=$(dump)
expect "$without" /fiv/fiv_player/wait_topic fiv_video_writer/written
expect "$without" /fiv/stereo/max_disparity "$(sed -n 's|.*name="max_disparity" default="\([0-9]*\)".*|\1|p' "$(rospack find fluid_in_video)/launch/stereo.launch")"
echo "$without" | grep -q "^/fiv/fiv_exporter/" && { echo "FAIL: an exporter without export_dir"; fail=1; }
# estimate_gravity defaults to true (03bfe70): the floor plane runs unless it is turned off.
echo "$without" | grep -q "^/fiv/fiv_floor_plane/" || { echo "FAIL: no floor plane by default"; fail=1; }
dump estimate_gravity:=false | grep -q "^/fiv/fiv_floor_plane/" && { echo "FAIL: the floor plane with estimate_gravity:=false"; fail=1; }
[ $fail = 0 ] && echo "pipeline launch arguments: all reach their nodes"
exit $fail
