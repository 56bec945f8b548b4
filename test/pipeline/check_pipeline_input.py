#!/usr/bin/python3
"""rostest checker of one input-convention / bad-input case through pipeline.launch (issue 15,
items 1, 2 and 7; bags from make_input_bags.py). Asserts:

  - exactly ~log_count lines (default 1) on /rosout at ~log_level or above (default WARN) match
    ~log_regex: the one clear line of the case ("" = no line asserted);
  - no line matches ~forbid_regex (default: the lockstep player waiting out its timeout, any
    FATAL): no stage makes the player wait, nothing gives up;
  - every frame of the bag reaches the video: the writer acknowledges each stamp, in order, and
    output_dir/composite.mp4, closed by stopping the manager at the end, has that many frames
    (ffprobe);
  - every stage process is alive at the end and the player ended by itself;
  - at least ~min_fluid (default 0) frames have a non-empty /fiv/fluid/surface and at most
    ~max_fluid (default: no bound) do; at least ~min_objects (default 0) a non-empty
    /fiv/object_mesh;
  - ~kill (a node name, e.g. /fiv/fiv_sgbm_manager): that process is SIGKILLed once the writer has
    acknowledged object frame ~kill_after (default 3); it must come back under a new pid.

Private parameters: bag, output_dir, log_regex, log_level (INFO | WARN | ERROR), log_count,
forbid_regex, min_fluid, max_fluid, min_objects, background_frames (5), kill, kill_after, wait_s
(240), nodes (space-separated stage nodes that must be alive; default the stereo pipeline's), ns
(pipeline.launch ns:=, default /fiv: the /fiv/ names above are under it).
"""
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import rosbag
import rosnode
import rospy
import rostest
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from check_pipeline_output import (LOG_LEVELS as LEVELS, in_pipeline, node_alive, node_pid,  # this folder
                                   rosout_file_logs)

NODES = "fiv_manager segmentation stereo scene_flow completion fiv_fluid compositor fiv_video_writer"  # under ~ns
FORBID = r"no message stamped .* within|giving up|not written"



def ffprobe_frames(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                          "stream=nb_read_frames", "-of", "csv=p=0", path], capture_output=True, text=True)
    return int(out.stdout.strip()) if out.returncode == 0 and out.stdout.strip().isdigit() else -1


class InputCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.bag = rospy.get_param("~bag")
        with rosbag.Bag(cls.bag) as bag:
            cls.stamps = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(
                topics=["/stereo/left/image_raw"])})
        cls.logs, cls.written, cls.fluid, cls.objects = [], [], {}, {}
        rospy.Subscriber("/rosout", Log, lambda m: cls.logs.append((m.level, m.name, m.msg)), queue_size=1000)
        rospy.Subscriber(in_pipeline("fiv_video_writer/written"), Header, lambda m: cls.written.append(m.stamp.to_nsec()),
                         queue_size=1000)
        from fluid_in_video.msg import Mesh  # generated in the devel space
        rospy.Subscriber(in_pipeline("fluid/surface"), Mesh, lambda m: cls.fluid.__setitem__(
            m.header.stamp.to_nsec(), len(m.triangles) // 3), queue_size=100)
        rospy.Subscriber(in_pipeline("object_mesh"), Mesh, lambda m: cls.objects.__setitem__(
            m.header.stamp.to_nsec(), len(m.triangles) // 3), queue_size=100)
        # Last: the player waits for a subscriber here before the first pair (start_topics).
        cls.ready = rospy.Subscriber("/fiv_test/checker_ready", Image, lambda m: None)
        kill = rospy.get_param("~kill", "")
        background = int(rospy.get_param("~background_frames", 5))
        kill_at = cls.stamps[min(len(cls.stamps) - 1, background + int(rospy.get_param("~kill_after", 3)))]
        cls.killed_pid = cls.respawned_pid = None
        seen = False
        deadline = time.time() + float(rospy.get_param("~wait_s", 240))
        while time.time() < deadline:
            alive = node_alive(in_pipeline("fiv_player"))
            seen |= alive
            if seen and not alive:
                break
            if kill and cls.killed_pid is None and kill_at in cls.written:
                cls.killed_pid = node_pid(kill)
                if cls.killed_pid:
                    os.kill(cls.killed_pid, signal.SIGKILL)
                    rospy.loginfo("check_pipeline_input: SIGKILL %s (pid %d)", kill, cls.killed_pid)
            if cls.killed_pid and cls.respawned_pid is None:
                pid = node_pid(kill)
                if pid and pid != cls.killed_pid:
                    cls.respawned_pid = pid
            time.sleep(0.2)
        cls.player_seen = seen
        time.sleep(1.5)  # stragglers
        # With a rosout node (plain roslaunch) lines logged before this node subscribed are in its file.
        cls.logs.extend(rosout_file_logs({m for _, _, m in cls.logs})[1])
        cls.alive = {n: node_alive(n) for n in rospy.get_param("~nodes", " ".join(in_pipeline(n) for n in NODES.split())).split()}
        cls.player_alive = node_alive(in_pipeline("fiv_player"))
        # Unload the writer (stop its manager): the mp4 is closed then.
        rosnode.kill_nodes([in_pipeline("fiv_manager")])
        video = os.path.join(rospy.get_param("~output_dir"), "composite.mp4")
        cls.video_frames, deadline = -1, time.time() + 30
        while time.time() < deadline and cls.video_frames < 0:
            if not node_alive(in_pipeline("fiv_manager")):
                cls.video_frames = ffprobe_frames(video)
            time.sleep(0.5)
        for level, name, msg in cls.logs:
            if level >= Log.WARN:
                rospy.loginfo("seen on /rosout: [%s] %s", name, msg[:400])

    def test_one_clear_line(self):
        regex = rospy.get_param("~log_regex", "")
        if not regex:
            return
        level = LEVELS[rospy.get_param("~log_level", "WARN")]
        count = int(rospy.get_param("~log_count", 1))
        lines = [m for lv, _, m in self.logs if lv >= level and re.search(regex, m)]
        rospy.loginfo("lines matching /%s/: %s", regex, lines)
        self.assertEqual(len(lines), count, "%d lines match /%s/ (want %d): %s" % (len(lines), regex, count, lines))

    def test_nothing_waits_or_gives_up(self):
        regex = rospy.get_param("~forbid_regex", FORBID)
        bad = [(n, m) for lv, n, m in self.logs if (lv >= Log.WARN and re.search(regex, m)) or lv >= Log.FATAL]
        self.assertEqual(bad, [], "lines of a stalled or dropped frame: %s" % bad[:5])

    def test_every_frame_in_the_video(self):
        self.assertTrue(self.player_seen, "the player never came up")
        self.assertFalse(self.player_alive, "the player did not end by itself")
        self.assertEqual(self.written, self.stamps, "frames written (%d) vs the bag's (%d), in order" % (
            len(self.written), len(self.stamps)))
        self.assertEqual(self.video_frames, len(self.stamps), "composite.mp4 has %d frames" % self.video_frames)

    def test_no_process_died(self):
        dead = [n for n, ok in self.alive.items() if not ok]
        self.assertEqual(dead, [], "stage processes gone after the run")
        kill = rospy.get_param("~kill", "")
        if kill:
            self.assertIsNotNone(self.killed_pid, "%s was never killed" % kill)
            self.assertIsNotNone(self.respawned_pid, "%s did not come back after the kill" % kill)

    def test_fluid_and_objects(self):
        fluid = sum(1 for n in self.fluid.values() if n > 0)
        objects = sum(1 for n in self.objects.values() if n > 0)
        rospy.loginfo("frames with fluid: %d, with an object mesh: %d (of %d)", fluid, objects, len(self.stamps))
        self.assertGreaterEqual(fluid, int(rospy.get_param("~min_fluid", 0)), "too few frames with fluid")
        max_fluid = int(rospy.get_param("~max_fluid", -1))
        if max_fluid >= 0:
            self.assertLessEqual(fluid, max_fluid, "fluid in frames that should have none")
        self.assertGreaterEqual(objects, int(rospy.get_param("~min_objects", 0)), "too few object meshes")


if __name__ == "__main__":
    rospy.init_node("check_pipeline_input")
    rostest.rosrun("fluid_in_video", "check_pipeline_input", InputCase, sys.argv)
