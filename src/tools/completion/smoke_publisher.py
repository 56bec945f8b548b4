#!/usr/bin/python3
# Smoke publisher for the completion node: N frames (argv[1], default 3) of a translating sphere (visible half as scene_flow mesh) with
# masks and camera_info, then prints what /fiv/object_mesh carries.
import math, sys, time
import numpy as np
import rospy
from sensor_msgs.msg import Image, CameraInfo
from fluid_in_video.msg import Mesh

W, H, F, B = 320, 240, 300.0, 0.12
got = []
def cb(m):
    n = len(m.positions) // 3
    tris = np.array(m.triangles).reshape(-1, 3)
    edges = {}
    for t in tris:
        for k in range(3):
            a, b = int(t[k]), int(t[(k + 1) % 3])
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    bad = sum(1 for c in edges.values() if c != 2)
    v = np.array(m.velocities).reshape(-1, 3)
    got.append((m.header.stamp.to_sec(), n, len(tris), bad, len(m.velocities) // 3, int(sum(m.visible)), v.mean(axis=0)))
rospy.init_node('smoke_pub')
pub_sf = rospy.Publisher('/fiv/scene_flow', Mesh, queue_size=5)
pub_lm = rospy.Publisher('/fiv/left/mask', Image, queue_size=5)
pub_rm = rospy.Publisher('/fiv/right/mask', Image, queue_size=5)
pub_li = rospy.Publisher('/stereo/left/camera_info', CameraInfo, queue_size=5)
pub_ri = rospy.Publisher('/stereo/right/camera_info', CameraInfo, queue_size=5)
rospy.Subscriber('/fiv/object_mesh', Mesh, cb)
time.sleep(2.0)
def info(right):
    ci = CameraInfo(); ci.width = W; ci.height = H; ci.distortion_model = 'plumb_bob'; ci.D = [0]*5
    ci.K = [F, 0, W/2, 0, F, H/2, 0, 0, 1]; ci.R = [1,0,0,0,1,0,0,0,1]
    ci.P = [F, 0, W/2, -F*B if right else 0, 0, F, H/2, 0, 0, 0, 1, 0]
    ci.header.frame_id = 'stereo_left_optical'; return ci
vel = np.array([0.3, 0.0, 0.0])
NF = int(sys.argv[1]) if len(sys.argv) > 1 else 3
for k in range(NF):
    t = rospy.Time.from_sec(100 + k / 15.0)
    c = np.array([-0.1, 0, 1.5]) + (k / 15.0) * vel; r = 0.2
    pts, nrm = [], []
    for i in range(1, 48):
        th = math.pi * i / 48
        for j in range(96):
            ph = 2 * math.pi * j / 96
            n = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])
            p = c + r * n
            if n.dot(p) < 0: pts.append(p); nrm.append(n)
    m = Mesh(); m.header.stamp = t; m.header.frame_id = 'stereo_left_optical'
    m.positions = list(np.array(pts).ravel()); m.normals = list(np.array(nrm).ravel())
    m.velocities = list(np.tile(vel, len(pts))); m.visible = [1] * len(pts)
    def mask(ox):
        yy, xx = np.mgrid[0:H, 0:W]
        X = (xx - W/2) / F; Y = (yy - H/2) / F
        # ray-sphere test
        d = np.stack([X, Y, np.ones_like(X)], -1); cc = c - np.array([ox, 0, 0])
        b = (d @ cc); dd = (d * d).sum(-1); disc = b*b - dd * (cc @ cc - r*r)
        im = Image(); im.header.stamp = t; im.header.frame_id = 'stereo_left_optical'
        im.height, im.width, im.encoding, im.step = H, W, 'mono8', W
        im.data = ((disc > 0) * 255).astype(np.uint8).tobytes(); return im
    li, ri = info(False), info(True); li.header.stamp = t; ri.header.stamp = t
    pub_sf.publish(m); pub_lm.publish(mask(0)); pub_rm.publish(mask(B)); pub_li.publish(li); pub_ri.publish(ri)
    time.sleep(3.0)
time.sleep(3.0)
for g in got: print('stamp %.3f vertices %d triangles %d non-2-edges %d velocities %d visible %d mean v %s' % g)
print('frames received', len(got))
