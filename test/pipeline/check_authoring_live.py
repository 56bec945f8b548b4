#!/usr/bin/env python3
"""rostest checker of interactive authoring: rviz-like feedback on the EmitterMarkers server
(move beyond the domain, menu "enabled" twice) changes the published set /fiv/fluid/emitters;
edits on that topic change the running FluidNodelet's smoke: a disabled emitter adds none, a
moved one adds it at its new place. Empty object meshes drive the simulation clock."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh, VoxelGrid
from visualization_msgs.msg import InteractiveMarkerFeedback as Feedback
from visualization_msgs.msg import InteractiveMarkerInit, Marker, MarkerArray

S = 0.70710678


class AuthoringLive(unittest.TestCase):
    def setUp(self):
        self.vols, self.sets, self.init = [], [], []
        rospy.Subscriber('/fiv/fluid/volume', VoxelGrid, self.vols.append)
        rospy.Subscriber('/fiv/fluid/emitters', MarkerArray, self.sets.append)
        rospy.Subscriber('/fiv/fiv_emitters/update_full', InteractiveMarkerInit, self.init.append)
        self.pub_mesh = rospy.Publisher('/fiv/object_mesh', Mesh, queue_size=10)
        self.pub_set = rospy.Publisher('/fiv/fluid/emitters', MarkerArray, queue_size=1, latch=True)
        self.pub_fb = rospy.Publisher('/fiv/fiv_emitters/feedback', Feedback, queue_size=10)
        self.k = 0
        end = time.time() + 30
        while time.time() < end and (self.pub_mesh.get_num_connections() == 0 or not self.sets or not self.init
                                     or self.pub_fb.get_num_connections() == 0):
            time.sleep(0.1)

    def step(self, n):
        for _ in range(n):
            m = Mesh()
            m.header.frame_id = 'fiv_world'
            m.header.stamp = rospy.Time(1000) + rospy.Duration(0.1 * self.k)
            self.k += 1
            before = len(self.vols)
            self.pub_mesh.publish(m)
            end = time.time() + 20
            while len(self.vols) == before and time.time() < end:
                time.sleep(0.02)
            self.assertGreater(len(self.vols), before, 'no /fiv/fluid/volume for an object mesh')

    def smoke(self):  # total density and its x centroid
        v = self.vols[-1]
        d = np.array(v.data).reshape(v.dimensions[2], v.dimensions[1], v.dimensions[0])
        xs = v.origin.x + v.voxel_size * np.arange(v.dimensions[0])
        tot = d.sum()
        return tot, ((d.sum(axis=(0, 1)) * xs).sum() / tot if tot > 0 else float('nan'))

    def send_set(self, x, on):
        a = MarkerArray()
        m = Marker()
        m.header.frame_id = 'fiv_world'
        m.ns, m.id = 'fiv_emitters', 0
        m.action = Marker.ADD if on else Marker.DELETE
        m.pose.position.x, m.pose.position.y, m.pose.position.z = x, 0.5, 0.3
        m.pose.orientation.y, m.pose.orientation.w = -S, S  # x-axis -> +z
        a.markers.append(m)
        self.pub_set.publish(a)
        time.sleep(0.5)

    def feedback(self, event, **kw):
        f = Feedback()
        f.header.frame_id = 'fiv_world'
        f.client_id = 'check'
        f.marker_name = 'emitter_0'
        f.event_type = event
        f.pose.position.x, f.pose.position.y, f.pose.position.z = 0.6, 0.4, 2.5  # z beyond the domain
        f.pose.orientation.z, f.pose.orientation.w = S, S  # x-axis -> +y
        for k, v in kw.items():
            setattr(f, k, v)
        n = len(self.sets)
        self.pub_fb.publish(f)
        end = time.time() + 5
        while len(self.sets) == n and time.time() < end:
            time.sleep(0.02)
        self.assertGreater(len(self.sets), n, 'no /fiv/fluid/emitters after feedback')
        return self.sets[-1].markers[0]

    def test_markers_and_live_emitters(self):
        self.assertTrue(self.init, 'no interactive marker server')
        self.assertEqual([m.name for m in self.init[-1].markers], ['emitter_0'])
        self.assertIn('enabled', self.init[-1].markers[0].menu_entries[0].title)
        m0 = self.sets[-1].markers[0]  # the scene as it is
        self.assertAlmostEqual(m0.pose.position.x, 0.25, places=6)
        self.assertEqual(m0.action, Marker.ADD)

        self.step(4)
        tot, cx = self.smoke()
        self.assertGreater(tot, 0.0)
        self.assertAlmostEqual(cx, 0.25, delta=0.08)
        self.send_set(0.25, False)
        t1, _ = self.smoke()
        self.step(3)
        t2, _ = self.smoke()
        self.assertLess(abs(t2 - t1), 0.05 * t1, 'disabled emitter still emits')
        self.send_set(0.75, True)
        self.step(4)
        t3, cx3 = self.smoke()
        rospy.loginfo('smoke %.1f at x %.3f; disabled %.1f -> %.1f; moved to 0.75: %.1f at x %.3f', tot, cx, t1, t2,
                      t3, cx3)
        self.assertGreater(t3, t2 + 0.5 * tot, 'moved emitter does not emit')
        self.assertGreater(cx3, 0.4, 'new smoke not at the new place')

        m = self.feedback(Feedback.POSE_UPDATE)
        self.assertAlmostEqual(m.pose.position.x, 0.6, places=6)
        self.assertAlmostEqual(m.pose.position.z, 1.0, places=6)  # clamped into the domain
        self.assertAlmostEqual(m.pose.orientation.z, S, places=3)
        self.assertEqual(m.action, Marker.ADD)
        self.assertEqual(self.feedback(Feedback.MENU_SELECT, menu_entry_id=1).action, Marker.DELETE)
        self.assertEqual(self.feedback(Feedback.MENU_SELECT, menu_entry_id=1).action, Marker.ADD)


if __name__ == '__main__':
    rospy.init_node('check_authoring_live')
    rostest.rosrun('fluid_in_video', 'authoring_live', AuthoringLive, sys.argv)
