#!/usr/bin/python3
"""rostest: the lockstep player against a deliberately slow stage. The checker is the stage: for
each left image it works `work_s` wall seconds, then acks the stamp on /slow_stage/done
(std_msgs/Header). Asserts: every pair of the bag arrives, in order, and the player never
releases the next pair before the previous one was acknowledged (no overlap, whatever the
stage's speed); /clock steps through exactly the pairs' stamps and never runs past a pair still
being processed; /tf_static is latched; the
player exits by itself.

With max_in_flight N > 1 (the player's ~max_in_flight): every pair still arrives, in order, and
the frames published but not yet acknowledged (its /clock steps minus the acks) reach N and never
exceed it; /clock then runs ahead of the pair in work by design.

Private parameters: bag, work_s (default 0.3), player (default /fiv_player), max_in_flight (default 1)."""
import sys
import threading
import time
import unittest

import rosbag
import rosnode
import rospy
import rostest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_msgs.msg import Header


class LockstepPlayer(unittest.TestCase):
    def test_waits_for_each_ack(self):
        bag_path = rospy.get_param("~bag")
        work_s = float(rospy.get_param("~work_s", 0.3))
        player = rospy.get_param("~player", "/fiv_player")
        window = int(rospy.get_param("~max_in_flight", 1))
        with rosbag.Bag(bag_path) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(
                topics=["/stereo/left/image_raw", "/stereo/left/image_raw/compressed"])})

        lock = threading.Lock()
        state = {"busy": False, "overlaps": 0, "stamps": [], "clocks": [], "clock_ahead": 0, "tf": [], "acks": 0,
                 "in_flight_max": 0}
        ack = rospy.Publisher("/slow_stage/done", Header, queue_size=10)

        def on_clock(msg):
            with lock:
                c = msg.clock.to_nsec()
                if not state["clocks"] or c != state["clocks"][-1]:
                    state["in_flight_max"] = max(state["in_flight_max"], len(set(state["clocks"]) | {c}) - state["acks"])
                state["clocks"].append(c)
                # While the stage works on a pair, sim time must not run past that pair.
                if state["busy"] and c > state["stamps"][-1]:
                    state["clock_ahead"] += 1

        def on_tf(msg):  # AnyMsg: Debian has no python3 tf2_msgs; the child frame is in the bytes
            state["tf"] = [b"stereo_right_optical"] if b"stereo_right_optical" in msg._buff else []

        def on_image(msg):
            with lock:
                if state["busy"]:
                    state["overlaps"] += 1
                state["busy"] = True
                state["stamps"].append(msg.header.stamp.to_nsec())
            time.sleep(work_s)  # the slow stage
            with lock:
                state["busy"] = False
                state["acks"] += 1
            ack.publish(msg.header)

        rospy.Subscriber("/clock", Clock, on_clock, queue_size=10)
        rospy.Subscriber("/tf_static", rospy.AnyMsg, on_tf, queue_size=1)
        rospy.Subscriber("/stereo/left/image_raw", Image, on_image, queue_size=100)

        deadline = time.time() + 60 + work_s * len(expected)
        seen_alive = False
        while time.time() < deadline:
            alive = rosnode.rosnode_ping(player, max_count=1, verbose=False)
            seen_alive |= alive
            if seen_alive and not alive:
                break
            time.sleep(0.2)
        self.assertTrue(seen_alive, "player never came up")
        self.assertFalse(rosnode.rosnode_ping(player, max_count=1, verbose=False), "player did not exit")
        with lock:
            self.assertEqual(state["stamps"], expected)
            self.assertEqual(state["overlaps"], 0, "a pair arrived before the previous one was acknowledged")
            self.assertEqual(state["in_flight_max"], window, "frames published and not yet acknowledged, at most")
            if window == 1:
                self.assertEqual(state["clock_ahead"], 0, "/clock ran past a pair still being processed")
            clocks = state["clocks"]
            self.assertEqual(clocks, sorted(clocks), "/clock went backwards")
            self.assertEqual(sorted(set(clocks)), expected, "/clock did not step through the pairs' stamps")
        self.assertIn(b"stereo_right_optical", state["tf"], "no latched /tf_static with stereo_right_optical")


if __name__ == "__main__":
    rospy.init_node("check_lockstep_player")
    rostest.rosrun("fluid_in_video", "check_lockstep_player", LockstepPlayer, sys.argv)
