#!/usr/bin/python3
"""rostest checker for the compositor nodelet (compositor_nodelet.test).

Publishes /stereo/left/camera_info, /stereo/left/image_rect_color, /fiv/background/depth and
/fiv/fluid/volume itself and checks /fiv/composite/image:
  1. no fluid yet: every frame comes back bit-identical, with its stamp;
  2. a liquid ball (level set, camera frame) with the frame's stamp: the frame changes where
     the ball is (>= 3 % of the pixels, all inside the ball's image circle) and nowhere else;
  3. a volume with NaN, and a volume in a frame tf does not know: the frame still comes back,
     unchanged;
  4. a liquid and a smoke volume with one stamp: both show (smoke also around the liquid);
  5. a liquid given only as a surface mesh shows.
"""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh, VoxelGrid
from sensor_msgs.msg import CameraInfo, Image

W, H, F = 160, 120, 120.0


def left_info():
    """The left camera's rectified camera_info, principal point at the pixel grid's centre."""
    info = CameraInfo()
    info.header.frame_id = "stereo_left_optical"
    info.width, info.height = W, H
    cx, cy = (W - 1) / 2.0, (H - 1) / 2.0
    info.K = [F, 0, cx, 0, F, cy, 0, 0, 1]
    info.P = [F, 0, cx, 0, 0, F, cy, 0, 0, 0, 1, 0]
    return info


