#!/usr/bin/python3
"""Makes the small bags of the whole-pipeline robustness tests (issue 8) from one fiv_synth walker.

  make_robustness_bags.py FIV_SYNTH OUTDIR

OUTDIR/robust_walker.bag     fiv_synth walker, 160x120, 5 background + 12 object pairs (fault test)
OUTDIR/robust_bad_input.bag  the same sequence with 16 object pairs where some pairs carry one
                             fault each (FAULTS below; every fault pair is followed by good pairs)
OUTDIR/robust_leaving.bag    the walker pasted further right each pair until it has left the view
                             (its gt mask moved on both views, the empty background behind it)
OUTDIR/robust_leaving.txt    the first stamps of robust_leaving.bag without any object pixel, and with
                             the object cut by the image border
OUTDIR/robust_truncated.bag  robust_walker.bag cut in the middle of its last chunk (no index, no end):
                             the complete chunks before it hold background and object pairs
OUTDIR/robust_truncated.txt  what a reindex can recover: "messages <n>" (the messages of the complete
                             chunks), then "frame <stamp in ns>" per stamp whose four stereo
                             messages all lie in complete chunks (from the full bag's chunk index)
OUTDIR/robust_faults.txt     "<kind> <stamp in ns>" per fault pair (read by the checker)
OUTDIR/robust_nan_points.bag an `input:=pointcloud` bag (make_pointcloud_bag.py: left image, both
                             camera_info, gt masks, oriented points on /fiv/points) of the walker, 5
                             background + NAN_OBJ object frames, where some clouds carry NaNs
                             (NAN_FAULTS below), as a depth sensor marks pixels without a return
OUTDIR/robust_nan_points.txt "<kind> <stamp in ns> <NaN points> <points>" per NaN cloud

Faults (object pair index -> kind):
  wrong_encoding   left image published as mono16 (right size, not the rgb8 of the contract)
  mismatched_size  right image 80x60 while its camera_info says 160x120
  missing_info     no camera_info (left or right) at that stamp
  unsync_stamps    right image + right camera_info stamped 20 ms after the left
  all_empty        both images are the empty background (no object at all)
  all_foreground   both images colour-inverted: nothing matches the background model
  nan_depth        both images one flat grey: textureless, every disparity invalid

NaN clouds of robust_nan_points.bag (object frame index -> kind; is_dense false):
  nan_points       every 3rd point with x, y, z = NaN
  nan_normals      every 3rd point with a NaN normal
  all_nan          every point NaN (a frame without any valid depth)
"""
import os
import subprocess
import sys

import numpy as np
import rosbag
import rospy

W, H, BG, OBJ = 160, 120, 5, 12
BAD_OBJ = 20
NAN_OBJ = 8
NAN_FAULTS = {2: "nan_points", 4: "nan_normals", 6: "all_nan"}
FAULTS = {2: "wrong_encoding", 4: "mismatched_size", 6: "missing_info", 8: "unsync_stamps",
          10: "all_empty", 12: "all_foreground", 14: "nan_depth"}
LEFT, RIGHT = "/stereo/left/image_raw", "/stereo/right/image_raw"
LINFO, RINFO = "/stereo/left/camera_info", "/stereo/right/camera_info"


def synth(fiv_synth, out, gt, frames):
    """fiv_synth: BG background pairs, then `frames` object pairs."""
    cmd = [fiv_synth, "--scene", "walker", "--seed", "3", "--width", str(W), "--height", str(H),
           "--frames", str(frames), "--background-frames", str(BG), "--compression", "none", "--out", out]
    subprocess.run(cmd + (["--gt", gt] if gt else []), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def read_frames(path):
    """stamp (ns) -> {topic: msg}, plus the other messages (tf_static) as (topic, msg, t)."""
    frames, other = {}, []
    with rosbag.Bag(path) as bag:
        for topic, msg, t in bag.read_messages():
            if hasattr(msg, "header") and topic.startswith("/stereo/"):
                frames.setdefault(msg.header.stamp.to_nsec(), {})[topic] = msg
            else:
                other.append((topic, msg, t))
    return frames, other


def array(msg):
    ch = 3 if msg.encoding in ("rgb8", "bgr8") else 1
    return np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)[:, :msg.width * ch].reshape(
        msg.height, msg.width, ch).copy()


