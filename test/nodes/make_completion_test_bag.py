#!/usr/bin/python3
# Small bag for the completion nodelet's rostest: N frames (default 5) at 15 Hz of a sphere
# (r 0.2 m at 1.5 m) translating at 0.3 m/s along x: its camera-facing half as /fiv/scene_flow
# (positions, outward normals, velocities), exact ray-cast masks of both cameras, and
# camera_info of a rectified 320x240 pair (f 300 px, baseline 0.12 m).
# Usage: make_completion_test_bag.py OUT.bag [N]
import math, sys
import numpy as np
import rosbag
import rospy
from sensor_msgs.msg import Image, CameraInfo
from fluid_in_video.msg import Mesh

W, H, F, B = 320, 240, 300.0, 0.12
out = sys.argv[1]
nf = int(sys.argv[2]) if len(sys.argv) > 2 else 5
vel = np.array([0.3, 0.0, 0.0])


def info(right, t):
    ci = CameraInfo()
    ci.header.stamp = t
    ci.header.frame_id = 'stereo_left_optical'
    ci.width, ci.height, ci.distortion_model, ci.D = W, H, 'plumb_bob', [0.0] * 5
    ci.K = [F, 0, W / 2, 0, F, H / 2, 0, 0, 1]
    ci.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    ci.P = [F, 0, W / 2, -F * B if right else 0, 0, F, H / 2, 0, 0, 0, 1, 0]
    return ci


def mask(c, r, ox, t):
    yy, xx = np.mgrid[0:H, 0:W]
    d = np.stack([(xx - W / 2) / F, (yy - H / 2) / F, np.ones((H, W))], -1)
    cc = c - np.array([ox, 0, 0])
    b = d @ cc
    disc = b * b - (d * d).sum(-1) * (cc @ cc - r * r)
    im = Image()
    im.header.stamp = t
    im.header.frame_id = 'stereo_left_optical'
    im.height, im.width, im.encoding, im.step = H, W, 'mono8', W
    im.data = ((disc > 0) * 255).astype(np.uint8).tobytes()
    return im


with rosbag.Bag(out, 'w') as bag:
    for k in range(nf):
        t = rospy.Time.from_sec(100 + k / 15.0)
        c = np.array([-0.1, 0, 1.5]) + (k / 15.0) * vel
        r = 0.2
        pts, nrm = [], []
        for i in range(1, 48):
            th = math.pi * i / 48
            for j in range(96):
                ph = 2 * math.pi * j / 96
                n = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])
                p = c + r * n
                if n.dot(p) < 0:
                    pts.append(p)
                    nrm.append(n)
        m = Mesh()
        m.header.stamp = t
        m.header.frame_id = 'stereo_left_optical'
        m.positions = [float(x) for x in np.array(pts).ravel()]
        m.normals = [float(x) for x in np.array(nrm).ravel()]
        m.velocities = [float(x) for x in np.tile(vel, len(pts))]
        m.visible = [1] * len(pts)
        bag.write('/fiv/scene_flow', m, t)
        bag.write('/fiv/left/mask', mask(c, r, 0.0, t), t)
        bag.write('/fiv/right/mask', mask(c, r, B, t), t)
        bag.write('/stereo/left/camera_info', info(False, t), t)
        bag.write('/stereo/right/camera_info', info(True, t), t)
print('wrote %s: %d frames' % (out, nf))
