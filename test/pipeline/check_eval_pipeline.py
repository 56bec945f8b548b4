#!/usr/bin/python3
"""rostest checker for record_pipeline.launch + fiv_score_pipeline (docs/evaluation.md): waits for
the player to end, stops the recorder (it closes its bag), scores the recording against the
ground-truth bag and asserts the summary's figures against bounds.

Private parameters:
  record     the bag record_pipeline.launch writes (its `record` argument)
  gt         the scene's ground-truth bag (fiv_synth --gt)
  frames     foreground frames the summary must have scored
  min, max   dicts {summary key: bound}: each key's value must be >= min / <= max
  ns, camera record_pipeline.launch's ns:= and camera:= (default /fiv, /stereo), also given to the scorer
  player     player node (default <ns>/fiv_player); recorder: default /fiv_eval_recorder
  wait_s     wall seconds to wait for the player to end (default 300)
"""
import os
import subprocess
import sys
import time
import unittest

import roslib.packages
import rosnode
import rospy
import rostest

from check_pipeline_output import pipeline_namespaces, wait_player_end  # this folder


def read_summary(text):
    values = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2:
            try:
                values[parts[0]] = float(parts[1])
            except ValueError:
                pass
        elif len(parts) == 3 and parts[0] == "missing":
            values["missing " + parts[1]] = float(parts[2])
    return values


def bound_failures(values, mins, maxs):
    """What breaks the bounds: {key: bound} of values that must be >= / <= it (a missing key fails)."""
    failures = []
    for key, bound in mins.items():
        if not values.get(key, float("nan")) >= bound:
            failures.append("%s = %s, below %s" % (key, values.get(key), bound))
    for key, bound in maxs.items():
        if not values.get(key, float("nan")) <= bound:
            failures.append("%s = %s, above %s" % (key, values.get(key), bound))
    return failures


def finish_recording(player, recorder, record, wait_s):
    """Waits for the player to end, then stops the recorder as roslaunch does when the required
    player ends (the recorder writes its index). "" once `record` is closed, else the problem."""
    failed = wait_player_end(player, wait_s, 0.5)
    if failed:
        return failed
    time.sleep(1.0)
    rosnode.kill_nodes([recorder])
    deadline = time.time() + 60.0
    while time.time() < deadline and (os.path.exists(record + ".active") or not os.path.exists(record)):
        time.sleep(0.2)
    return "" if os.path.exists(record) else "recorder left no %s" % record


class EvalPipeline(unittest.TestCase):
    def test_scores_within_bounds(self):
        record = rospy.get_param("~record")
        ns, camera = pipeline_namespaces()
        self.assertEqual(finish_recording(rospy.get_param("~player", ns + "/fiv_player"),
                                          rospy.get_param("~recorder", "/fiv_eval_recorder"), record,
                                          float(rospy.get_param("~wait_s", 300.0))), "")

        summary = record + ".summary.txt"
        scorer = roslib.packages.find_node("fluid_in_video", "fiv_score_pipeline")
        self.assertTrue(scorer, "fiv_score_pipeline not built")
        run = subprocess.run([scorer[0], "--recorded", record, "--gt", rospy.get_param("~gt"),
                              "--name", "test", "--summary", summary, "--markdown", record + ".report.md",
                              "--ns", ns, "--camera", camera],
                             capture_output=True, text=True)
        sys.stdout.write(run.stdout)
        sys.stderr.write(run.stderr)
        values = read_summary(run.stdout)
        self.assertEqual(values.get("frames"), float(rospy.get_param("~frames")),
                         "foreground frames scored (exit %d: %s)" % (run.returncode, run.stderr[-500:]))
        missing = {k: v for k, v in values.items() if k.startswith("missing ") and v > 0}
        self.assertEqual(missing, {}, "frames without an output")
        self.assertEqual(run.returncode, 0, "fiv_score_pipeline failed")
        self.assertEqual(bound_failures(values, rospy.get_param("~min", {}), rospy.get_param("~max", {})), [])
        os.remove(record)  # 10 MB; kept when a check failed, to look at


if __name__ == "__main__":
    rospy.init_node("check_eval_pipeline")
    rostest.rosrun("fluid_in_video", "eval_pipeline", EvalPipeline, sys.argv)