def set_array(msg, arr, encoding=None):
    msg.height, msg.width = arr.shape[:2]
    msg.step = arr.strides[0]
    msg.data = arr.tobytes()
    if encoding:
        msg.encoding = encoding


def write(path, frames, other):
    with rosbag.Bag(path, "w") as bag:
        for topic, msg, t in other:
            bag.write(topic, msg, t)
        for stamp in sorted(frames):
            for topic, msg in sorted(frames[stamp].items()):
                bag.write(topic, msg, msg.header.stamp)


def restamp(msg, ns):
    msg.header.stamp = rospy.Time(ns // 10 ** 9, ns % 10 ** 9)


def make_bad_input(fiv_synth, outdir):
    src, gt = os.path.join(outdir, "tmp_bad_src.bag"), os.path.join(outdir, "tmp_bad_gt.bag")
    synth(fiv_synth, src, gt, BAD_OBJ)
    frames, other = read_frames(src)
    stamps = sorted(frames)
    background = frames[stamps[0]]
    out, faults = {}, []
    for i, s in enumerate(stamps):
        f = frames[s]
        k = i - BG
        kind = FAULTS.get(k)
        if kind == "wrong_encoding":
            # A valid 16-bit grey image of the right size: breaks the rgb8 contract only.
            grey = array(f[LEFT]).mean(axis=2).astype(np.uint16) * 257
            set_array(f[LEFT], grey.astype("<u2"), "mono16")
            f[LEFT].is_bigendian = 0
        elif kind == "mismatched_size":
            img = array(f[RIGHT])[::2, ::2].copy()
            set_array(f[RIGHT], img)
        elif kind == "missing_info":
            del f[LINFO]
            del f[RINFO]
        elif kind == "unsync_stamps":
            for t in (RIGHT, RINFO):
                restamp(f[t], s + 20 * 10 ** 6)
        elif kind == "all_empty":
            for t in (LEFT, RIGHT):
                set_array(f[t], array(background[t]))
        elif kind == "all_foreground":
            for t in (LEFT, RIGHT):
                set_array(f[t], 255 - array(f[t]))
        elif kind == "nan_depth":
            for t in (LEFT, RIGHT):
                set_array(f[t], np.full((H, W, 3), 128, np.uint8))
        if kind:
            faults.append((kind, s))
        # Unsynchronized pairs are stored under both stamps (the player plays them as two frames).
        for t, m in f.items():
            out.setdefault(m.header.stamp.to_nsec(), {})[t] = m
    write(os.path.join(outdir, "robust_bad_input.bag"), out, other)
    with open(os.path.join(outdir, "robust_faults.txt"), "w") as fh:
        for kind, s in faults:
            fh.write("%s %d\n" % (kind, s))
    os.remove(src)
    os.remove(gt)


def make_leaving(fiv_synth, outdir):
    """The walker's pixels (gt mask) pasted 12 px further right each pair on both views (the
    disparity is kept), over the empty background, until nothing of it is left in the view."""
    src, gt = os.path.join(outdir, "tmp_leave_src.bag"), os.path.join(outdir, "tmp_leave_gt.bag")
    synth(fiv_synth, src, gt, 14)
    frames, other = read_frames(src)
    masks = {}
    with rosbag.Bag(gt) as bag:
        for topic, msg, _ in bag.read_messages(topics=["/gt/left/mask", "/gt/right/mask"]):
            masks[(msg.header.stamp.to_nsec(), LEFT if "left" in topic else RIGHT)] = array(msg)[:, :, 0] > 0
    stamps = sorted(frames)
    background = frames[stamps[0]]
    gone = leaving = None
    for i, s in enumerate(stamps[BG:]):
        shift = 12 * (i + 1)
        visible = total = 0
        for t in (LEFT, RIGHT):
            img, bg = array(frames[s][t]), array(background[t])
            mask = masks.get((s, t))
            if mask is None:
                continue
            out = bg.copy()
            ys, xs = np.nonzero(mask)
            keep = xs + shift < W
            visible += int(keep.sum())
            total += keep.size
            out[ys[keep], xs[keep] + shift] = img[ys[keep], xs[keep]]
            set_array(frames[s][t], out)
        if visible < total and leaving is None:
            leaving = s
        if visible == 0 and gone is None:
            gone = s
    assert gone is not None, "the walker never leaves the view"
    write(os.path.join(outdir, "robust_leaving.bag"), frames, other)
    with open(os.path.join(outdir, "robust_leaving.txt"), "w") as fh:
        fh.write("%d %d: first stamp without any object pixel, first stamp with the object cut by the border\n" % (
            gone, leaving))
    os.remove(src)
    os.remove(gt)


def truncate(walker, out_bag, out_txt):
    """Cuts `walker` in the middle of its last chunk and lists what its complete chunks hold."""
    data = open(walker, "rb").read()
    with rosbag.Bag(walker) as bag:
        last = bag._chunk_headers[bag._chunks[-1].pos]
        cut = last.data_pos + last.compressed_size // 2
        complete, messages = set(), 0
        for c in bag._chunks:  # rosbag's own index of the intact bag: chunk position, header, counts
            h = bag._chunk_headers[c.pos]
            if h.data_pos + h.compressed_size <= cut:
                complete.add(c.pos)
                messages += sum(c.connection_counts.values())
        assert 0 < len(complete) < len(bag._chunks), "cut not inside the chunks"
        topics = {}
        for cid, entries in bag._connection_indexes.items():
            topic = bag._connections[cid].topic
            for e in entries:
                if e.chunk_pos in complete and topic.startswith("/stereo/"):
                    topics.setdefault(e.time.to_nsec(), set()).add(topic)
    frames = sorted(s for s, t in topics.items() if t >= {LEFT, RIGHT, LINFO, RINFO})
    with open(out_bag, "wb") as fh:
        fh.write(data[:cut])
    with open(out_txt, "w") as fh:
        fh.write("messages %d\n" % messages)
        for s in frames:
            fh.write("frame %d\n" % s)


def make_nan_points(fiv_synth, outdir):
    src, gt = os.path.join(outdir, "tmp_nan_src.bag"), os.path.join(outdir, "tmp_nan_gt.bag")
    clean = os.path.join(outdir, "tmp_nan_points.bag")
    synth(fiv_synth, src, gt, NAN_OBJ)
    subprocess.run(["/usr/bin/python3", os.path.join(os.path.dirname(os.path.abspath(__file__)), "make_pointcloud_bag.py"),
                    src, gt, clean, "/fiv/points"], check=True, stdout=subprocess.DEVNULL)
    with rosbag.Bag(clean) as bag:
        msgs = list(bag.read_messages(return_connection_header=True))
    stamps = sorted({m.header.stamp.to_nsec() for topic, m, _, _ in msgs if topic == "/fiv/points"})
    faults = []
    with rosbag.Bag(os.path.join(outdir, "robust_nan_points.bag"), "w") as out:
        for topic, m, t, conn in msgs:
            if topic == "/fiv/points":
                kind = NAN_FAULTS.get(stamps.index(m.header.stamp.to_nsec()) - BG)
                if kind:
                    pts = np.frombuffer(m.data, np.float32).reshape(-1, 6).copy()
                    rows = slice(None) if kind == "all_nan" else slice(0, None, 3)
                    cols = slice(3, 6) if kind == "nan_normals" else slice(0, 3)
                    pts[rows, cols] = np.nan
                    m.data = pts.tobytes()
                    m.is_dense = False
                    faults.append((kind, m.header.stamp.to_nsec(), len(pts[rows]), len(pts)))
            out.write(topic, m, t, connection_header=conn if topic == "/tf_static" else None)
    assert len(faults) == len(NAN_FAULTS), faults
    with open(os.path.join(outdir, "robust_nan_points.txt"), "w") as fh:
        for kind, s, bad, n in faults:
            fh.write("%s %d %d %d\n" % (kind, s, bad, n))
    for f in (src, gt, clean):
        os.remove(f)


def main():
    fiv_synth, outdir = sys.argv[1], sys.argv[2]
    os.makedirs(outdir, exist_ok=True)
    walker = os.path.join(outdir, "robust_walker.bag")
    synth(fiv_synth, walker, None, OBJ)
    make_bad_input(fiv_synth, outdir)
    make_leaving(fiv_synth, outdir)
    make_nan_points(fiv_synth, outdir)
    # A bag cut mid-chunk: the header points at an index that is not there.
    truncate(walker, os.path.join(outdir, "robust_truncated.bag"), os.path.join(outdir, "robust_truncated.txt"))


if __name__ == "__main__":
    main()
