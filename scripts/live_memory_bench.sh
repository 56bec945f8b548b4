#!/bin/bash
# Live memory benchmark (issue 8): MINUTES of live-rate replay (pipeline.launch live:=true,
# rosbag play --clock at the bag's rate) of a long bag made by looping a small fiv_synth walker,
# sampling the resident memory (VmRSS) of every node process (and their children, e.g. ffmpeg)
# every INTERVAL seconds. Writes OUT/rss.csv (wall s, node, pid, VmRSS kB), OUT/rss_summary.md
# (per process: RSS at minute 1, at the end, growth; one-minute medians and means; the least-squares
# trend from minute 1 to the end, which one frame's peak does not move) and the pipeline's stats.md /
# composite.mp4, OUT/composites.txt: the frames in and the composites with fluid (live_composites.py),
# and OUT/threads.md: the manager's CPU by thread name over the run.
#
#   scripts/live_memory_bench.sh BUILD_DIR [MINUTES=10] [INTERVAL=10] [OUT=/tmp/fiv_live_memory] [ARG:=VALUE ...]
#
# ARG:=VALUE are passed to pipeline.launch (e.g. scene:=$(rospack find fluid_in_video)/config/scene_walker_blob.yaml);
# FIV_BENCH_PARAMS="/fiv/scene_flow/queue_size=150 ..." sets private parameters over the launch files'
# (through a wrapper launch file in OUT).
#
# The long bag: the 5 background pairs once, then the object pairs played forward and backward
# (ping-pong: the walker turns round, no jump) with monotonic stamps at the bag's 15 frames/s,
# 160x120 (about 115 kB per pair, 1.1 GB for 10.5 minutes) in OUT/live_long.bag.
# Not a CI test: it runs for MINUTES + about a minute.
#
# Heap of the manager: unless FIV_MALLOC_PROBE=0, src/tools/malloc_probe/malloc_probe.c is built
# into OUT and preloaded into fiv_manager (only; the other processes load it and stay idle).
# OUT/malloc_<pid>.csv then has, every INTERVAL s, VmRSS, the arena count and mallinfo2's heap in
# use / free-but-retained / mmapped, which tells allocator retention from a growing heap.
# FIV_MALLOC_PROBE_TRIM=1 also calls malloc_trim(0) before each sample (what trimming returns).
# Environment such as MALLOC_ARENA_MAX=2 given to this script reaches every process.
set -euo pipefail
export PATH=/usr/bin:$PATH
BUILD=$(cd "${1:?usage: $0 BUILD_DIR [MINUTES] [INTERVAL] [OUT]}" && pwd)
MINUTES=${2:-10}
INTERVAL=${3:-10}
OUT=${4:-/tmp/fiv_live_memory}
shift $(($# < 4 ? $# : 4))
mkdir -p "$OUT"
{
  echo '<launch>'
  echo '  <arg name="bag"/> <arg name="output_dir"/> <arg name="live"/> <arg name="gui"/>'
  for a in "$@"; do echo "  <arg name=\"${a%%:=*}\"/>"; done
  echo '  <include file="$(find fluid_in_video)/launch/pipeline.launch" pass_all_args="true"/>'
  for kv in ${FIV_BENCH_PARAMS:-}; do echo "  <param name=\"${kv%%=*}\" value=\"${kv#*=}\"/>"; done
  echo '</launch>'
} > "$OUT/bench.launch"
set +u  # the catkin setup files use unset variables
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
SYNTH="$BUILD/devel/lib/fluid_in_video/fiv_synth"
PORT=$((11500 + RANDOM % 400))
export ROS_MASTER_URI=http://localhost:$PORT
export ROS_LOG_DIR="$OUT/log"
if [ "${FIV_MALLOC_PROBE:-1}" != 0 ]; then
  PROBE_SRC="$(dirname "$0")/../src/tools/malloc_probe/malloc_probe.c"
  cc -O2 -shared -fPIC -o "$OUT/malloc_probe.so" "$PROBE_SRC" -lpthread
  rm -f "$OUT"/malloc_*.csv
  export LD_PRELOAD="$OUT/malloc_probe.so${LD_PRELOAD:+:$LD_PRELOAD}" FIV_MALLOC_PROBE_DIR="$OUT"
  export FIV_MALLOC_PROBE_MATCH="${FIV_MALLOC_PROBE_MATCH:-__name:=fiv_manager}" FIV_MALLOC_PROBE_INTERVAL="$INTERVAL"
fi

echo "live_memory_bench: making the long bag ($MINUTES min + 30 s) in $OUT"
"$SYNTH" --scene walker --seed 4 --width 160 --height 120 --frames 30 --background-frames 5 --compression none \
  --out "$OUT/live_small.bag" > /dev/null 2>&1
/usr/bin/python3 - "$OUT/live_small.bag" "$OUT/live_long.bag" "$MINUTES" <<'EOF'
import struct, sys
import rosbag, rospy
src, dst, minutes = sys.argv[1], sys.argv[2], float(sys.argv[3])
frames, other = {}, []
# The connection headers are kept: /tf_static must stay latched (without it a node that subscribes
# after rosbag play's one message never sees fiv_world: docs/robustness.md "Live: composites").
with rosbag.Bag(src) as b:
    for topic, raw, t, header in b.read_messages(raw=True, return_connection_header=True):
        if topic.startswith("/stereo/"):
            sec, nsec = struct.unpack_from("<II", raw[1], 4)  # Header: seq, stamp.sec, stamp.nsec
            frames.setdefault(sec * 10**9 + nsec, []).append((topic, raw, header))
        else:
            other.append((topic, raw, t, header))
stamps = sorted(frames)
dt = (stamps[-1] - stamps[0]) // (len(stamps) - 1)
background, objects = stamps[:5], stamps[5:]
order = list(background)
while len(order) * dt < (minutes * 60 + 30) * 1e9:
    order += objects + objects[-2:0:-1]
with rosbag.Bag(dst, "w") as b:
    for topic, raw, t, header in other:
        b.write(topic, raw, t, raw=True, connection_header=header)
    for i, s in enumerate(order):
        ns = stamps[0] + i * dt
        stamp = rospy.Time(ns // 10**9, ns % 10**9)
        for topic, raw, header in frames[s]:
            data = bytearray(raw[1])
            struct.pack_into("<II", data, 4, stamp.secs, stamp.nsecs)
            b.write(topic, (raw[0], bytes(data), raw[2], raw[3], raw[4]), stamp, raw=True, connection_header=header)
print("live_memory_bench: %d pairs, %.1f s at %.1f frames/s" % (len(order), len(order) * dt / 1e9, 1e9 / dt))
EOF

echo "live_memory_bench: pipeline.launch live:=true on port $PORT for $MINUTES min"
roslaunch -p "$PORT" "$OUT/bench.launch" bag:="$OUT/live_long.bag" output_dir:="$OUT" live:=true \
  gui:=false "$@" > "$OUT/launch.log" 2>&1 &
LAUNCH=$!
# Frames in and composites with fluid (scripts/live_composites.py) into OUT/composites.txt.
/usr/bin/python3 "$(dirname "$0")/live_composites.py" "$OUT/composites.txt" > "$OUT/composites.log" 2>&1 &
COUNTER=$!
trap 'kill -INT $LAUNCH 2>/dev/null; kill -TERM $COUNTER 2>/dev/null || true' EXIT

/usr/bin/python3 - "$OUT" "$MINUTES" "$INTERVAL" <<'EOF'
import csv, os, sys, time
from xmlrpc.client import ServerProxy
import rosgraph, rosnode
out, minutes, interval = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])

def rss_kb(pid):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None

def children(pid):
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open("/proc/%s/stat" % d) as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                if int(fields[1]) == pid:
                    kids.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return kids

def thread_cpu(pid):
    """CPU seconds (user + system) of each thread of pid, summed by thread name."""
    by_name = {}
    tick = os.sysconf("SC_CLK_TCK")
    try:
        tids = os.listdir("/proc/%d/task" % pid)
    except OSError:
        return by_name
    for tid in tids:
        try:
            with open("/proc/%d/task/%s/stat" % (pid, tid)) as f:
                head, rest = f.read().rsplit(")", 1)
            name = head.split("(", 1)[1]
            fields = rest.split()
            by_name[name] = by_name.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            pass
    return by_name

master = rosgraph.Master("/live_memory_bench")
t0 = None
rows = []
manager_cpu = {}  # the manager's threads: pid, CPU by thread name at the first and the last sample
with open(os.path.join(out, "rss.csv"), "w", newline="") as fh:
    w = csv.writer(fh)
    w.writerow(["t_s", "process", "pid", "vmrss_kb"])
    while True:
        try:
            nodes = rosnode.get_node_names()
        except Exception:  # master not up yet / gone
            nodes = []
        if not nodes and t0 is not None:
            break
        now = time.time()
        if nodes and t0 is None and any(n == "/fiv/fiv_player" for n in nodes):
            t0 = now  # the clock starts when the player is up
        if t0 is not None:
            for n in nodes:
                if n.startswith("/live_memory_bench"):
                    continue
                try:
                    code, _, pid = ServerProxy(rosnode.get_api_uri(master, n, skip_cache=True)).getPid("/live_memory_bench")
                except Exception:
                    continue
                if n.endswith("/fiv_manager"):
                    manager_cpu.setdefault("first", (pid, now - t0, thread_cpu(pid)))
                    manager_cpu["last"] = (pid, now - t0, thread_cpu(pid))
                for p, name in [(pid, n)] + [(c, n + "/child:" + open("/proc/%d/comm" % c).read().strip())
                                             for c in children(pid)]:
                    r = rss_kb(p)
                    if r is not None:
                        rows.append((now - t0, name, p, r))
                        w.writerow(["%.1f" % (now - t0), name, p, r])
            fh.flush()
            if now - t0 >= minutes * 60:
                break
        time.sleep(interval if t0 is not None else 1.0)

def at(name, t):
    """The sample of `name` closest to t seconds."""
    s = [r for r in rows if r[1] == name]
    return min(s, key=lambda r: abs(r[0] - t)) if s else None

def window(name, pid, a, b):
    """(t s, VmRSS kB) of the samples of `name` (same pid) in [a, b] s."""
    return [(r[0], r[3]) for r in rows if r[1] == name and r[2] == pid and a <= r[0] <= b]

def window_median(name, pid, a, b):
    """Median VmRSS (kB) over window(): one per-frame peak (completion and fluid frames hold
    30-50 MB more for a few seconds) does not decide it."""
    v = sorted(r for _, r in window(name, pid, a, b))
    return v[len(v) // 2] if v else None

def trend(name, pid, a, b):
    """Least-squares line through the samples of `name` (same pid) in [a, b] s: its values at a
    and b (kB). The resident memory swings +-5 % with the frames in flight (a completion or fluid
    frame holds 30-50 MB for a few seconds), so single samples, and even one-minute medians of 6
    samples, move the growth figure by several %; the fitted line is what grows."""
    s = window(name, pid, a, b)
    if len(s) < 3:
        return None
    mt = sum(t for t, _ in s) / len(s)
    mv = sum(v for _, v in s) / len(s)
    den = sum((t - mt) ** 2 for t, _ in s)
    slope = sum((t - mt) * (v - mv) for t, v in s) / den if den > 0 else 0.0
    return mv + slope * (a - mt), mv + slope * (b - mt)

def window_mean(name, pid, a, b):
    v = [r for _, r in window(name, pid, a, b)]
    return sum(v) / len(v) if v else None

# Where the manager's CPU went, by thread name (NewestFrame's threads are fiv:<stage>, Mesa's
# llvmpipe-N, the nodelet workers and roscpp's own share the process name).
if "first" in manager_cpu and manager_cpu["first"][0] == manager_cpu["last"][0]:
    (_, ta, a), (_, tb, b) = manager_cpu["first"], manager_cpu["last"]
    with open(os.path.join(out, "threads.md"), "w") as fh:
        fh.write("Manager CPU by thread from %.0f s to %.0f s (%.0f s):\n\n| thread | CPU s | cores |\n|---|---|---|\n"
                 % (ta, tb, tb - ta))
        for name in sorted(b, key=lambda k: -(b[k] - a.get(k, 0.0))):
            d = b[name] - a.get(name, 0.0)
            fh.write("| %s | %.1f | %.2f |\n" % (name, d, d / max(tb - ta, 1e-9)))
        d = sum(b.values()) - sum(a.values())
        fh.write("| **all** | %.1f | %.2f |\n" % (d, d / max(tb - ta, 1e-9)))

names = sorted({r[1] for r in rows})
with open(os.path.join(out, "rss_summary.md"), "w") as fh:
    end = minutes * 60
    fh.write("| process | pid | RSS at 1 min (MB) | at %g min | at %g min | max | growth 1 -> %g min | %g -> %g min "
             "| median of minute 1 / %g / %g (MB) | growth of the medians 1 -> %g min | %g -> %g min |\n"
             % (minutes / 2, minutes, minutes, minutes / 2, minutes, minutes / 2, minutes, minutes, minutes / 2, minutes))
    fh.write("|---|---|---|---|---|---|---|---|---|---|---|\n")
    for n in names:
        a, h, b = at(n, 60.0), at(n, end / 2), at(n, end)
        if a is None or b is None or a[2] != b[2]:
            fh.write("| %s | (restarted or too short) | | | | | | | | | |\n" % n)
            continue
        mx = max(r[3] for r in rows if r[1] == n and r[2] == a[2])
        # minute 1 = samples in [30, 90] s, the middle and the last minute likewise
        ma, mh, mb = (window_median(n, a[2], c - 30, c + 30) for c in (60.0, end / 2, end - 30))
        fh.write("| %s | %d | %.1f | %.1f | %.1f | %.1f | %+.2f %% | %+.2f %% | %.1f / %.1f / %.1f | %+.2f %% | %+.2f %% |\n" % (
            n, a[2], a[3] / 1024, h[3] / 1024, b[3] / 1024, mx / 1024, 100.0 * (b[3] - a[3]) / a[3],
            100.0 * (b[3] - h[3]) / h[3], ma / 1024, mh / 1024, mb / 1024, 100.0 * (mb - ma) / ma, 100.0 * (mb - mh) / mh))
    total_a = sum(at(n, 60.0)[3] for n in names)
    total_b = sum(at(n, minutes * 60)[3] for n in names)
    fh.write("| **all** | | %.1f | | %.1f | | %+.2f %% | | | | |\n" % (total_a / 1024, total_b / 1024,
                                                                     100.0 * (total_b - total_a) / total_a))
    fh.write("\nTrend of each process from minute 1 to the end (least squares over every sample in [60 s, end]),"
             " and the mean of minute 1 ([60, 120] s) against the mean of the last minute:\n\n"
             "| process | fitted at 1 min (MB) | fitted at the end | trend growth | mean of minute 1 | of the last minute | growth of the means |\n"
             "|---|---|---|---|---|---|---|\n")
    for n in names:
        a, b = at(n, 60.0), at(n, end)
        if a is None or b is None or a[2] != b[2]:
            continue
        tr = trend(n, a[2], 60.0, end)
        m1, m2 = window_mean(n, a[2], 60.0, 120.0), window_mean(n, a[2], end - 60, end)
        if tr is None or not m1 or not m2:
            continue
        fh.write("| %s | %.1f | %.1f | %+.2f %% | %.1f | %.1f | %+.2f %% |\n" % (
            n, tr[0] / 1024, tr[1] / 1024, 100.0 * (tr[1] - tr[0]) / tr[0], m1 / 1024, m2 / 1024, 100.0 * (m2 - m1) / m1))
    # the malloc probe's samples (t from the manager's start, a few s before the player's)
    import glob
    for path in sorted(glob.glob(os.path.join(out, "malloc_*.csv"))):
        with open(path) as pf:
            m = [r for r in csv.DictReader(pf)]
        if not m:
            continue
        fh.write("\n%s (MB; arenas = count):\n\n| t (s) | VmRSS | arenas | arena heap | in use | free, retained | mmapped | trim gave back |\n"
                 "|---|---|---|---|---|---|---|---|\n" % os.path.basename(path))
        for t in (60, 120, 180, 240, 300, 450, minutes * 60):
            r = min(m, key=lambda r: abs(float(r["t_s"]) - t))
            fh.write("| %s | %.1f | %s | %.1f | %.1f | %.1f | %.1f | %.1f |\n" % (
                r["t_s"], int(r["vmrss_kb"]) / 1024, r["arenas"], int(r["arena_kb"]) / 1024, int(r["inuse_kb"]) / 1024,
                int(r["free_kb"]) / 1024, int(r["mmap_kb"]) / 1024, int(r["trim_released_kb"]) / 1024))
print(open(os.path.join(out, "rss_summary.md")).read())
EOF
kill -TERM $COUNTER 2>/dev/null || true
wait $COUNTER 2>/dev/null || true
kill -INT $LAUNCH 2>/dev/null || true
wait $LAUNCH 2>/dev/null || true
trap - EXIT
[ -f "$OUT/stats.md" ] && cat "$OUT/stats.md"
[ -f "$OUT/threads.md" ] && cat "$OUT/threads.md"
[ -f "$OUT/composites.txt" ] && echo "live_memory_bench: $(cat "$OUT/composites.txt")"
echo "live_memory_bench: samples in $OUT/rss.csv, summary in $OUT/rss_summary.md"
