#!/usr/bin/env python3
"""rostest checker for the MallocTrim nodelet (issue 8, live memory): within 20 s the manager
logs "malloc_trim: resident ... MB ... N trims returned ..." with a plausible resident size and,
at period 0.2 s against log_period 1 s, at least 3 trims per line (the timer runs)."""
import re
import sys
import threading
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log

LINE = re.compile(r'malloc_trim: resident ([0-9.]+) MB, heap in use ([0-9.]+) MB.*since the last line (\d+) trims returned '
                  r'([0-9.]+) MB in ([0-9.]+) ms')


class MallocTrim(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.lines = []
        rospy.Subscriber('/rosout', Log, self.on_log)

    def on_log(self, msg):
        m = LINE.search(msg.msg)
        if m and msg.name == '/trim_manager':
            with self.lock:
                self.lines.append(tuple(float(g) for g in m.groups()))

    def test_trims_and_reports(self):
        deadline = time.time() + 20.0
        while time.time() < deadline:
            with self.lock:
                if len(self.lines) >= 2:
                    break
            time.sleep(0.2)
        with self.lock:
            lines = list(self.lines)
        self.assertGreaterEqual(len(lines), 2, 'no "malloc_trim: resident" line from /trim_manager on /rosout')
        for resident, in_use, trims, returned, ms in lines[1:]:  # the first line may cover a partial period
            self.assertGreater(resident, 1.0)
            self.assertLess(resident, 4096.0)
            self.assertLessEqual(in_use, resident + 1.0)
            self.assertGreaterEqual(trims, 3, 'period 0.2 s, log_period 1 s: about 5 trims per line')
            self.assertGreaterEqual(returned, 0.0)
            self.assertLess(ms, 1000.0)


if __name__ == '__main__':
    rospy.init_node('check_malloc_trim')
    rostest.rosrun('fluid_in_video', 'check_malloc_trim', MallocTrim, sys.argv)
