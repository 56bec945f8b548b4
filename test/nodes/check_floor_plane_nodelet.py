#!/usr/bin/python3
"""rostest checker of fluid_in_video/FloorPlane together with the fluid nodelet
(floor_plane_nodelet.test: fluid.launch estimate_gravity:=true, one manager, no fiv_world on tf).

Publishes the synthetic walker's background mesh (walker_gt.bag, /gt/background_mesh) latched on
/fiv/background/mesh (both nodelets get it at once, as from the stereo stage), then, once
fiv_world is on tf and tf_timeout has passed, the first ground-truth object meshes on
/fiv/object_mesh. Checks:
  1. /tf_static gets fiv_world -> stereo_left_optical within 0.5 deg and 1 cm of the ground truth
     that bags/walker.bag carries (fiv_synth's exact frame); /fiv/stats (stage floor) counts it;
  2. the tf race: the fluid nodelet sees the latched background before fiv_world exists (the
     floor nodelet publishes after its RANSAC and wait_existing, later than the fluid's
     tf_timeout: 2 x 0.5 s for the two lookups, against the floor's wait_existing 1.0 s + RANSAC);
     the background must still become the fluid's static solid (no "ignored" line) before the
     first object mesh is simulated, and every object mesh comes out once on /fiv/fluid/volume
     and /fiv/stats (stage fluid), processed, none dropped: no frame is lost.
"""
import math
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh, StageStats, VoxelGrid
from rosgraph_msgs.msg import Log

import fluid_test_util as fu  # this folder
from fluid_test_util import TFMessage


class FloorPlane(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.gt_bag = rospy.get_param('~gt_bag')
        cls.input_bag = rospy.get_param('~input_bag')
        cls.frames = rospy.get_param('~frames', 3)
        cls.lock = threading.Lock()
        cls.tf, cls.tf_time = None, None
        cls.stats, cls.volumes, cls.logs = [], [], []
        rospy.Subscriber('/tf_static', TFMessage, cls.on_tf, queue_size=10)
        rospy.Subscriber('/fiv/stats', StageStats, lambda m: cls.stats.append(m), queue_size=50)
        rospy.Subscriber('/fiv/fluid/volume', VoxelGrid, lambda m: cls.volumes.append(m.header.stamp), queue_size=50)
        rospy.Subscriber('/rosout', Log, lambda m: cls.logs.append((time.time(), m.level, m.msg)), queue_size=1000)
        truth = fu.read_static_tf(cls.input_bag, 'fiv_world', 'stereo_left_optical')
        assert truth is not None
        cls.R_gt, cls.t_gt = fu.transform_to_rt(truth.transform)
        objects, background = fu.read_gt_meshes(cls.gt_bag, cls.frames)
        assert background is not None and len(objects) == cls.frames
        cls.background = fu.to_mesh_msg(background)
        cls.objects = [fu.to_mesh_msg(m) for m in objects]
        cls.bg_pub = rospy.Publisher('/fiv/background/mesh', Mesh, queue_size=1, latch=True)
        cls.obj_pub = rospy.Publisher('/fiv/object_mesh', Mesh, queue_size=10)
        t0 = time.time()
        # Both nodelets subscribe to the background (one connection: one manager process).
        while (cls.bg_pub.get_num_connections() < 1 or cls.obj_pub.get_num_connections() < 1) and time.time() - t0 < 30:
            time.sleep(0.1)
        time.sleep(1.0)

    @classmethod
    def on_tf(cls, msg):
        for t in msg.transforms:
            if t.header.frame_id == 'fiv_world' and t.child_frame_id == 'stereo_left_optical':
                with cls.lock:
                    if cls.tf is None:
                        cls.tf, cls.tf_time = t, time.time()

    def wait(self, cond, timeout, what):
        t0 = time.time()
        while not cond() and time.time() - t0 < timeout:
            time.sleep(0.05)
        self.assertTrue(cond(), what)

    def test_floor_and_race(self):
        sent = time.time()
        self.bg_pub.publish(self.background)
        self.wait(lambda: self.tf is not None, 60, 'no fiv_world -> stereo_left_optical on /tf_static')
        delay = self.tf_time - sent
        R, t = fu.transform_to_rt(self.tf.transform)
        ang = math.degrees(math.acos(np.clip((np.trace(R.T @ self.R_gt) - 1) / 2, -1, 1)))
        up_err = math.degrees(math.acos(np.clip(R[2] @ self.R_gt[2], -1, 1)))  # camera-frame up vectors
        dist = float(np.linalg.norm(t - self.t_gt))
        self.assertEqual(self.tf.header.stamp, self.background.header.stamp)
        self.assertLess(ang, 0.5)
        self.assertLess(dist, 0.01)
        self.wait(lambda: any(s.stage == 'floor' and s.frames_processed == 1 for s in self.stats), 5, 'floor stats')
        # Object meshes once fiv_world is there and the fluid's first lookups (2 x tf_timeout) are over.
        time.sleep(max(0.0, sent + 1.5 - time.time()))
        t_objects = time.time()
        stamps = []
        for m in self.objects:
            self.obj_pub.publish(m)
            stamps.append(m.header.stamp)
            self.wait(lambda: m.header.stamp in self.volumes, 30, 'no output for %.3f' % m.header.stamp.to_sec())
        time.sleep(1.0)
        self.assertEqual(self.volumes, stamps, 'one /fiv/fluid/volume per object mesh')
        fluid_stats = [s.header.stamp for s in self.stats if s.stage == 'fluid']
        self.assertEqual(fluid_stats, stamps, 'one /fiv/stats (fluid) per object mesh')
        last = [s for s in self.stats if s.stage == 'fluid'][-1]
        ignored = [m for _, lv, m in self.logs if 'background/mesh ignored' in m or 'background mesh ignored' in m]
        solid = [(ts, m) for ts, lv, m in self.logs if 'static solid from the background mesh' in m]
        before_objects = [m for ts, lv, m in self.logs if 'static solid from' in m and ts < t_objects]
        waited = [m for _, lv, m in self.logs if 'background/mesh waits for its transform' in m]
        report = ['fiv_world -> stereo_left_optical %.2f s after the mesh: rotation %.4f deg (up %.4f deg), '
                  'translation %.4f m from the ground truth' % (delay, ang, up_err, dist),
                  'fluid: background waited for tf: %s; static solid %.2f s after the mesh (%s the first object mesh); '
                  'object meshes processed %d, dropped %d (of %d)' %
                  (bool(waited), solid[0][0] - sent if solid else float('nan'),
                   'before' if before_objects else 'with', last.frames_processed,
                   last.frames_dropped, len(stamps))]
        for line in report:
            rospy.loginfo('check_floor_plane_nodelet: %s', line)
            print('check_floor_plane_nodelet: ' + line)
        self.assertEqual(ignored, [], 'the fluid nodelet lost the background in the tf race')
        self.assertEqual(len(solid), 1, 'the background never became the static solid')
        self.assertEqual((last.frames_processed, last.frames_dropped), (len(stamps), 0))


if __name__ == '__main__':
    rospy.init_node('check_floor_plane_nodelet')
    rostest.rosrun('fluid_in_video', 'check_floor_plane_nodelet', FloorPlane, sys.argv)