def make_image(stamp, seed):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, size=(H // 8, W // 8, 3), dtype=np.uint8).repeat(8, 0).repeat(8, 1)
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = "stereo_left_optical"
    msg.height, msg.width, msg.encoding, msg.step = H, W, "rgb8", 3 * W
    msg.data = img.tobytes()
    return msg, img


def ball_volume(stamp, frame="stereo_left_optical", nan=False):
    n, voxel = 32, 0.04
    origin = np.array([-0.62, -0.62, 1.38])
    idx = np.indices((n, n, n)).astype(np.float32)  # z, y, x
    z = origin[2] + voxel * idx[0]
    y = origin[1] + voxel * idx[1]
    x = origin[0] + voxel * idx[2]
    phi = np.sqrt(x * x + y * y + (z - 2.0) ** 2) - 0.4
    if nan:
        phi[3, 4, 5] = np.nan
    msg = VoxelGrid()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.origin.x, msg.origin.y, msg.origin.z = origin
    msg.voxel_size = voxel
    msg.dimensions = [n, n, n]
    msg.quantity = "level_set"
    msg.background = 0.12
    msg.data = phi.astype(np.float32).ravel().tolist()
    return msg


def smoke_volume(stamp, quantity="density"):
    n, voxel = 24, 0.1
    msg = VoxelGrid()
    msg.header.stamp = stamp
    msg.header.frame_id = "stereo_left_optical"
    msg.origin.x, msg.origin.y, msg.origin.z = -1.15, -1.15, 2.55  # a slab z in [2.5, 3.0], beyond the ball
    msg.voxel_size = voxel
    msg.dimensions = [n, n, 5]
    msg.quantity = quantity
    msg.background = 0.0
    msg.data = [2.0] * (n * n * 5)
    return msg


def sphere_mesh(stamp, centre=(0.0, 0.0, 2.0), r=0.4, stacks=24, slices=48):
    """Closed latitude/longitude sphere (poles + rings), outward."""
    cx, cy, cz = centre
    pts = [(cx, cy, cz + r)]
    for i in range(1, stacks):
        th = np.pi * i / stacks
        for j in range(slices):
            ph = 2 * np.pi * j / slices
            pts.append((cx + r * np.sin(th) * np.cos(ph), cy + r * np.sin(th) * np.sin(ph), cz + r * np.cos(th)))
    pts.append((cx, cy, cz - r))
    south = len(pts) - 1
    ring = lambda i, j: 1 + (i - 1) * slices + (j % slices)
    tris = []
    for j in range(slices):
        tris.append((0, ring(1, j), ring(1, j + 1)))
        tris.append((south, ring(stacks - 1, j + 1), ring(stacks - 1, j)))
    for i in range(1, stacks - 1):
        for j in range(slices):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            tris += [(a, c, b), (b, c, d)]
    msg = Mesh()
    msg.header.stamp = stamp
    msg.header.frame_id = "stereo_left_optical"
    msg.positions = [float(v) for p in pts for v in p]
    msg.triangles = [int(v) for t in tris for v in t]
    return msg


class CompositorNodeletTest(unittest.TestCase):
    def setUp(self):
        self.out = {}
        rospy.Subscriber("/fiv/composite/image", Image, lambda m: self.out.__setitem__(m.header.stamp, m), queue_size=50)
        self.info = rospy.Publisher("/stereo/left/camera_info", CameraInfo, queue_size=1, latch=True)
        self.image = rospy.Publisher("/stereo/left/image_rect_color", Image, queue_size=10)
        self.volume = rospy.Publisher("/fiv/fluid/volume", VoxelGrid, queue_size=10)
        self.surface = rospy.Publisher("/fiv/fluid/surface", Mesh, queue_size=10)
        self.bg = rospy.Publisher("/fiv/background/depth", Image, queue_size=1, latch=True)
        self.info.publish(left_info())
        bg = Image()
        bg.height, bg.width, bg.encoding, bg.step = H, W, "32FC1", 4 * W
        bg.data = np.full((H, W), 4.0, np.float32).tobytes()
        self.bg.publish(bg)
        deadline = time.time() + 30
        while time.time() < deadline and (self.image.get_num_connections() == 0 or
                                          self.volume.get_num_connections() == 0):
            time.sleep(0.1)
        self.assertGreater(self.image.get_num_connections(), 0, "the compositor never subscribed")
        time.sleep(1.0)

    def roundtrip(self, stamp, seed):
        msg, img = make_image(stamp, seed)
        self.image.publish(msg)
        deadline = time.time() + 15
        while time.time() < deadline and stamp not in self.out:
            time.sleep(0.02)
        self.assertIn(stamp, self.out, "no composite for stamp %.1f" % stamp.to_sec())
        out = self.out[stamp]
        self.assertEqual((out.width, out.height, out.encoding), (W, H, "rgb8"))
        return img, np.frombuffer(out.data, np.uint8).reshape(H, W, 3)

    def test_every_frame_comes_out(self):
        for k in range(1, 5):  # 1. no fluid yet
            img, out = self.roundtrip(rospy.Time(k), k)
            self.assertTrue(np.array_equal(img, out), "frame %d changed without fluid" % k)
        # 2. a liquid ball with the frame's stamp
        self.volume.publish(ball_volume(rospy.Time(10)))
        time.sleep(0.3)
        img, out = self.roundtrip(rospy.Time(10), 10)
        changed = np.any(np.abs(out.astype(int) - img.astype(int)) > 2, axis=2)
        self.assertGreater(changed.mean(), 0.03, "the liquid did not show")
        # Outside the ball's image circle (radius F*0.4/sqrt(2^2-0.4^2) px, plus a margin) nothing moves.
        r = F * 0.4 / np.sqrt(2.0 ** 2 - 0.4 ** 2) + 2.0
        v, u = np.indices((H, W))
        outside = (u - (W - 1) / 2.0) ** 2 + (v - (H - 1) / 2.0) ** 2 > r * r
        self.assertEqual(int(changed[outside].sum()), 0, "pixels changed outside the liquid")
        # 3. bad volumes: still published, unchanged
        self.volume.publish(ball_volume(rospy.Time(11), nan=True))
        time.sleep(0.3)
        img, out = self.roundtrip(rospy.Time(11), 11)
        self.assertTrue(np.array_equal(img, out), "a NaN grid must leave the frame unchanged")
        self.volume.publish(ball_volume(rospy.Time(12), frame="nowhere"))
        time.sleep(0.3)
        img, out = self.roundtrip(rospy.Time(12), 12)
        self.assertTrue(np.array_equal(img, out), "a grid without tf must leave the frame unchanged")
        # 4. liquid and smoke with one stamp (plus an ignored temperature grid): both rendered
        self.volume.publish(ball_volume(rospy.Time(13)))
        self.volume.publish(smoke_volume(rospy.Time(13)))
        self.volume.publish(smoke_volume(rospy.Time(13), quantity="temperature"))
        time.sleep(0.5)
        img, out = self.roundtrip(rospy.Time(13), 13)
        changed = np.any(np.abs(out.astype(int) - img.astype(int)) > 2, axis=2)
        self.assertGreater(changed[~outside].mean(), 0.5, "the liquid did not show")
        self.assertGreater(changed[outside].mean(), 0.5, "the smoke did not show around the liquid")
        # 5. the liquid as a surface mesh, newer than the level set of 13 (smoke of 14: empty)
        self.surface.publish(sphere_mesh(rospy.Time(14), centre=(-0.55, 0.0, 2.0), r=0.3))
        empty = smoke_volume(rospy.Time(14))
        empty.data = [0.0] * len(empty.data)
        self.volume.publish(empty)
        time.sleep(0.5)
        img, out = self.roundtrip(rospy.Time(14), 14)
        changed = np.any(np.abs(out.astype(int) - img.astype(int)) > 2, axis=2)
        cu = (W - 1) / 2.0 + F * -0.55 / 2.0
        in_new = (u - cu) ** 2 + (v - (H - 1) / 2.0) ** 2 < (0.8 * F * 0.3 / np.sqrt(4.0 - 0.09)) ** 2
        old_right = ~outside & (u > (W - 1) / 2.0 + 5)
        self.assertGreater(changed[in_new].mean(), 0.5, "the liquid surface mesh did not show")
        self.assertEqual(int(changed[old_right].sum()), 0, "the older level set was rendered instead of the mesh")


if __name__ == "__main__":
    rospy.init_node("check_compositor")
    rostest.rosrun("fluid_in_video", "compositor_nodelet", CompositorNodeletTest, sys.argv)
