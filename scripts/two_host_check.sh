#!/usr/bin/env bash
# Runs launch/pipeline_distributed.launch on two "hosts" of one machine: the GPU host is a Linux
# network namespace with its own network stack (a veth pair, nothing else routed) and its own
# sshd, so roslaunch starts the GPU side over ssh with scripts/fiv_env_loader.sh exactly as on a
# second machine, and every topic between the two managers crosses the veth pair.
#
#   sudo scripts/two_host_check.sh BUILD [BAG] [OUT_DIR]
#
# BUILD: a built tree (its devel/setup.bash); BAG: default <source>/bags/walker.bag; OUT_DIR:
# default a fresh /tmp folder (composite.mp4, stats.md, launch.log). Needs root (ip netns),
# /usr/sbin/sshd (Debian: openssh-server; only its binary is used, with a throw-away config, host
# key and client key, never the system's) and python3-paramiko. Touches nothing in ~/.ssh; a
# ~/.fiv_ros_env that sets ROS_IP would override the namespace's address (move it away first).
# Prints the frames played and written and the bytes that crossed each way; exit 0 when every
# frame of the bag was written.
set -uo pipefail
BUILD=$(cd "${1:?usage: two_host_check.sh BUILD [BAG] [OUT_DIR]}" && pwd)
SRC=$(cd "$(dirname "$0")/.." && pwd)
BAG=$(readlink -f "${2:-$SRC/bags/walker.bag}")
OUT=${3:-$(mktemp -d /tmp/fiv_two_host_XXXXXX)}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
[ "$(id -u)" -eq 0 ] || { echo "two_host_check: needs root (ip netns)" >&2; exit 2; }
[ -x /usr/sbin/sshd ] || { echo "two_host_check: /usr/sbin/sshd missing (apt-get install openssh-server)" >&2; exit 2; }
/usr/bin/python3 -c "import paramiko" 2>/dev/null || { echo "two_host_check: python3-paramiko missing" >&2; exit 2; }
[ -f "$BAG" ] || { echo "two_host_check: no bag $BAG" >&2; exit 2; }

NS=fiv2h$$
NET=10.$((RANDOM % 200 + 20)).$((RANDOM % 250 + 1))
LOCAL=$NET.1 REMOTE=$NET.2
VA=fva$$ VB=fvb$$
TMP=$(mktemp -d /tmp/fiv_two_host_keys_XXXXXX)
AGENT_PID=""
cleanup() {
  [ -f "$TMP/sshd.pid" ] && kill "$(cat "$TMP/sshd.pid")" 2>/dev/null
  [ -n "$AGENT_PID" ] && kill "$AGENT_PID" 2>/dev/null
  ip link del "$VA" 2>/dev/null
  ip netns del "$NS" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT

ip netns add "$NS" || exit 2
ip link add "$VA" type veth peer name "$VB" && ip link set "$VB" netns "$NS" || exit 2
ip addr add "$LOCAL/24" dev "$VA" && ip link set "$VA" up
ip netns exec "$NS" ip addr add "$REMOTE/24" dev "$VB"
ip netns exec "$NS" ip link set "$VB" up
ip netns exec "$NS" ip link set lo up

ssh-keygen -q -t ed25519 -N "" -f "$TMP/host" && ssh-keygen -q -t ed25519 -N "" -f "$TMP/client" || exit 2
chmod 700 "$TMP"
mkdir -p /run/sshd
# SetEnv: the remote nodes advertise the namespace's address (what ROS_IP in ~/.fiv_ros_env does
# on a real second host).
ip netns exec "$NS" /usr/sbin/sshd -f /dev/null -o ListenAddress="$REMOTE" -o HostKey="$TMP/host" \
  -o AuthorizedKeysFile="$TMP/client.pub" -o PidFile="$TMP/sshd.pid" -o StrictModes=no \
  -o PermitRootLogin=prohibit-password -o PasswordAuthentication=no -o SetEnv="ROS_IP=$REMOTE" || exit 2
eval "$(ssh-agent -s)" > /dev/null
AGENT_PID=$SSH_AGENT_PID
ssh-add -q "$TMP/client" || exit 2

export PATH=/usr/bin:/bin:$PATH
set +u
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
PORT=$((11400 + RANDOM % 500))
export ROS_MASTER_URI=http://$LOCAL:$PORT ROS_IP=$LOCAL ROSLAUNCH_SSH_UNKNOWN=1  # throw-away host key
tx0=$(cat "/sys/class/net/$VA/statistics/tx_bytes") rx0=$(cat "/sys/class/net/$VA/statistics/rx_bytes")
t0=$(date +%s.%N)
timeout 900 roslaunch -p "$PORT" fluid_in_video pipeline_distributed.launch bag:="$BAG" output_dir:="$OUT" \
  vision_host:="$LOCAL" gpu_host:="$REMOTE" > "$OUT/launch.log" 2>&1
rc=$?
t1=$(date +%s.%N)
tx=$(( $(cat "/sys/class/net/$VA/statistics/tx_bytes") - tx0 ))
rx=$(( $(cat "/sys/class/net/$VA/statistics/rx_bytes") - rx0 ))
frames=$(/usr/bin/python3 - "$BAG" <<'PY'
import sys
import rosbag
topics = ["/stereo/left/image_raw", "/stereo/left/image_raw/compressed"]
with rosbag.Bag(sys.argv[1]) as bag:
    print(len({m.header.stamp for _, m, _ in bag.read_messages(topics=topics)}))
PY
)
written=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 \
  "$OUT/composite.mp4" 2>/dev/null || echo 0)
remote=$(grep -c "$REMOTE-0\]: process\[" "$OUT/launch.log")
grep -E "fiv_lockstep_player: done|RLException|paramiko" "$OUT/launch.log" | sed 's/\x1b\[[0-9;]*m//g'
wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
echo "two_host_check: roslaunch exit $rc, $remote processes started over ssh on $REMOTE, $wall s wall"
echo "two_host_check: $written of $frames frames in $OUT/composite.mp4; $LOCAL -> $REMOTE $tx bytes" \
  "($((tx / (frames > 0 ? frames : 1))) per frame), back $rx bytes"
[ "$rc" -eq 0 ] && [ "$remote" -gt 0 ] && [ "$written" = "$frames" ]
