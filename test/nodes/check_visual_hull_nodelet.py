#!/usr/bin/python3
# rostest check of fluid_in_video/VisualHull on make_visual_hull_test_bag.py's synthetic
# four-camera bag (a textured sphere, r 0.3 m, translating at (0.4, -0.2, 0.1) m/s).
# The checker plays the bag itself, frame by frame (lockstep: each frame's camera_info and
# images, then it waits for the nodelet's /fiv/stats report of that stamp and, after the
# background period, its /fiv/object_mesh), so a loaded machine cannot make the nodelet's
# subscriber queues drop frames. Asserts, with the truth from OUT.bag.json:
#  - one /fiv/object_mesh per processed frame (every frame after the background period), with
#    the input stamp; none for the background frames;
#  - the still-empty frame: an empty mesh (no object);
#  - every object frame: a closed mesh (each edge in exactly two triangles, each directed edge
#    once: consistently oriented), a finite velocity on every vertex; enclosed volume 0.95-1.3x
#    the sphere's (a 4-view hull is larger than the object; measured 1.10), centroid within
#    ~max_centre_error of the true centre (measured <= 5 mm), bounding box 0.58-0.75 m per axis
#    (diameter 0.6 m; measured 0.60-0.67);
#  - velocities: the first object frame zero (no previous frame); every later one: median
#    vertex velocity error below ~max_velocity_error of |v| (measured 4.8-9.6 % at 3 cm voxels;
#    zero velocities would be 100 %);
#  - the frame where cam2's silhouette is empty and the one where cam3's image is 32FC1: the
#    previous frame's shape (same positions and triangles), visible all 0, and an ERROR log line
#    naming the cause and "previous shape kept"; the frames after them are carved again;
#  - rviz markers (/fiv/markers/completion): per sphere frame the hull (ns visual_hull) and the
#    velocity arrows (ns object_velocity, every marker_stride-th vertex, length v * marker_scale),
#    whose median arrow / marker_scale is within ~max_velocity_error of v after the first frame.
import json
import sys
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from fluid_in_video.msg import Mesh, StageStats
from rosgraph_msgs.msg import Log
from visualization_msgs.msg import MarkerArray

from fiv_test_msgs import edge_defects  # this folder


def volume_and_centroid(p, tris):
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    v6 = np.einsum('ij,ij->i', a, np.cross(b, c))  # 6 x signed tetra volumes against the origin
    vol = v6.sum() / 6.0
    centroid = (v6[:, None] * (a + b + c)).sum(0) / (4.0 * v6.sum())
    return vol, centroid


