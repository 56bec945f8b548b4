#!/usr/bin/env python3
"""rostest checker: feeds fluid_in_video/Stereo bad and degenerate input directly
(no camera_info, wrong encoding, different sizes, empty mask, all-foreground mask) and checks
that each bad pair is counted as dropped on /fiv/stats, each good one processed with the right
(possibly empty) result, and that the nodelet keeps running."""
import math
import struct
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh, StageStats
from sensor_msgs.msg import CameraInfo, Image

import fiv_test_msgs  # this folder

W, H, FX, B = 64, 48, 100.0, 0.1


image = fiv_test_msgs.image


def info(right):
    return fiv_test_msgs.info(right, W, H, FX, B)


class BadInput(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.stats, self.meshes = [], []
        rospy.Subscriber('/fiv/stats', StageStats, lambda m: self.stats.append(m) if m.stage == 'stereo' else None)
        rospy.Subscriber('/fiv/visible_mesh', Mesh, lambda m: self.meshes.append(m))
        self.pub = {k: rospy.Publisher(t, c, queue_size=10, latch=(c is CameraInfo)) for k, t, c in [
            ('l', '/stereo/left/image_rect_color', Image), ('r', '/stereo/right/image_rect_color', Image),
            ('m', '/fiv/left/mask', Image), ('li', '/stereo/left/camera_info', CameraInfo),
            ('ri', '/stereo/right/camera_info', CameraInfo)]}
        rng = np.random.RandomState(3)
        self.left = rng.randint(0, 255, (H, W, 3)).astype(np.uint8)
        self.right = np.roll(self.left, -4, axis=1).copy()  # a plane at 4 px
        self.t = 100.0

    def send(self, left, right, mask, lenc='rgb8', renc='rgb8'):
        self.t += 0.1
        st = rospy.Time.from_sec(self.t)
        self.pub['l'].publish(image(left, lenc, st))
        self.pub['r'].publish(image(right, renc, st))
        self.pub['m'].publish(image(mask, 'mono8', st))

    def wait_stats(self, n, timeout=20.0):
        t0 = time.time()
        while len(self.stats) < n and time.time() - t0 < timeout:
            time.sleep(0.1)
        self.assertGreaterEqual(len(self.stats), n, 'no /fiv/stats for pair %d' % n)
        return self.stats[n - 1]

    def test_bad_input(self):
        time.sleep(2.0)  # connections
        full = np.full((H, W), 255, np.uint8)
        self.send(self.left, self.right, full)                       # 1: no camera_info yet
        s = self.wait_stats(1)
        self.assertEqual((s.frames_processed, s.frames_dropped), (0, 1))
        self.pub['li'].publish(info(False))
        self.pub['ri'].publish(info(True))
        time.sleep(1.0)
        self.send(self.left, self.right, full)                       # 2: background pair (bgr/rgb alike)
        s = self.wait_stats(2)
        self.assertEqual((s.frames_processed, s.frames_dropped), (1, 1))
        grey = self.left[:, :, 0].astype(np.uint16) * 256            # mono8 is taken (grey rgb8)
        self.send(grey, grey, full, 'mono16', 'mono16')              # 3: wrong encoding
        s = self.wait_stats(3)
        self.assertEqual(s.frames_dropped, 2)
        self.send(self.left, self.right[:, :60].copy(), full)         # 4: sizes differ
        s = self.wait_stats(4)
        self.assertEqual(s.frames_dropped, 3)
        n0 = len(self.meshes)
        self.send(self.left, self.right, np.zeros((H, W), np.uint8))  # 5: no foreground
        s = self.wait_stats(5)
        self.assertEqual((s.frames_processed, s.frames_dropped), (2, 3))
        self.send(self.left, self.right, full, 'bgr8', 'bgr8')       # 6: all foreground
        s = self.wait_stats(6)
        self.assertEqual((s.frames_processed, s.frames_dropped), (3, 3))
        time.sleep(1.0)
        self.assertEqual(len(self.meshes) - n0, 2)
        self.assertEqual(len(self.meshes[-2].triangles), 0, 'empty mask must give an empty mesh')
        # All foreground: the plane at 4 px (z = 100 * 0.1 / 4 = 2.5 m) is meshed.
        z = self.meshes[-1].positions[2::3]
        self.assertGreater(len(self.meshes[-1].triangles) // 3, W * H)
        self.assertLess(abs(float(np.median(z)) - 2.5), 0.05)


if __name__ == '__main__':
    rospy.init_node('check_stereo_bad_input')
    rostest.rosrun('fluid_in_video', 'check_stereo_bad_input', BadInput, sys.argv)
