#!/usr/bin/python3
"""rostest checker for pipeline.launch export_dir:= (the exporter, launch/export.launch): every
input frame of the bag is acked by the exporter (/fiv/fiv_exporter/written, the player's lockstep ack
when exporting), the player ends by itself, and fiv_export_check reads every exported file back:
one camera JSON and one image per frame, closed object meshes with per-vertex velocities on at
least min_objects frames, a liquid level set with liquid inside on at least min_liquid frames.

Private parameters: bag, export_dir, player (/fiv_player), wait_s (300), min_objects, min_liquid,
start_topic (an image topic of the bag the player waits for, as in check_pipeline_output.py).
"""
import re
import subprocess
import time
import unittest

import rosbag
import rospy
import rostest
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from check_pipeline_output import Recorder, pipeline_namespaces, wait_player_end


class PipelineExport(unittest.TestCase):
    def test_every_frame_exported_and_read_back(self):
        bag_path = rospy.get_param("~bag")
        export_dir = rospy.get_param("~export_dir")
        ns = pipeline_namespaces()[0]
        player = rospy.get_param("~player", ns + "/fiv_player")
        wait_s = float(rospy.get_param("~wait_s", 300.0))
        min_objects = int(rospy.get_param("~min_objects", 1))
        min_liquid = int(rospy.get_param("~min_liquid", 1))
        with rosbag.Bag(bag_path) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(topics=["/stereo/left/image_raw"])})
        self.assertGreater(len(expected), 0)
        acks = Recorder(ns + "/fiv_exporter/written", Header)
        start_topic = rospy.get_param("~start_topic", "")
        start = Recorder(start_topic, Image) if start_topic else None  # noqa: F841 - the player waits for it
        self.assertEqual(wait_player_end(player, wait_s), "")
        time.sleep(1.0)
        self.assertEqual(acks.stamps, expected, "the exporter acked %d of %d frames" % (len(acks.stamps), len(expected)))
        # catkin_find, not rosrun: rosrun skips a devel space that lies inside the package (build/).
        exe = subprocess.run(["catkin_find", "--first-only", "--libexec", "fluid_in_video", "fiv_export_check"],
                             stdout=subprocess.PIPE, text=True).stdout.strip()
        self.assertTrue(exe, "fiv_export_check not found by catkin_find")
        check = subprocess.run([exe, "--dir", export_dir, "--frames",
                                str(len(expected)), "--require", "camera,image", "--min_objects", str(min_objects),
                                "--min_liquid", str(min_liquid)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, timeout=120)
        rospy.loginfo("fiv_export_check: %s", check.stdout.strip())
        self.assertEqual(check.returncode, 0, check.stdout)
        self.assertIn("every file read back", check.stdout)
        m = re.search(r"camera.json (\d+), image.png (\d+)", check.stdout)
        self.assertTrue(m and int(m.group(1)) == int(m.group(2)) == len(expected), check.stdout)


if __name__ == "__main__":
    rospy.init_node("check_pipeline_export")
    rostest.rosrun("fluid_in_video", "pipeline_export", PipelineExport)
