#!/usr/bin/python3
"""rostest checker of the two front ends (issue 16 step 4, docs/pipeline.md "Parity"): runs
fiv_batch on the bag that record_pipeline.launch plays (both at once), waits for the player to
end and the recorder to close its bag, compares the two with fiv_parity_compare and asserts its
summary against bounds.

Private parameters:
  bag        the bag both front ends run on
  record     the bag record_pipeline.launch writes (its `record` argument)
  batch_dir  fiv_batch's output folder (meshes/ and png/ under it)
  frames     composite frames both sides must have
  min, max   dicts {summary key: bound}: each key's value must be >= min / <= max
  player     player node (default /fiv/fiv_player); recorder: default /fiv_eval_recorder
  wait_s     wall seconds to wait for each front end (default 300)
  clean_dir  removed after a pass (the run's output folder; kept when a check failed)
"""
import os
import shutil
import subprocess
import sys
import unittest

import roslib.packages
import rospy
import rostest

from check_eval_pipeline import bound_failures, finish_recording, read_summary  # this folder


def tool(name):
    found = roslib.packages.find_node("fluid_in_video", name)
    return found[0] if found else None


class PipelineParity(unittest.TestCase):
    def test_front_ends_agree(self):
        batch_dir = rospy.get_param("~batch_dir")
        wait_s = float(rospy.get_param("~wait_s", 300.0))
        batch = tool("fiv_batch")
        compare = tool("fiv_parity_compare")
        self.assertTrue(batch and compare, "fiv_batch or fiv_parity_compare not built")
        meshes, png = os.path.join(batch_dir, "meshes"), os.path.join(batch_dir, "png")
        os.makedirs(batch_dir, exist_ok=True)
        log = open(os.path.join(batch_dir, "fiv_batch.log"), "w")
        run = subprocess.Popen([batch, "--bag", rospy.get_param("~bag"), "--out", batch_dir, "--meshes", meshes,
                                "--png", png], stdout=log, stderr=subprocess.STDOUT)
        record = rospy.get_param("~record")
        try:
            self.assertEqual(finish_recording(rospy.get_param("~player", "/fiv/fiv_player"),
                                              rospy.get_param("~recorder", "/fiv_eval_recorder"), record, wait_s), "")
            self.assertEqual(run.wait(timeout=wait_s), 0, "fiv_batch failed (%s)" % log.name)
        finally:
            if run.poll() is None:
                run.kill()

        cmp = subprocess.run([compare, "--recorded", record, "--meshes", meshes, "--png", png,
                              "--csv", os.path.join(batch_dir, "parity_frames.csv")], capture_output=True, text=True)
        sys.stdout.write(cmp.stdout)
        sys.stderr.write(cmp.stderr)
        values = read_summary(cmp.stdout)
        self.assertEqual(cmp.returncode, 0, "fiv_parity_compare failed: %s" % cmp.stderr[-500:])
        self.assertEqual(values.get("frames"), float(rospy.get_param("~frames")), "composite frames compared")
        self.assertEqual(bound_failures(values, rospy.get_param("~min", {}), rospy.get_param("~max", {})), [])
        shutil.rmtree(rospy.get_param("~clean_dir", batch_dir), ignore_errors=True)


if __name__ == "__main__":
    rospy.init_node("check_pipeline_parity")
    rostest.rosrun("fluid_in_video", "pipeline_parity", PipelineParity, sys.argv)
