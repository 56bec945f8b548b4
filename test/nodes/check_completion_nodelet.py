#!/usr/bin/python3
# rostest check of the completion nodelet on make_completion_test_bag.py's bag: one
# /fiv/object_mesh per input stamp (~frames, stamps 100 + k/15 s), every mesh closed (each
# edge in exactly two triangles), a velocity on every vertex, the mean velocity within 10 % of
# the sphere's 0.3 m/s along x.
import sys
import time
import unittest
import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh


class CompletionNodeletTest(unittest.TestCase):
    def test_every_stamp_closed_with_velocities(self):
        frames = rospy.get_param('~frames', 5)
        timeout = rospy.get_param('~timeout', 150.0)
        got = {}

        def cb(m):
            got.setdefault(round(m.header.stamp.to_sec(), 3), []).append(m)

        rospy.Subscriber('/fiv/object_mesh', Mesh, cb)
        expected = [round(100 + k / 15.0, 3) for k in range(frames)]
        # Wall time: the simulated clock stops when the bag ends.
        deadline = time.time() + timeout
        while not rospy.is_shutdown() and len(got) < frames and time.time() < deadline:
            time.sleep(0.2)
        time.sleep(2.0)
        self.assertEqual(sorted(got.keys()), expected, 'stamps received: %s' % sorted(got.keys()))
        for s in expected:
            self.assertEqual(len(got[s]), 1, 'stamp %.3f published %d times' % (s, len(got[s])))
            m = got[s][0]
            n = len(m.positions) // 3
            self.assertGreater(n, 100, 'stamp %.3f: %d vertices' % (s, n))
            tris = np.array(m.triangles, dtype=np.int64).reshape(-1, 3)
            e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
            _, counts = np.unique(e, axis=0, return_counts=True)
            self.assertTrue((counts == 2).all(), 'stamp %.3f: %d edges not in exactly two triangles' % (s, (counts != 2).sum()))
            self.assertEqual(len(m.velocities), 3 * n)
            v = np.array(m.velocities).reshape(-1, 3).mean(axis=0)
            self.assertLess(np.linalg.norm(v - np.array([0.3, 0, 0])), 0.03, 'stamp %.3f: mean velocity %s' % (s, v))


if __name__ == '__main__':
    rospy.init_node('check_completion_nodelet')
    rostest.rosrun('fluid_in_video', 'completion_nodelet', CompletionNodeletTest, sys.argv)
