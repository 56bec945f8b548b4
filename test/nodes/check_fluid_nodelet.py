#!/usr/bin/python3
"""rostest checker of fluid_in_video/Fluid (fluid_nodelet.test).

Publishes fiv_world -> stereo_left_optical on /tf_static (the one bags/two_objects.bag carries)
and the first ground-truth object meshes of the synthetic two_objects scene (two_objects_gt.bag,
/gt/object_mesh: a turning crate and a ball) on /fiv/object_mesh, one at a time, then three bad
meshes (open, NaN velocities, outside the domain), an empty one (no object in view: a frame, not
a drop) and a good mesh again. The scene
(fluid_nodelet_scene.yaml) is a 0.44 m pool round the crate. (The walker's limbs are thinner than
the two cells of mirror images in the published level set, see liquid_inside: the crate is not.)
Checks:
  1. exactly one message per object-mesh stamp on /fiv/fluid/surface, /fiv/fluid/volume,
     /fiv/markers/fluid and /fiv/stats (stage fluid), stamped with it, in the documented frames;
  2. no liquid inside the object: of the cells deeper than 2 dx inside the object mesh and below
     the pool's surface (>= 30 of them, so the check can fail), at most 10 % have liquid
     (phi < -dx/2), from the second frame on; in the first (the pool is seeded through the crate
     before any mesh, no step yet) >= 90 % have: the check sees liquid where there is some;
  3. the surface mesh is closed and consistently oriented (each edge used twice, once each way);
  4. each bad mesh: the frame still comes out (dropped on /fiv/stats), one /rosout line names the
     reason, and the last valid solid is kept (no liquid inside the last good mesh, which a lost
     solid would let the pool flood within the 0.27 s of the four bad frames).
"""
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from fluid_in_video.msg import Mesh, StageStats, VoxelGrid
from rosgraph_msgs.msg import Log
from visualization_msgs.msg import Marker

import fluid_test_util as fu  # this folder
from fluid_test_util import TFMessage

TOPICS = [('/fiv/fluid/surface', Mesh), ('/fiv/fluid/volume', VoxelGrid), ('/fiv/markers/fluid', Marker),
          ('/fiv/stats', StageStats)]
DEPTH_CELLS = 2.0  # see liquid_inside
POOL_TOP = 0.40    # m: below the pool's surface (0.44 m in fluid_nodelet_scene.yaml, minus a cell)
MAX_WET = 0.1      # fraction of those deep cells that may hold liquid
BAD = [('open', 'not closed'), ('nan', 'non-finite'), ('outside', 'outside the fluid domain')]


