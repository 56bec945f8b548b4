#!/usr/bin/python3
"""rostest checker of the bad-input matrix on the whole pipeline (issue 8), four modes:

  mode=matrix     robust_bad_input.bag: faults at the stamps listed in ~faults
                  (make_robustness_bags.py). Per fault kind one test: a WARN/ERROR line on
                  /rosout that names the fault's frame and says what is wrong (FAULT_LOG), at most
                  ~max_lines such lines for that frame, and the next good frames still come out of
                  the video writer. Plus: every good frame comes out, no stage process died.
  mode=leaving    robust_leaving.bag (the walker leaves the view): every frame comes out, no stage
                  died, and once nothing of the object is left a WARN/ERROR line says so.
  mode=truncated  robust_truncated.bag (cut mid-chunk): the player reindexes a copy and says so in
                  exactly one WARN that calls the bag truncated and names the number of messages
                  recovered, which must be those of the complete chunks (~truncated file of
                  make_robustness_bags.py); no FATAL; exactly the frames of the complete chunks are
                  written, in order; the player ends by itself, every stage stays up.
  mode=nan_points robust_nan_points.bag (input:=pointcloud, clouds with NaN points / NaN normals /
                  all NaN, ~nan file): per NaN cloud one WARN/ERROR line naming the frame and
                  saying NaN (at most ~max_lines lines naming it); every frame is composited and
                  written; the clouds that still hold valid points give a non-empty object mesh,
                  and so do at least ~object_fraction of the other object frames; no stage died.

Private parameters: mode, bag, faults (matrix), log_required (matrix: space-separated fault kinds
whose log line is asserted; the others are reported only), truncated (truncated), nan (nan_points),
object_fraction (nan_points, default 0.8), max_lines (default 4), wait_s (default 240),
background_frames (default 5), ns (pipeline.launch ns:=, default /fiv: the nodes and topics are
under it).
"""
import os
import re
import sys
import time
import unittest

import rosbag
import rospy
import rostest
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from check_pipeline_output import in_pipeline, node_alive, rosout_file_logs  # this folder

# What the line of each fault must say (besides naming the frame).
FAULT_LOG = {
    "wrong_encoding": r"encoding.*mono16|mono16.*encoding",
    "mismatched_size": r"80x60|differ in size|size",
    "missing_info": r"camera_info",
    "unsync_stamps": r"unsynchroni[sz]ed",
    "all_empty": r"no object|empty|0 points|stereo missing",
    "all_foreground": r"foreground",
    "nan_depth": r"disparit|textureless|invalid|depth|0 points|stereo missing",
}
STAGE_NODES = ["fiv_manager", "segmentation", "stereo", "scene_flow", "completion", "fiv_fluid", "compositor",
               "fiv_video_writer"]  # under ~ns
# input:=pointcloud runs no segmentation / stereo / scene_flow.
POINTCLOUD_NODES = ["fiv_manager", "completion", "fiv_fluid", "compositor", "fiv_video_writer", "fiv_cloud_player"]


def stamp_texts(ns):
    """How log lines write a stamp: %.3f and %.6f of the seconds."""
    sec = ns / 1e9
    return ("%.3f" % sec, "%.6f" % sec)


