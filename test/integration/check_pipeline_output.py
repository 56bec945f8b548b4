#!/usr/bin/python3
"""rostest checker for pipeline.launch (bagtools): every input pair of the bag comes out of
image_proc/rectify (left and right) and out of the video writer (acks and the frames of the
closed mp4), in order, and the player ends by itself when the bag is done.

Private parameters:
  bag           the bag being played (its /stereo/left/image_raw[/compressed] stamps are expected)
  video         the mp4 the writer writes
  player        player node name (default /fiv_player)
  manager       nodelet manager (default /fiv_manager); killed at the end so the writer closes the file
  min_fraction  fraction of the pairs that must come out (1.0 = every pair: offline/lockstep;
                live runs may drop frames but never reorder them)
  wait_s        wall seconds to wait for the player to end (default 60)
"""
import subprocess
import sys
import time
import unittest

import rosbag
import rosnode
import rospy
import rostest
from sensor_msgs.msg import Image
from std_msgs.msg import Header


class Recorder:
    def __init__(self, topic, msg_type):
        self.stamps = []
        self.sub = rospy.Subscriber(topic, msg_type, self.cb, queue_size=1000)

    def cb(self, msg):
        stamp = msg.header.stamp if hasattr(msg, "header") else msg.stamp
        self.stamps.append(stamp.to_nsec())


def node_alive(name):
    try:
        return rosnode.rosnode_ping(name, max_count=1, verbose=False)
    except Exception:  # noqa: BLE001 - rosnode raises several kinds when the node is gone
        return False


def ffprobe_frames(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                          "stream=nb_read_frames", "-of", "csv=p=0", path], capture_output=True, text=True)
    return int(out.stdout.strip()) if out.returncode == 0 and out.stdout.strip().isdigit() else -1


class PipelineOutput(unittest.TestCase):
    def test_every_pair_comes_out(self):
        bag_path = rospy.get_param("~bag")
        video = rospy.get_param("~video")
        player = rospy.get_param("~player", "/fiv_player")
        manager = rospy.get_param("~manager", "/fiv_manager")
        min_fraction = float(rospy.get_param("~min_fraction", 1.0))
        wait_s = float(rospy.get_param("~wait_s", 60.0))

        with rosbag.Bag(bag_path) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(
                topics=["/stereo/left/image_raw", "/stereo/left/image_raw/compressed"])})
        self.assertGreater(len(expected), 0, "bag %s has no left images" % bag_path)

        left = Recorder("/stereo/left/image_rect_color", Image)
        written = Recorder("/fiv_video_writer/written", Header)
        right = Recorder("/stereo/right/image_rect_color", Image)  # last: the player waits for it

        # The launch must end by itself: the player exits when the bag is done. Wall time
        # (the graph runs on sim time).
        deadline = time.time() + wait_s
        seen_alive = False
        while time.time() < deadline:
            alive = node_alive(player)
            seen_alive |= alive
            if seen_alive and not alive:
                break
            time.sleep(0.2)
        self.assertTrue(seen_alive, "player %s never came up" % player)
        self.assertFalse(node_alive(player), "player %s still running after %.0f s" % (player, wait_s))
        time.sleep(1.0)  # stragglers in flight

        need = int(min_fraction * len(expected) + 0.999)
        for name, rec in (("left rectified", left), ("right rectified", right), ("video writer acks", written)):
            self.assertEqual(rec.stamps, sorted(set(rec.stamps)), "%s out of order or duplicated" % name)
            self.assertTrue(set(rec.stamps) <= set(expected), "%s carries stamps that are not in the bag" % name)
            self.assertGreaterEqual(len(rec.stamps), need, "%s: %d of %d pairs came out (need %d)" % (
                name, len(rec.stamps), len(expected), need))
        if min_fraction >= 1.0:
            self.assertEqual(left.stamps, expected)
            self.assertEqual(right.stamps, expected)
            self.assertEqual(written.stamps, expected)

        # Unload the writer (kill its manager): the mp4 must be closed cleanly with every frame.
        rosnode.kill_nodes([manager])
        deadline = time.time() + 30.0
        while time.time() < deadline and node_alive(manager):
            time.sleep(0.2)
        frames = -1
        while time.time() < deadline:
            frames = ffprobe_frames(video)
            if frames >= 0:
                break
            time.sleep(0.5)
        self.assertEqual(frames, len(written.stamps), "video %s has %d frames, the writer acknowledged %d" % (
            video, frames, len(written.stamps)))


if __name__ == "__main__":
    rospy.init_node("check_pipeline_output")
    rostest.rosrun("fluid_in_video", "check_pipeline_output", PipelineOutput, sys.argv)
