#!/usr/bin/python3
"""Makes the bags of the input-convention tests through pipeline.launch (issue 15, items 2 and 7):
bags as a stereo driver records them, and bad input the pipeline must survive, from one fiv_synth
walker (160x120, BG background + OBJ object pairs; make_robustness_bags.py's helpers).

  make_input_bags.py FIV_SYNTH OUTDIR

A driver's conventions (every bag below except robust_no_background.bag has them):
  each camera_info in its own optical frame (the right one in stereo_right_optical), and seq
  numbers that differ between the cameras (right = left + 1000).

OUTDIR/input_driver.bag        the driver conventions, fiv_world still in /tf_static
OUTDIR/input_no_world.bag      /tf_static holds only stereo_left_optical -> stereo_right_optical
OUTDIR/input_unrectified.bag   raw images: plumb_bob distortion (k1 -0.22, k2 0.06, p1, p2), a
                               non-identity R per camera, K != P (image_proc/rectify undoes it)
OUTDIR/input_bgr8.bag          both images bgr8
OUTDIR/input_mono8.bag         both images mono8
OUTDIR/input_size_change.bag   from object pair SIZE_AT on, the images and camera_info are 240x180
OUTDIR/input_zero_baseline.bag the right camera_info's P[3] is 0 (no baseline)
OUTDIR/input_no_background.bag the walker is there from the first pair (no empty-scene pairs)
OUTDIR/input_bags.txt          "<bag> <first stamp ns> <frames> <first changed stamp ns or 0>" per bag
"""
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_robustness_bags as rb  # noqa: E402

import cv2  # noqa: E402

W, H, BG, OBJ = rb.W, rb.H, rb.BG, 10
SIZE_AT = 4
BIG_W, BIG_H = 240, 180
LEFT, RIGHT, LINFO, RINFO = rb.LEFT, rb.RIGHT, rb.LINFO, rb.RINFO
# Lens and rectifying rotations of the unrectified bag (one per camera).
DIST = {LEFT: [-0.22, 0.06, 0.0012, -0.0008, 0.0], RIGHT: [-0.20, 0.05, -0.0010, 0.0006, 0.0]}
ROT = {LEFT: (0.012, -0.018, 0.006), RIGHT: (-0.010, 0.015, -0.004)}  # Rodrigues vectors (rad)
RAW_F = 1.04  # raw focal length / rectified focal length


def synth(fiv_synth, out, frames, background, width=W, height=H):
    """fiv_synth walker (seed 3): `background` empty pairs, then `frames` object pairs."""
    cmd = [fiv_synth, "--scene", "walker", "--seed", "3", "--width", str(width), "--height", str(height),
           "--frames", str(frames), "--background-frames", str(background), "--compression", "none", "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def driverize(frames, other, keep_world=True):
    """Each camera_info in its own frame, right seq = left seq + 1000; without fiv_world in /tf_static."""
    for f in frames.values():
        if RINFO in f and RIGHT in f:
            f[RINFO].header.frame_id = f[RIGHT].header.frame_id
        for t in (RIGHT, RINFO):
            if t in f:
                f[t].header.seq += 1000
    if keep_world:
        return other
    kept = []
    for topic, msg, t in other:
        if topic == "/tf_static":
            msg.transforms = [tf for tf in msg.transforms if tf.header.frame_id != "fiv_world"]
            assert msg.transforms, "no camera transform left"
        kept.append((topic, msg, t))
    return kept


def unrectify(frames):
    """Raw images whose rectification (K, D, R -> P) is the synthetic pair."""
    maps = {}
    for s in sorted(frames):
        f = frames[s]
        for img_t, info_t in ((LEFT, LINFO), (RIGHT, RINFO)):
            info = f[info_t]
            P = np.array(info.P, np.float64).reshape(3, 4)
            if img_t not in maps:
                K = np.array([[RAW_F * P[0, 0], 0, P[0, 2] + 2.0], [0, RAW_F * P[1, 1], P[1, 2] - 1.5], [0, 0, 1]])
                R, _ = cv2.Rodrigues(np.array(ROT[img_t], np.float64))
                D = np.array(DIST[img_t], np.float64)
                # Where each raw pixel lands in the rectified image (raw = rect o that map).
                u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
                pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
                rect = cv2.undistortPoints(pts, K, D, R=R, P=P[:, :3]).reshape(H, W, 2).astype(np.float32)
                maps[img_t] = (K, D, R, rect)
            K, D, R, rect = maps[img_t]
            raw = cv2.remap(rb.array(f[img_t]), rect[:, :, 0], rect[:, :, 1], cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
            rb.set_array(f[img_t], raw)
            info.K = list(K.ravel())
            info.D = list(D)
            info.R = list(R.ravel())
            info.distortion_model = "plumb_bob"


def recode(frames, encoding):
    for f in frames.values():
        for t in (LEFT, RIGHT):
            rgb = rb.array(f[t])
            if encoding == "bgr8":
                rb.set_array(f[t], np.ascontiguousarray(rgb[:, :, ::-1]), "bgr8")
            else:
                grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
                rb.set_array(f[t], np.ascontiguousarray(grey), "mono8")


def main():
    fiv_synth, outdir = sys.argv[1], sys.argv[2]
    os.makedirs(outdir, exist_ok=True)
    src = os.path.join(outdir, "tmp_input_src.bag")
    listing = []

    def emit(name, frames, other, changed=0):
        rb.write(os.path.join(outdir, name), frames, other)
        listing.append("%s %d %d %d" % (name, min(frames), len(frames), changed))

    def fresh(keep_world=True):
        frames, other = rb.read_frames(src)
        return frames, driverize(frames, other, keep_world)

    synth(fiv_synth, src, OBJ, BG)
    emit("input_driver.bag", *fresh())
    emit("input_no_world.bag", *fresh(keep_world=False))
    frames, other = fresh()
    unrectify(frames)
    emit("input_unrectified.bag", frames, other)
    for enc in ("bgr8", "mono8"):
        frames, other = fresh()
        recode(frames, enc)
        emit("input_%s.bag" % enc, frames, other)
    frames, other = fresh()
    for f in frames.values():
        f[RINFO].P = list(f[RINFO].P[:3]) + [0.0] + list(f[RINFO].P[4:])
    emit("input_zero_baseline.bag", frames, other)

    # The same sequence rendered at 240x180: its pairs replace the small ones from SIZE_AT on.
    big = os.path.join(outdir, "tmp_input_big.bag")
    synth(fiv_synth, big, OBJ, BG, BIG_W, BIG_H)
    frames, other = fresh()
    big_frames, _ = rb.read_frames(big)
    driverize(big_frames, [])
    stamps = sorted(frames)
    assert stamps == sorted(big_frames), "the two renderings have different stamps"
    changed = stamps[BG + SIZE_AT]
    for s in stamps[BG + SIZE_AT:]:
        frames[s] = big_frames[s]
    emit("input_size_change.bag", frames, other, changed)
    os.remove(big)

    nobg = os.path.join(outdir, "tmp_input_nobg.bag")
    synth(fiv_synth, nobg, BG + OBJ, 0)
    frames, other = rb.read_frames(nobg)
    emit("input_no_background.bag", frames, other)
    os.remove(nobg)
    os.remove(src)
    with open(os.path.join(outdir, "input_bags.txt"), "w") as fh:
        fh.write("\n".join(listing) + "\n")


if __name__ == "__main__":
    main()
