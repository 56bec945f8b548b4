#!/usr/bin/python3
"""rostest checker of pipeline_fault.test: one stage runs in its own respawning nodelet manager
process (pipeline.launch isolate:=<stage>); this test SIGKILLs that process while a frame is in
flight and checks that the pipeline recovers within `max_lost` frames: the stage's process
comes back (new pid), every frame from kill + max_lost on reaches the video writer and the
compositor, in order, and the player ends by itself (launch still up).

Private parameters:
  bag            the bag being played
  ns             the pipeline's namespace (pipeline.launch ns:=, default /fiv); the names below are under it
  victim         node name of the process to kill (default <ns>/fiv_scene_flow_manager)
  stage_topic    an output topic of the killed stage (recovery is also checked there)
  kill_after     object frame (counted from the first pair after the background frames) whose
                 writer ack triggers the kill of the next one (default 3)
  background_frames  leading empty-scene pairs (default 5)
  max_lost       frames that may be lost from the killed one on (default 2)
  wait_s         wall seconds for the whole run (default 240)
  expect_watch   the player's crash watch is on: one WARN of the player names the victim's crash,
                 and one says it went on after it (default true)
  max_recovery_s  > 0: the stage's output must be back within this many wall seconds of the kill
                 (default 0 = not checked)
  expect_respawn false: the victim is not respawned (pipeline_fault_gone.test). Then the checker
                 asserts instead: the victim stays dead, every frame before the kill is written,
                 the player logs one ERROR that the victim is gone and ends by itself within
                 max_gone_run_s (default 90) wall seconds of the kill (default true)
"""
import os
import signal
import sys
import time
import unittest

import rosbag
import rospy
import rostest
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from check_pipeline_output import in_pipeline, node_alive, node_pid  # this folder



def wait_player_end(deadline):
    """Until the player, once seen up, is gone (it exits when the bag is done) or the deadline."""
    seen = False
    while time.time() < deadline:
        alive = node_alive(in_pipeline("fiv_player"))
        seen |= alive
        if seen and not alive:
            return
        time.sleep(0.3)


class Stamps:
    def __init__(self, topic, msg_type):
        self.stamps, self.wall = [], {}
        self.sub = rospy.Subscriber(topic, msg_type, self.cb, queue_size=1000)

    def cb(self, msg):
        s = msg.header.stamp.to_nsec() if hasattr(msg, "header") else msg.stamp.to_nsec()
        self.stamps.append(s)
        self.wall[s] = time.time()


