# Sourced by the screenshot scripts: a private ROS master and an Xvfb display, both stopped on
# exit. Before sourcing, set BUILD (a build folder) and optionally SCREEN (WxHxD). Adds the
# pids of what it starts to the array `pids`; callers append their own.
export PATH=/usr/bin:/bin:$PATH
set +u; source "$BUILD/devel/setup.bash"; set -u
PORT=$((20000 + RANDOM % 20000)); export ROS_MASTER_URI=http://localhost:$PORT
DISP=:$((90 + RANDOM % 9))
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
Xvfb "$DISP" -screen 0 "${SCREEN:-1280x900x24}" +extension GLX -nolisten tcp & pids+=($!)
roscore -p "$PORT" > /dev/null 2>&1 & pids+=($!)
sleep 3
