#!/usr/bin/env python3
"""rostest checker: feeds fluid_in_video/Segmentation bad and degenerate pairs (wrong
encoding, different sizes, a frame of another size than the background, an empty scene, an
all-foreground frame) after the two background pairs and checks /fiv/stats counts and the
published masks."""
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import StageStats
from sensor_msgs.msg import Image

W, H = 64, 48


def image(arr, enc, stamp):
    m = Image()
    m.header.stamp = stamp
    m.height, m.width = arr.shape[:2]
    m.encoding = enc
    m.step = arr.strides[0]
    m.data = arr.tobytes()
    return m


class BadInput(unittest.TestCase):
    def setUp(self):
        self.stats, self.masks = [], []
        rospy.Subscriber('/fiv/stats', StageStats, lambda m: self.stats.append(m) if m.stage == 'segmentation' else None)
        rospy.Subscriber('/fiv/left/mask', Image, lambda m: self.masks.append(m))
        self.pl = rospy.Publisher('/stereo/left/image_rect_color', Image, queue_size=10)
        self.pr = rospy.Publisher('/stereo/right/image_rect_color', Image, queue_size=10)
        rng = np.random.RandomState(5)
        self.bg = rng.randint(30, 220, (H, W, 3)).astype(np.uint8)
        self.t = 50.0

    def send(self, left, right, enc='rgb8'):
        self.t += 0.1
        st = rospy.Time.from_sec(self.t)
        self.pl.publish(image(left, enc, st))
        self.pr.publish(image(right, enc, st))

    def wait_stats(self, n, timeout=20.0):
        t0 = time.time()
        while len(self.stats) < n and time.time() - t0 < timeout:
            time.sleep(0.1)
        self.assertGreaterEqual(len(self.stats), n, 'no /fiv/stats for pair %d' % n)
        return self.stats[n - 1]

    def test_bad_input(self):
        time.sleep(2.0)
        for k in range(2):                                              # 1, 2: background pairs
            self.send(self.bg, self.bg)
        s = self.wait_stats(2)
        self.assertEqual((s.frames_processed, s.frames_dropped), (2, 0))
        # Refused pairs come after the background: the background period is decided by stamp,
        # so refused empty-scene pairs before it would leave it without pairs (no model).
        grey = self.bg[:, :, 0].astype(np.uint16) * 256                # mono8 is taken (grey rgb8)
        self.send(grey, grey, 'mono16')                                 # 3: wrong encoding
        self.assertEqual(self.wait_stats(3).frames_dropped, 1)
        self.send(self.bg, self.bg[:40].copy())                         # 4: sizes differ
        self.assertEqual(self.wait_stats(4).frames_dropped, 2)
        small = np.zeros((24, 32, 3), np.uint8)
        self.send(small, small)                                         # 5: other size than the background
        self.assertEqual(self.wait_stats(5).frames_dropped, 3)
        bgr = self.bg[:, :, ::-1].copy()                                # the same colours, declared bgr8
        self.send(bgr, bgr, 'bgr8')                                     # 6: empty scene
        obj = self.bg.copy()
        obj[:, :] = (255, 0, 255)
        self.send(obj, obj)                                             # 7: all foreground
        s = self.wait_stats(7)
        self.assertEqual((s.frames_processed, s.frames_dropped), (4, 3))
        time.sleep(1.0)
        self.assertEqual(len(self.masks), 4)
        empty = np.frombuffer(bytes(self.masks[2].data), np.uint8)
        full = np.frombuffer(bytes(self.masks[3].data), np.uint8)
        self.assertEqual(self.masks[2].encoding, 'mono8')
        self.assertEqual(int((empty > 0).sum()), 0, 'the empty scene must give an empty mask')
        self.assertGreater((full > 0).mean(), 0.95, 'an all-foreground frame must give a full mask')


if __name__ == '__main__':
    rospy.init_node('check_segmentation_bad_input')
    rostest.rosrun('fluid_in_video', 'check_segmentation_bad_input', BadInput, sys.argv)