class VisualHullNodeletTest(unittest.TestCase):
    def test_lockstep_synthetic_sphere(self):
        bag_path = rospy.get_param('~bag')
        frame_timeout = rospy.get_param('~frame_timeout', 30.0)  # wall s per frame
        max_centre_error = rospy.get_param('~max_centre_error', 0.015)  # m
        max_velocity_error = rospy.get_param('~max_velocity_error', 0.2)  # fraction of |v|
        with open(bag_path + '.json') as f:
            truth = json.load(f)
        frames = truth['frames']
        vel = np.array(truth['velocity'])
        r = truth['radius']
        by_stamp = {}
        with rosbag.Bag(bag_path) as bag:
            for topic, m, _ in bag.read_messages():
                if topic == '/tf_static':
                    tf_msg = m
                else:
                    by_stamp.setdefault(round(m.header.stamp.to_sec(), 3), []).append((topic, m))
        meshes, stats, errors, markers = {}, {}, [], {}
        marker_stride, marker_scale = rospy.get_param('~marker_stride', 20), rospy.get_param('~marker_scale', 0.2)
        rospy.Subscriber('/fiv/markers/completion', MarkerArray,
                         lambda a: [markers.setdefault(round(m.header.stamp.to_sec(), 3), {}).__setitem__(m.ns, m) for m in a.markers])
        rospy.Subscriber('/fiv/object_mesh', Mesh, lambda m: meshes.setdefault(round(m.header.stamp.to_sec(), 3), []).append(m))
        rospy.Subscriber('/fiv/stats', StageStats,
                         lambda m: stats.setdefault(round(m.header.stamp.to_sec(), 3), m) if m.stage == 'visual_hull' else None)
        rospy.Subscriber('/rosout', Log, lambda m: errors.append(m.msg) if m.level >= Log.ERROR else None)
        tf_pub = rospy.Publisher('/tf_static', tf_msg.__class__, queue_size=1, latch=True)
        tf_pub.publish(tf_msg)
        pubs = {}
        for topic, m in by_stamp[frames[0]['stamp']]:
            pubs[topic] = rospy.Publisher(topic, m.__class__, queue_size=10)
        deadline = time.time() + 60.0  # the nodelet manager loads slowly on a loaded machine
        while time.time() < deadline and not all(p.get_num_connections() > 0 for p in pubs.values()):
            time.sleep(0.2)
        self.assertTrue(all(p.get_num_connections() > 0 for p in pubs.values()), 'the nodelet never subscribed')
        time.sleep(1.0)  # the tf listener's /tf_static connection
        t_start = time.time()
        for fr in frames:
            s = fr['stamp']
            msgs = by_stamp[s]
            for topic, m in msgs:  # camera_info first, so the first processed frame has them
                if topic.endswith('camera_info'):
                    pubs[topic].publish(m)
            time.sleep(0.05)
            for topic, m in msgs:
                if topic.endswith('image_raw'):
                    pubs[topic].publish(m)
            want_mesh = fr['kind'] != 'background'
            deadline = time.time() + frame_timeout
            while time.time() < deadline and not rospy.is_shutdown() and not (s in stats and (s in meshes or not want_mesh)):
                time.sleep(0.02)
            self.assertIn(s, stats, 'stamp %.3f: no /fiv/stats report within %.0f s' % (s, frame_timeout))
        time.sleep(1.0)
        rospy.loginfo('visual_hull rostest: %d frames in %.1f s', len(frames), time.time() - t_start)

        previous = None
        object_frames = 0
        for fr in frames:
            s, kind = fr['stamp'], fr['kind']
            if kind == 'background':
                self.assertNotIn(s, meshes, 'background frame %.3f gave a mesh' % s)
                continue
            self.assertIn(s, meshes, 'stamp %.3f (%s): no /fiv/object_mesh' % (s, kind))
            self.assertEqual(len(meshes[s]), 1, 'stamp %.3f published %d times' % (s, len(meshes[s])))
            m = meshes[s][0]
            n = len(m.positions) // 3
            if kind == 'empty':
                self.assertEqual(n, 0, 'stamp %.3f: the empty scene gave %d vertices' % (s, n))
                continue
            self.assertGreater(n, 500, 'stamp %.3f: %d vertices' % (s, n))
            p = np.array(m.positions, dtype=np.float64).reshape(-1, 3)
            tris = np.array(m.triangles, dtype=np.int64).reshape(-1, 3)
            bad_edges, misoriented = edge_defects(tris)
            self.assertEqual(bad_edges, 0, 'stamp %.3f: %d edges not in exactly two triangles' % (s, bad_edges))
            self.assertEqual(misoriented, 0, 'stamp %.3f: %d edges used twice in the same direction' % (s, misoriented))
            self.assertEqual(len(m.velocities), 3 * n, 'stamp %.3f: velocities on %d of %d vertices' % (s, len(m.velocities) // 3, n))
            v = np.array(m.velocities, dtype=np.float64).reshape(-1, 3)
            self.assertTrue(np.isfinite(v).all(), 'stamp %.3f: non-finite velocities' % s)
            if kind == 'hold':
                self.assertIsNotNone(previous)
                pm = previous
                self.assertEqual(tuple(m.triangles), tuple(pm.triangles), 'stamp %.3f: not the previous shape' % s)
                self.assertTrue(np.array_equal(p, np.array(pm.positions, dtype=np.float64).reshape(-1, 3)),
                                'stamp %.3f: positions differ from the previous shape' % s)
                self.assertEqual(sum(m.visible), 0, 'stamp %.3f: a kept shape is not measured' % s)
                hits = [e for e in errors if all(w in e for w in fr['error'])]
                self.assertTrue(hits, 'stamp %.3f: no error log with %s; errors: %s' % (s, fr['error'], errors))
                rospy.loginfo('visual_hull rostest: %.3f kept the previous shape (%d vertices): "%s"', s, n, hits[0])
                continue
            vol, centroid = volume_and_centroid(p, tris)
            vol_ratio = vol / (4.0 / 3.0 * np.pi * r ** 3)
            centre_error = np.linalg.norm(centroid - np.array(fr['centre']))
            extent = p.max(0) - p.min(0)
            err = np.linalg.norm(v - vel, axis=1) / np.linalg.norm(vel)
            rospy.loginfo('visual_hull rostest: %.3f: %d vertices, %d measured, volume %.3f x sphere, centroid error %.1f mm, '
                          'extent %s m, velocity error median %.1f %% (p90 %.1f %%)', s, n, sum(m.visible), vol_ratio,
                          1000 * centre_error, np.round(extent, 3), 100 * np.median(err), 100 * np.percentile(err, 90))
            self.assertTrue(0.95 < vol_ratio < 1.3, 'stamp %.3f: volume %.3f x the sphere' % (s, vol_ratio))
            self.assertLess(centre_error, max_centre_error, 'stamp %.3f: centroid %s, truth %s' % (s, centroid, fr['centre']))
            self.assertTrue(((extent > 0.58) & (extent < 0.75)).all(), 'stamp %.3f: extent %s' % (s, extent))
            self.assertIn(s, markers, 'stamp %.3f: no /fiv/markers/completion' % s)
            self.assertIn('visual_hull', markers[s])
            self.assertEqual(len(markers[s]['visual_hull'].points), 3 * len(tris), 'stamp %.3f: hull marker' % s)
            arrows = markers[s].get('object_velocity')
            self.assertIsNotNone(arrows, 'stamp %.3f: no velocity arrows' % s)
            self.assertEqual(len(arrows.points), 2 * ((n + marker_stride - 1) // marker_stride), 'stamp %.3f: arrows' % s)
            ab = np.array([[q.x, q.y, q.z] for q in arrows.points]).reshape(-1, 2, 3)
            arrow_v = np.median((ab[:, 1] - ab[:, 0]) / marker_scale, axis=0)
            if object_frames == 0:
                self.assertTrue((v == 0).all(), 'stamp %.3f: the first frame has no previous one: zero velocities' % s)
            else:
                self.assertGreater(sum(m.visible), n // 4, 'stamp %.3f: %d of %d vertices measured' % (s, sum(m.visible), n))
                self.assertLess(np.median(err), max_velocity_error,
                                'stamp %.3f: median velocity error %.1f %% of |v|' % (s, 100 * np.median(err)))
                self.assertLess(np.linalg.norm(arrow_v - vel) / np.linalg.norm(vel), max_velocity_error,
                                'stamp %.3f: median arrow %s m/s, truth %s' % (s, arrow_v, vel))
            object_frames += 1
            previous = m
        self.assertGreaterEqual(object_frames, 3)


if __name__ == '__main__':
    rospy.init_node('check_visual_hull_nodelet')
    rostest.rosrun('fluid_in_video', 'visual_hull_nodelet', VisualHullNodeletTest, sys.argv)