class PipelineFault(unittest.TestCase):
    def test_recovers_after_kill(self):
        bag_path = rospy.get_param("~bag")
        victim = rospy.get_param("~victim", in_pipeline("fiv_scene_flow_manager"))
        stage_topic = rospy.get_param("~stage_topic", in_pipeline("scene_flow"))
        background = int(rospy.get_param("~background_frames", 5))
        kill_after = int(rospy.get_param("~kill_after", 3))
        max_lost = int(rospy.get_param("~max_lost", 2))
        wait_s = float(rospy.get_param("~wait_s", 240))
        expect_watch = bool(rospy.get_param("~expect_watch", True))
        max_recovery_s = float(rospy.get_param("~max_recovery_s", 0.0))
        expect_respawn = bool(rospy.get_param("~expect_respawn", True))
        logs = []
        rospy.Subscriber("/rosout", Log, lambda m: logs.append((m.level, m.name, m.msg)), queue_size=1000)
        with rosbag.Bag(bag_path) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(
                topics=["/stereo/left/image_raw"])})
        self.assertGreater(len(expected), background + kill_after + max_lost + 2, "bag too short")

        from fluid_in_video.msg import Mesh  # generated in the devel space
        stage = Stamps(stage_topic, Mesh)
        composite = Stamps(in_pipeline("composite/image"), Image)
        written = Stamps(in_pipeline("fiv_video_writer/written"), Header)
        # Last: the player waits for a subscriber here before the first pair (start_topics).
        self.ready = rospy.Subscriber("/fiv_test/checker_ready", Image, lambda m: None)

        deadline = time.time() + wait_s
        pid = None
        while time.time() < deadline and pid is None:
            pid = node_pid(victim)
            time.sleep(0.2)
        self.assertIsNotNone(pid, "%s never came up" % victim)
        trigger = expected[background + kill_after - 1]
        while time.time() < deadline and trigger not in written.wall:
            time.sleep(0.005)
        self.assertIn(trigger, written.wall, "frame %d never written before the kill" % (background + kill_after - 1))
        # The player publishes the next pair as soon as it sees this ack: kill while it is in flight.
        os.kill(pid, signal.SIGKILL)
        kill_wall = time.time()
        killed_index = background + kill_after
        rospy.loginfo("check_pipeline_fault: SIGKILL %s (pid %d) with frame %d in flight", victim, pid, killed_index)
        if not expect_respawn:
            self.check_gone(victim, kill_wall, killed_index, expected, written, logs, deadline)
            return

        new_pid = None
        while time.time() < deadline and (new_pid is None or new_pid == pid):
            new_pid = node_pid(victim)
            time.sleep(0.2)
        respawn_s = time.time() - kill_wall
        self.assertIsNotNone(new_pid, "%s not respawned" % victim)
        self.assertNotEqual(new_pid, pid, "%s not respawned" % victim)
        rospy.loginfo("check_pipeline_fault: %s respawned as pid %d after %.1f s", victim, new_pid, respawn_s)

        wait_player_end(deadline)
        self.assertFalse(node_alive(in_pipeline("fiv_player")), "player still running after %.0f s" % wait_s)
        time.sleep(1.0)

        after = expected[killed_index + max_lost:]
        for name, rec in (("video writer", written), ("compositor", composite), (stage_topic, stage)):
            self.assertEqual(rec.stamps, sorted(set(rec.stamps)), "%s: out of order or duplicated" % name)
            missing = [expected.index(s) for s in after if s not in set(rec.stamps)]
            self.assertEqual(missing, [], "%s: frames after recovery missing (indices)" % name)
        lost = [i for i, s in enumerate(expected) if s not in set(written.stamps)]
        self.assertTrue(all(killed_index <= i < killed_index + max_lost for i in lost),
                        "frames lost outside the fault window [%d, %d): %s" % (killed_index, killed_index + max_lost,
                                                                             lost))
        first_back = min(expected.index(s) for s in stage.stamps if stage.wall[s] > kill_wall)
        back_s = stage.wall[expected[first_back]] - kill_wall
        player = [m for level, name, m in logs if level >= Log.WARN and "fiv_player" in name]
        crash = [m for m in player if victim in m and "refuses connections" in m]
        went_on = [m for m in player if "during a node crash" in m]
        rospy.loginfo("check_pipeline_fault: killed during frame %d; %s back at frame %d, %.1f s after the kill; "
                      "lost frames %s; %d/%d frames written; player: %s", killed_index, stage_topic, first_back,
                      back_s, lost, len(written.stamps), len(expected), crash[:1] + went_on[:1])
        self.assertLessEqual(first_back - killed_index, max_lost)
        if expect_watch:
            self.assertEqual(len(crash), 1, "one WARN of the player names the crash of %s: %s" % (victim, player))
            self.assertEqual(len(went_on), 1, "one WARN of the player says it went on after the crash: %s" % player)
        if max_recovery_s > 0:
            self.assertLess(back_s, max_recovery_s, "%s back %.1f s after the kill" % (stage_topic, back_s))

    def check_gone(self, victim, kill_wall, killed_index, expected, written, logs, deadline):
        max_run_s = float(rospy.get_param("~max_gone_run_s", 90.0))
        wait_player_end(deadline)
        run_s = time.time() - kill_wall
        self.assertFalse(node_alive(in_pipeline("fiv_player")), "player still running %.0f s after the kill" % run_s)
        time.sleep(1.0)
        self.assertIsNone(node_pid(victim), "%s came back, but it is not respawned here" % victim)
        before = expected[:killed_index]
        written_stamps = set(written.stamps)
        missing = [i for i, s in enumerate(before) if s not in written_stamps]
        self.assertEqual(missing, [], "frames before the kill not written (indices)")
        player = [(level, m) for level, name, m in logs if level >= Log.WARN and "fiv_player" in name]
        gone = [m for level, m in player if level >= Log.ERROR and victim in m and "is not back" in m]
        rospy.loginfo("check_pipeline_fault: %s gone; player ended %.1f s after the kill; %d/%d frames written; "
                      "player: %s", victim, run_s, len(written.stamps), len(expected), gone[:1])
        self.assertEqual(len(gone), 1, "one ERROR of the player says %s is gone: %s" % (victim, player))
        self.assertLess(run_s, max_run_s, "the player took %.1f s after the kill for %d frames" % (
            run_s, len(expected) - killed_index))


if __name__ == "__main__":
    rospy.init_node("check_pipeline_fault")
    rostest.rosrun("fluid_in_video", "check_pipeline_fault", PipelineFault, sys.argv)
