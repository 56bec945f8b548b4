#!/usr/bin/python3
# Synthetic multi-camera bag for the visual-hull nodelet's rostest (visual_hull_nodelet.test):
# four calibrated 320x240 cameras (f 250 px, no distortion) at 3 m from the z axis, 1.5 m high,
# looking at (0, 0, 0.5) in fiv_world (z up), the layout of test_hull_velocity.cpp. A sphere
# (r 0.3 m, centre (0, 0, 0.6) at the first object frame) translates at (0.4, -0.2, 0.1) m/s,
# 10 frames per second; its surface carries a texture fixed to the sphere (the optic flow needs
# it) in red/green, blue 230; the background is a static grey pattern (blue <= 80), so the
# per-camera segmenter separates them cleanly.
# Frames (stamps 100 + k/10 s):
#   k < BG            empty scene (the nodelet's background model: background_frames = BG)
#   k = BG            still empty: no object, an empty mesh expected
#   k = BG+1 ..       the sphere; at k = BG+4 camera cam2 shows the empty scene only (an empty
#                     silhouette while the others see the sphere), at k = BG+6 cam3's image is
#                     32FC1 (an unsupported encoding): both times an error and the previous
#                     shape expected
# Writes /camN/image_raw (rgb8), /camN/camera_info, /tf_static (fiv_world -> camN_optical) like
# fiv_make_multicam_bag, and OUT.bag.json: per stamp the kind of frame and the true sphere.
# Usage: make_visual_hull_test_bag.py OUT.bag [BG=3] [OBJECT_FRAMES=7]
import json
import math
import sys

import numpy as np
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from genpy.dynamic import generate_dynamic
from sensor_msgs.msg import CameraInfo, Image

# tf2_msgs has no Python package on Debian (only C++ headers): the class from its definition
# (the same md5 as tf2_msgs/TFMessage, so roscpp's tf listener accepts it).
TFMessage = generate_dynamic('tf2_msgs/TFMessage', 'geometry_msgs/TransformStamped[] transforms\n' + '=' * 80 +
                             '\nMSG: geometry_msgs/TransformStamped\n' + TransformStamped._full_text)['tf2_msgs/TFMessage']

W, H, F = 320, 240, 250.0
RADIUS = 0.3
C0 = np.array([0.0, 0.0, 0.6])
VEL = np.array([0.4, -0.2, 0.1])
FPS = 10.0
HOLD_CAMERA = 1  # cam2: empty silhouette
BAD_ENCODING_CAMERA = 2  # cam3: 32FC1 image


def look_at(centre):
    z = np.array([0.0, 0.0, 0.5]) - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z])  # rows: world -> camera rotation


def quaternion(R):
    # Rotation matrix -> (x, y, z, w); R here is camera -> world (the child frame's pose).
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return x, y, z, w


def texture(q):
    # Grey levels fixed to the sphere (object frame, metres): wavelengths 4-9 cm, 3-7 px here.
    return (128 + 38 * np.sin(95 * q[..., 0] + 31 * q[..., 1]) + 38 * np.sin(120 * q[..., 1] - 47 * q[..., 2]) +
            30 * np.sin(150 * q[..., 2] + 67 * q[..., 0]))


def background(cam_index):
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
    g = 60 + 12 * np.sin(0.21 * xx + 0.7 * cam_index) + 8 * np.sin(0.17 * yy + 0.05 * xx)
    return np.clip(np.stack([g + 5, g, g - 5], -1), 0, 255).astype(np.uint8)


def render(R, centre_cam, sphere_centre):
    img = background_cache[id(R)].copy()
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
    dc = np.stack([(xx - W / 2) / F, (yy - H / 2) / F, np.ones((H, W))], -1)
    d = dc @ R  # world directions (R^T d_cam), row vectors
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    oc = centre_cam - sphere_centre
    b = d @ oc
    disc = b * b - (oc @ oc - RADIUS * RADIUS)
    hit = disc > 0
    s = -b - np.sqrt(np.where(hit, disc, 0))
    hit &= s > 0
    q = centre_cam + s[..., None] * d - sphere_centre
    g = np.clip(texture(q), 0, 255)
    img[hit, 0] = g[hit].astype(np.uint8)
    img[hit, 1] = g[hit].astype(np.uint8)
    img[hit, 2] = 230
    return img


out = sys.argv[1]
nbg = int(sys.argv[2]) if len(sys.argv) > 2 else 3
nobj = int(sys.argv[3]) if len(sys.argv) > 3 else 7
names = ['cam%d' % (i + 1) for i in range(4)]
cams = []
background_cache = {}
for i in range(4):
    a = i * math.pi / 2 + 0.3
    centre = np.array([3 * math.cos(a), 3 * math.sin(a), 1.5])
    R = look_at(centre)
    cams.append((R, centre))
    background_cache[id(R)] = background(i)

truth = {'radius': RADIUS, 'velocity': VEL.tolist(), 'background_frames': nbg, 'frames': []}
with rosbag.Bag(out, 'w') as bag:
    t0 = rospy.Time.from_sec(100.0)
    tfm = TFMessage()
    for name, (R, centre) in zip(names, cams):
        ts = TransformStamped()
        ts.header.stamp = t0
        ts.header.frame_id = 'fiv_world'
        ts.child_frame_id = name + '_optical'
        ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = centre
        q = quaternion(R.T)
        ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z, ts.transform.rotation.w = q
        tfm.transforms.append(ts)
    bag.write('/tf_static', tfm, t0)
    for k in range(nbg + 1 + nobj):
        t = rospy.Time.from_sec(100.0 + k / FPS)
        error = []  # substrings of the ERROR log line expected for this frame
        if k < nbg:
            kind, sc = 'background', None
        elif k == nbg:
            kind, sc = 'empty', None
        else:
            kind = 'object'
            if k == nbg + 4:
                kind, error = 'hold', ['empty silhouette in ' + names[HOLD_CAMERA], 'previous shape kept']
            elif k == nbg + 6:
                kind, error = 'hold', [names[BAD_ENCODING_CAMERA] + " image: encoding '32FC1'", 'previous shape kept']
            sc = C0 + ((k - nbg - 1) / FPS) * VEL
        truth['frames'].append({'stamp': round(t.to_sec(), 3), 'kind': kind, 'centre': None if sc is None else sc.tolist(),
                                'error': error})
        for i, (name, (R, centre)) in enumerate(zip(names, cams)):
            ci = CameraInfo()
            ci.header.stamp = t
            ci.header.frame_id = name + '_optical'
            ci.width, ci.height, ci.distortion_model, ci.D = W, H, 'plumb_bob', [0.0] * 5
            ci.K = [F, 0, W / 2, 0, F, H / 2, 0, 0, 1]
            ci.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
            ci.P = [F, 0, W / 2, 0, 0, F, H / 2, 0, 0, 0, 1, 0]
            bag.write('/%s/camera_info' % name, ci, t)
            show = sc is not None and not (k == nbg + 4 and i == HOLD_CAMERA)
            pixels = render(R, centre, sc) if show else background_cache[id(R)]
            im = Image()
            im.header = ci.header
            if k == nbg + 6 and i == BAD_ENCODING_CAMERA:
                im.height, im.width, im.encoding, im.step = H, W, '32FC1', 4 * W
                im.data = pixels[..., 0].astype(np.float32).tobytes()
            else:
                im.height, im.width, im.encoding, im.step = H, W, 'rgb8', 3 * W
                im.data = pixels.tobytes()
            bag.write('/%s/image_raw' % name, im, t)
with open(out + '.json', 'w') as f:
    json.dump(truth, f, indent=1)
