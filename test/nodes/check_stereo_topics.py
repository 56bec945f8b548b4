#!/usr/bin/env python3
"""rostest checker for launch/segmentation.launch + launch/stereo.launch (either back end):
every pair of the bag must give masks, a disparity, depth, points and a visible mesh with the
pair's stamp; the background geometry must come once (latched); foreground frames must carry
real geometry (valid disparities inside the mask only, a meshed surface with normals)."""
import math
import struct
import sys
import time
import threading
import types
import unittest

import rospy
import rostest
from fluid_in_video.msg import Mesh
from sensor_msgs.msg import Image, PointCloud2

PKG = 'fluid_in_video'


class StereoTopics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        pairs = rospy.get_param('~pairs')
        self.last_stamp = rospy.get_param('~start_time', 1000.0) + (pairs - 0.5) / rospy.get_param('~fps', 15.0)
        self.msgs = {k: [] for k in ('mask', 'rmask', 'disp', 'depth', 'points', 'mesh', 'bgmesh', 'bgdisp')}
        subs = [('/fiv/left/mask', Image, 'mask'), ('/fiv/right/mask', Image, 'rmask'),
                ('/fiv/disparity', rospy.AnyMsg, 'disp'), ('/fiv/depth', Image, 'depth'),
                ('/fiv/points', PointCloud2, 'points'), ('/fiv/visible_mesh', Mesh, 'mesh'),
                ('/fiv/background/mesh', Mesh, 'bgmesh'), ('/fiv/background/disparity', rospy.AnyMsg, 'bgdisp')]
        self.subs = [rospy.Subscriber(t, c, self.cb, k, queue_size=100) for t, c, k in subs]
        # Last: the bag's /tf_static has no other subscriber, and rosbag play
        # --wait-for-subscribers starts only when every bag topic has one.
        self.ready = rospy.Subscriber('/tf_static', rospy.AnyMsg, lambda m: None)

    def cb(self, msg, key):
        if isinstance(msg, rospy.AnyMsg):  # stereo_msgs has no Python package here: read the header stamp
            _, secs, nsecs = struct.unpack('<III', msg._buff[:12])
            msg = types.SimpleNamespace(stamp=rospy.Time(secs, nsecs))
        stamp = msg.stamp if hasattr(msg, 'stamp') else msg.header.stamp
        if stamp.to_sec() > self.last_stamp:  # the player plays a few more pairs to flush its queue
            return
        with self.lock:
            self.msgs[key].append(msg)

    def test_topics(self):
        pairs = rospy.get_param('~pairs')
        background = rospy.get_param('~background_frames', 5)
        timeout = rospy.get_param('~timeout', 200.0)
        start = time.time()
        last, last_count = time.time(), -1
        while time.time() - start < timeout and not rospy.is_shutdown():
            with self.lock:
                count = sum(len(v) for v in self.msgs.values())
                done = len(self.msgs['mask']) >= pairs and len(self.msgs['mesh']) == len(self.msgs['mask'])
            if count != last_count:
                last, last_count = time.time(), count
            if done or (len(self.msgs['mask']) >= pairs - 1 and time.time() - last > 8.0):
                break
            time.sleep(0.5)
        time.sleep(1.0)
        m = self.msgs
        # The player may lose the very first pair while the subscriptions come up; nothing else.
        self.assertGreaterEqual(len(m['mask']), pairs - 1, 'masks: %d for %d pairs, stamps %s' % (len(m['mask']), pairs, [round(x.header.stamp.to_sec() - 1000, 3) for x in m['mask']]))
        for k in ('rmask', 'disp', 'depth', 'points', 'mesh'):
            got = set((x.stamp if k == 'disp' else x.header.stamp).to_sec() for x in m[k])
            missing = [round(x.header.stamp.to_sec() - 1000, 3) for x in m['mask'] if x.header.stamp.to_sec() not in got]
            self.assertEqual(len(m[k]), len(m['mask']), '%s: %d messages for %d masks, missing %s' %
                             (k, len(m[k]), len(m['mask']), missing))
        self.assertEqual(len(m['bgmesh']), 1)
        self.assertEqual(len(m['bgdisp']), 1)
        self.assertGreater(len(m['bgmesh'][0].triangles) // 3, 20000, 'background mesh too small')
        stamps = [x.header.stamp for x in m['mask']]
        self.assertEqual([x.stamp for x in m['disp']], stamps, 'disparity stamps differ from the masks')
        for k in ('depth', 'points', 'mesh'):
            self.assertEqual([x.header.stamp for x in m[k]], stamps, '%s stamps differ from the masks' % k)
        meshed = 0
        pairs = len(m['mask'])
        for i in range(pairs):
            mask = m['mask'][i]
            d = m['depth'][i]  # NaN exactly where the disparity is invalid
            self.assertEqual(d.encoding, '32FC1')
            w, h = d.width, d.height
            vals = struct.unpack('<%df' % (w * h), bytes(d.data))
            valid = [j for j, v in enumerate(vals) if math.isfinite(v)]
            fg = [j for j, v in enumerate(bytes(mask.data)) if v]
            if i < background:
                self.assertEqual(len(valid), 0, 'background frame %d has valid depths' % i)
                continue
            fgset = set(fg)
            self.assertTrue(all(j in fgset for j in valid), 'depth outside the mask in frame %d' % i)
            mesh = m['mesh'][i]
            nv = len(mesh.positions) // 3
            self.assertEqual(len(mesh.normals), len(mesh.positions))
            self.assertEqual(list(mesh.visible), [1] * nv)
            self.assertEqual(m['points'][i].width, nv)
            if len(fg) > 2000 and len(valid) > 0.8 * len(fg) and len(mesh.triangles) // 3 > len(fg):
                meshed += 1
        self.assertGreaterEqual(meshed, int(0.8 * (pairs - background)),
                                'only %d of %d foreground frames were meshed' % (meshed, pairs - background))


if __name__ == '__main__':
    rospy.init_node('check_stereo_topics')
    rostest.rosrun(PKG, 'check_stereo_topics', StereoTopics, sys.argv)