class FluidNodelet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.frames = rospy.get_param('~frames', 4)
        cls.gt_bag = rospy.get_param('~gt_bag')
        cls.input_bag = rospy.get_param('~input_bag')
        cls.frame_timeout = rospy.get_param('~frame_timeout', 30.0)
        cls.lock = threading.Lock()
        cls.got = {t: [] for t, _ in TOPICS}
        cls.logs = []
        for topic, typ in TOPICS:
            rospy.Subscriber(topic, typ, cls.store(topic), queue_size=50)
        rospy.Subscriber('/rosout', Log, lambda m: cls.logs.append((m.level, m.msg)), queue_size=1000)
        tf = fu.read_static_tf(cls.input_bag, 'fiv_world', 'stereo_left_optical')
        assert tf is not None, 'no fiv_world -> stereo_left_optical on /tf_static of %s' % cls.input_bag
        cls.R, cls.t = fu.transform_to_rt(tf.transform)
        cls.tf_pub = rospy.Publisher('/tf_static', TFMessage, queue_size=1, latch=True)
        cls.tf_pub.publish(TFMessage(transforms=[tf]))
        cls.mesh_pub = rospy.Publisher('/fiv/object_mesh', Mesh, queue_size=10)
        objects, _ = fu.read_gt_meshes(cls.gt_bag, cls.frames + 2)
        assert len(objects) == cls.frames + 2, 'walker_gt.bag has %d object meshes' % len(objects)
        cls.objects = [fu.to_mesh_msg(m) for m in objects]
        t0 = time.time()
        while cls.mesh_pub.get_num_connections() == 0 and time.time() - t0 < 30:
            time.sleep(0.1)
        time.sleep(0.5)

    @classmethod
    def store(cls, topic):
        def cb(m):
            if topic == '/fiv/stats' and m.stage != 'fluid':
                return
            with cls.lock:
                cls.got[topic].append(m)
        return cb

    def count(self, topic, stamp):
        with self.lock:
            return sum(1 for m in self.got[topic] if m.header.stamp == stamp)

    def last(self, topic, stamp):
        with self.lock:
            return [m for m in self.got[topic] if m.header.stamp == stamp][-1]

    def send(self, mesh):
        self.mesh_pub.publish(mesh)
        t0 = time.time()
        while time.time() - t0 < self.frame_timeout:
            if all(self.count(t, mesh.header.stamp) >= 1 for t, _ in TOPICS):
                return
            time.sleep(0.05)
        self.fail('frame %.3f: outputs after %.0f s: %s' % (mesh.header.stamp.to_sec(), self.frame_timeout,
                  {t: self.count(t, mesh.header.stamp) for t, _ in TOPICS}))

    def world_mesh(self, mesh):
        v, tris = fu.mesh_arrays(mesh)
        self.assertEqual(mesh.header.frame_id, 'stereo_left_optical')
        return v @ self.R.T + self.t, tris

    def liquid_inside(self, vol, solid):
        """Liquid inside the solid. The published level set is mirrored across solid surfaces (so
        that the surface meets a solid without a dip): mirror images lie within dx of the surface
        and splat one more cell, so liquid is only looked for in cells deeper than DEPTH_CELLS * dx
        inside the solid, below the pool's surface (POOL_TOP), where a leaking or lost solid fills.
        Returns (deep cells there, of them with liquid (phi < -dx/2), liquid volume m^3)."""
        self.assertEqual(vol.header.frame_id, 'fiv_world')
        self.assertEqual(vol.quantity, 'level_set')
        phi, centres, dx = fu.grid_arrays(vol)
        self.assertTrue(np.all(np.isfinite(phi)))
        v, tris = solid
        deep = fu.deep_inside_cells(v, tris, centres[0], dx, tuple(vol.dimensions), DEPTH_CELLS * dx)
        deep &= (centres[:, 2] < POOL_TOP).reshape(deep.shape)
        wet = deep & (phi < -0.5 * dx)
        return int(deep.sum()), int(wet.sum()), float(np.sum(phi < 0)) * dx ** 3

    def check_surface(self, stamp):
        s = self.last('/fiv/fluid/surface', stamp)
        self.assertEqual(s.header.frame_id, 'stereo_left_optical')
        v, tris = fu.mesh_arrays(s)
        self.assertGreater(len(tris), 100, 'no liquid surface')
        self.assertTrue(np.all(np.isfinite(v)))
        open_edges, misoriented = fu.edge_defects(tris)
        self.assertEqual((open_edges, misoriented), (0, 0), 'surface at %.3f not closed' % stamp.to_sec())
        mk = self.last('/fiv/markers/fluid', stamp)
        self.assertEqual(mk.type, Marker.TRIANGLE_LIST)
        self.assertEqual(len(mk.points), len(tris) * 3)
        return len(tris)

    def check_solid_kept(self, what, stamp, counts, matches, last_good, report):
        """After a mesh the stage keeps the last solid for: the stats' (processed, dropped), exactly
        one /rosout line that matches, no liquid inside the last good mesh; returns the line."""
        s = self.last('/fiv/stats', stamp)
        self.assertEqual((s.frames_processed, s.frames_dropped), counts, what)
        t0 = time.time()
        while not any(matches(msg) for _, msg in self.logs) and time.time() - t0 < 3:
            time.sleep(0.05)
        lines = [msg for _, msg in self.logs if matches(msg)]
        self.assertEqual(len(lines), 1, '%s mesh: /rosout lines %s' % (what, lines))
        deep, wet, total = self.liquid_inside(self.last('/fiv/fluid/volume', stamp), last_good)
        report.append('%s %.3f: liquid %.4f m3, %d of %d deep cells of the last good mesh hold liquid; log "%s"' %
                      (what, stamp.to_sec(), total, wet, deep, lines[0][:110]))
        self.assertLessEqual(wet, MAX_WET * deep, 'the last valid solid was not kept (%s)' % what)
        self.check_surface(stamp)
        return lines[0]

    def test_fluid_nodelet(self):
        stamps, report = [], []
        good = self.objects[:self.frames]
        last_good = None
        # Good frames: every output, no liquid in the figure, closed surface.
        for m in good:
            self.send(m)
            stamps.append(m.header.stamp)
            last_good = self.world_mesh(m)
            deep, wet, total = self.liquid_inside(self.last('/fiv/fluid/volume', m.header.stamp), last_good)
            ntri = self.check_surface(m.header.stamp)
            report.append('good %.3f: liquid %.4f m3, %d of %d submerged cells deep in the object hold liquid, '
                          'surface %d triangles' % (m.header.stamp.to_sec(), total, wet, deep, ntri))
            self.assertGreaterEqual(deep, 30, 'too few deep submerged cells: the inside check would be empty')
            if m is good[0]:
                # The pool was seeded before the first mesh, through the crate, and that frame has no
                # step yet: the check must see that liquid (it can fail).
                self.assertGreaterEqual(wet, 0.9 * deep, report[-1])
            else:
                self.assertLessEqual(wet, MAX_WET * deep, report[-1])
        s = self.last('/fiv/stats', stamps[-1])
        self.assertEqual((s.frames_processed, s.frames_dropped), (self.frames, 0))
        # Bad meshes at the next stamps: published, counted dropped, named in the log, solid kept.
        dt = self.objects[1].header.stamp - self.objects[0].header.stamp
        stamp = stamps[-1]
        for i, (kind, reason) in enumerate(BAD):
            stamp = stamp + dt
            m = fu.to_mesh_msg(self.objects[self.frames])
            m.header.stamp = stamp
            n = len(m.positions) // 3
            if kind == 'open':
                m.triangles = m.triangles[:-30]
            elif kind == 'nan':
                m.velocities = list(m.velocities)
                m.velocities[3 * (n // 2) + 1] = float('nan')
            else:
                m.positions = [p + (20.0 if k % 3 == 2 else 0.0) for k, p in enumerate(m.positions)]  # 20 m away
            self.send(m)
            stamps.append(stamp)
            line = self.check_solid_kept('bad (%s)' % kind, stamp, (self.frames, i + 1),
                                         lambda msg, r=reason: r in msg and 'rejected' in msg, last_good, report)
            self.assertIn('keeping the last valid solid', line)
        # An empty mesh is no object in view (completion's background frames): a frame, not a drop,
        # one INFO line; the last solid stays.
        m = fu.to_mesh_msg(self.objects[self.frames])
        stamp = stamp + dt
        m.header.stamp = stamp
        m.positions, m.normals, m.velocities, m.visible, m.triangles = [], [], [], [], []
        self.send(m)
        stamps.append(stamp)
        self.check_solid_kept('empty', stamp, (self.frames + 1, len(BAD)), lambda msg: 'no object mesh' in msg,
                              last_good, report)
        # Good again.
        m = fu.to_mesh_msg(self.objects[self.frames + 1])
        m.header.stamp = stamp + dt
        self.send(m)
        stamps.append(m.header.stamp)
        deep, wet, total = self.liquid_inside(self.last('/fiv/fluid/volume', m.header.stamp), self.world_mesh(m))
        self.assertLessEqual(wet, MAX_WET * deep)
        s = self.last('/fiv/stats', m.header.stamp)
        self.assertEqual((s.frames_processed, s.frames_dropped), (self.frames + 2, len(BAD)))
        time.sleep(1.0)  # duplicates would arrive now
        for topic, _ in TOPICS:
            with self.lock:
                got = [x.header.stamp for x in self.got[topic]]
            self.assertEqual(got, stamps, '%s: one message per object mesh, in order' % topic)
        for line in report:
            rospy.loginfo('check_fluid_nodelet: %s', line)
            print('check_fluid_nodelet: ' + line)


if __name__ == '__main__':
    rospy.init_node('check_fluid_nodelet')
    rostest.rosrun('fluid_in_video', 'check_fluid_nodelet', FluidNodelet, sys.argv)