class Run:
    """Everything one pipeline run leaves on the graph."""
    logs, written, composite, meshes = [], [], [], {}
    ran = False
    player_seen = False
    alive = {}

    @classmethod
    def record(cls, wait_s, nodes):
        if cls.ran:
            return
        cls.ran = True
        # /rosout itself: rostest starts no rosout node (no /rosout_agg, no rosout.log).
        rospy.Subscriber("/rosout", Log, lambda m: cls.logs.append((m.level, m.name, m.msg)), queue_size=1000)
        rospy.Subscriber(in_pipeline("fiv_video_writer/written"), Header, lambda m: cls.written.append(m.stamp.to_nsec()),
                         queue_size=1000)
        rospy.Subscriber(in_pipeline("composite/image"), Image, lambda m: cls.composite.append(m.header.stamp.to_nsec()),
                         queue_size=100)
        from fluid_in_video.msg import Mesh  # generated in the devel space
        rospy.Subscriber(in_pipeline("object_mesh"), Mesh, lambda m: cls.meshes.__setitem__(
            m.header.stamp.to_nsec(), (len(m.positions) // 3, len(m.triangles) // 3)), queue_size=100)
        # Last: the player waits for a subscriber here before the first pair (start_topics).
        cls.ready = rospy.Subscriber("/fiv_test/checker_ready", Image, lambda m: None)
        deadline = time.time() + wait_s
        while time.time() < deadline:
            alive = node_alive(in_pipeline("fiv_player"))
            cls.player_seen |= alive
            if cls.player_seen and not alive:
                break
            # A player that dies at once (bad bag) is never seen alive: its FATAL line tells.
            if any(level >= Log.FATAL and "fiv_player" in name for level, name, _ in cls.logs):
                break
            time.sleep(0.3)
        time.sleep(1.5)  # stragglers
        path, logs = rosout_file_logs({m for _, _, m in cls.logs})
        cls.logs.extend(logs)
        rospy.loginfo("check_pipeline_bad_input: %d log lines (%s %s)", len(cls.logs), path, os.path.exists(path))
        cls.alive = {n: node_alive(n) for n in nodes}
        cls.player_alive = node_alive(in_pipeline("fiv_player"))


class BadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.mode = rospy.get_param("~mode", "matrix")
        cls.bag = rospy.get_param("~bag")
        cls.max_lines = int(rospy.get_param("~max_lines", 4))
        cls.background = int(rospy.get_param("~background_frames", 5))
        Run.record(float(rospy.get_param("~wait_s", 240)),
                   [in_pipeline(n) for n in (POINTCLOUD_NODES if cls.mode == "nan_points" else STAGE_NODES)])
        cls.faults = {}
        if cls.mode == "matrix":
            with open(rospy.get_param("~faults")) as fh:
                for line in fh:
                    kind, stamp = line.split()
                    cls.faults[kind] = int(stamp)
            cls.log_required = set(rospy.get_param("~log_required", " ".join(FAULT_LOG)).split())
        if cls.mode == "nan_points":
            with open(rospy.get_param("~nan")) as fh:
                for line in fh:
                    kind, stamp, bad, total = line.split()
                    cls.faults[kind] = (int(stamp), int(bad), int(total))
        if cls.mode != "truncated":
            with rosbag.Bag(cls.bag) as bag:
                cls.stamps = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(
                    topics=["/stereo/left/image_raw"])})
        for level, name, msg in Run.logs:
            if level >= Log.WARN:
                rospy.loginfo("seen on /rosout: [%s] %s", name, msg[:300])

    def lines_naming(self, ns):
        texts = stamp_texts(ns)
        return [(name, msg) for level, name, msg in Run.logs if level >= Log.WARN and any(t in msg for t in texts)]

    def check_stages_alive(self):
        dead = [n for n, ok in Run.alive.items() if not ok]
        self.assertEqual(dead, [], "stage processes gone after the run (crashed?)")

    # ---------------------------------------------------------------- matrix
    def fault(self, kind):
        if self.mode != "matrix":
            self.skipTest("matrix mode only")
        self.assertIn(kind, self.faults, "fault %s not in the bag's fault list" % kind)
        ns = self.faults[kind]
        lines = self.lines_naming(ns)
        matching = [l for l in lines if re.search(FAULT_LOG[kind], l[1], re.I)]
        rospy.loginfo("fault %s at %.6f: %d WARN/ERROR lines name the frame, %d say what: %s", kind, ns / 1e9,
                      len(lines), len(matching), matching[:2])
        if kind in self.log_required:
            self.assertTrue(matching, "%s at %.6f: no WARN/ERROR line names the frame and matches /%s/ (lines naming "
                            "it: %s)" % (kind, ns / 1e9, FAULT_LOG[kind], lines))
        self.assertLessEqual(len(lines), self.max_lines, "%s: a flood of lines for one frame: %s" % (kind, lines))
        # The launch keeps running: the next two good pairs come out of the video writer.
        good = [s for s in self.stamps if s > ns and s not in self.faults.values()][:2]
        self.assertEqual(len(good), 2, "no good pairs after %s in the bag" % kind)
        missing = [s / 1e9 for s in good if s not in set(Run.written)]
        self.assertEqual(missing, [], "%s: good frames after it not written" % kind)

    def test_wrong_encoding(self):
        self.fault("wrong_encoding")

    def test_mismatched_size(self):
        self.fault("mismatched_size")

    def test_missing_camera_info(self):
        self.fault("missing_info")

    def test_unsynchronized_stamps(self):
        self.fault("unsync_stamps")

    def test_all_empty_frame(self):
        self.fault("all_empty")

    def test_all_foreground_frame(self):
        self.fault("all_foreground")

    def test_nan_depth_textureless(self):
        self.fault("nan_depth")

    def test_every_good_frame_and_no_crash(self):
        if self.mode in ("truncated", "nan_points"):
            self.skipTest("matrix and leaving modes only (test_truncated_bag / test_nan_points check theirs)")
        self.check_stages_alive()
        self.assertTrue(Run.player_seen, "the player never came up")
        self.assertFalse(Run.player_alive, "the player did not end by itself")
        self.assertEqual(Run.written, sorted(set(Run.written)), "writer acks out of order or duplicated")
        faulty = set(self.faults.values())
        missing = [s / 1e9 for s in self.stamps if s not in faulty and s not in set(Run.written)]
        self.assertEqual(missing, [], "good frames not written (%d of %d written)" % (len(Run.written),
                                                                                      len(self.stamps)))

    # ---------------------------------------------------------------- leaving
    def test_object_leaving_the_view(self):
        if self.mode != "leaving":
            self.skipTest("leaving mode only")
        # Once the object is cut by the border (~gone file of make_robustness_bags.py: the first
        # stamp without any object pixel, the first with the object cut) a stage must say that
        # nothing (usable) of it is left, naming a frame; stages throttle, so one line for the run
        # of empty frames is enough. No frame floods.
        with open(rospy.get_param("~gone")) as fh:
            gone, leaving = (int(v) for v in fh.read().split(":")[0].split())
        empty = [s for s in self.stamps if s >= gone]
        self.assertGreater(len(empty), 0, "the object never leaves the view in %s" % self.bag)
        said = [(s / 1e9, m) for s in self.stamps if s >= leaving for _, m in self.lines_naming(s)
                if re.search(FAULT_LOG["all_empty"], m, re.I)]
        rospy.loginfo("leaving: cut from %.6f, gone from %.6f (%d frames); lines: %s", leaving / 1e9, gone / 1e9,
                      len(empty), said)
        self.assertTrue(said, "no WARN/ERROR line says the object is gone from %.6f (cut) / %.6f (gone)" % (
            leaving / 1e9, gone / 1e9))
        for s in self.stamps:
            lines = self.lines_naming(s)
            self.assertLessEqual(len(lines), self.max_lines, "a flood of lines for %.6f: %s" % (s / 1e9, lines))

    # ---------------------------------------------------------------- truncated
    def test_truncated_bag(self):
        if self.mode != "truncated":
            self.skipTest("truncated mode only")
        with open(rospy.get_param("~truncated")) as fh:
            rows = [line.split() for line in fh]
        messages = int(next(v for k, v in rows if k == "messages"))
        frames = [int(v) for k, v in rows if k == "frame"]
        fatal = [m for level, name, m in Run.logs if level >= Log.FATAL and "fiv_player" in name]
        warn = [m for level, name, m in Run.logs if level == Log.WARN and "fiv_player" in name and
                re.search(r"truncated", m) and self.bag in m]
        rospy.loginfo("truncated: WARN %s; FATAL %s; %d of %d recoverable frames written", warn, fatal,
                      len(Run.written), len(frames))
        self.assertEqual(fatal, [], "the player gave up on the truncated bag")
        self.assertEqual(len(warn), 1, "one clear WARN that calls %s truncated, not %d: %s" % (self.bag, len(warn), warn))
        m = re.search(r"recovered (\d+) messages", warn[0])
        self.assertTrue(m, "the WARN does not say how many messages were recovered: %s" % warn[0])
        self.assertEqual(int(m.group(1)), messages, "recovered messages vs those of the complete chunks")
        self.assertGreater(len(frames), self.background + 2, "too few complete frames in the cut bag")
        self.assertEqual(Run.written, frames, "written frames vs the complete frames of the cut bag (%d vs %d)" % (
            len(Run.written), len(frames)))
        self.assertTrue(Run.player_seen, "the player never came up")
        self.assertFalse(Run.player_alive, "the player did not end by itself")
        self.check_stages_alive()

    # ---------------------------------------------------------------- nan_points
    def test_nan_points(self):
        if self.mode != "nan_points":
            self.skipTest("nan_points mode only")
        for kind, (ns, bad, total) in sorted(self.faults.items()):
            lines = self.lines_naming(ns)
            said = [l for l in lines if re.search(r"NaN|not finite|non-finite", l[1], re.I)]
            rospy.loginfo("%s at %.6f (%d of %d points NaN): %s", kind, ns / 1e9, bad, total, lines)
            self.assertTrue(said, "%s at %.6f: no WARN/ERROR line names the frame and says NaN: %s" % (
                kind, ns / 1e9, lines))
            self.assertLessEqual(len(lines), self.max_lines, "%s: a flood of lines for one frame: %s" % (kind, lines))
            if bad < total:  # the valid points still make the object
                n = Run.meshes.get(ns, (0, 0))
                self.assertGreater(n[1], 0, "%s at %.6f: no object mesh from its %d valid points (%s)" % (
                    kind, ns / 1e9, total - bad, n))
        self.check_stages_alive()
        self.assertTrue(Run.player_seen, "the player never came up")
        self.assertFalse(Run.player_alive, "the player did not end by itself")
        self.assertEqual(sorted(set(Run.composite)), self.stamps, "composites vs input frames")
        self.assertEqual(Run.written, self.stamps, "written frames vs input frames")
        objects = [s for s in self.stamps[self.background:] if s not in {f[0] for f in self.faults.values()}]
        with_mesh = [s for s in objects if Run.meshes.get(s, (0, 0))[1] > 0]
        rospy.loginfo("nan_points: %d of %d clean object frames with a mesh", len(with_mesh), len(objects))
        self.assertGreaterEqual(len(with_mesh), float(rospy.get_param("~object_fraction", 0.8)) * len(objects),
                                "clean object frames without a mesh")


if __name__ == "__main__":
    rospy.init_node("check_pipeline_bad_input")
    rostest.rosrun("fluid_in_video", "check_pipeline_bad_input", BadInput, sys.argv)
