#!/usr/bin/python3
"""rostest: a Mesh published on /fiv/object_mesh is recorded by `rosbag record` (a node of the
.test); scripts/fiv_read_mesh_from_bag.py, run with /usr/bin/python3 and an environment WITHOUT the
package (no ROS_PACKAGE_PATH, no devel python path), prints the right vertex / triangle counts
and recognises the closed box and the open strip."""
import glob
import os
import subprocess
import sys
import time
import unittest

import rosnode
import rospy
import rostest

# catkin writes PYTHONPATH into the test environment (setup_cached.sh) at the FIRST configure,
# before devel/lib/python3/dist-packages exists, so a fresh build tests without it: add it from
# CMAKE_PREFIX_PATH (the devel space) when missing.
for _prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
    _py = os.path.join(_prefix, "lib", "python3", "dist-packages")
    if _prefix and os.path.isdir(os.path.join(_py, "fluid_in_video")) and _py not in sys.path:
        sys.path.append(_py)
from fluid_in_video.msg import Mesh  # noqa: E402


def box():
    m = Mesh()
    m.header.frame_id = "stereo_left_optical"
    p = [(x, y, z) for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (2.0, 3.0)]
    m.positions = [c for v in p for c in v]
    # 12 triangles of the unit cube (vertex index = 4x + 2y + z)
    m.triangles = [0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1,
                   2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3]
    m.velocities = [0.1, 0.0, 0.0] * 8
    m.visible = bytes([1, 0] * 4)
    return m


def strip():
    m = Mesh()
    m.header.frame_id = "stereo_left_optical"
    m.positions = [0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1]
    m.triangles = [0, 1, 2, 1, 3, 2]
    return m


class ReadMeshFromBag(unittest.TestCase):
    def test_counts_from_recorded_bag(self):
        prefix = rospy.get_param("~bag_prefix")
        script = rospy.get_param("~script")
        recorder = rospy.get_param("~recorder", "/mesh_recorder")
        pub = rospy.Publisher("/fiv/object_mesh", Mesh, queue_size=10)
        deadline = time.time() + 20
        while pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.1)
        self.assertGreater(pub.get_num_connections(), 0, "rosbag record did not subscribe")
        time.sleep(0.5)
        for i in range(3):
            m = box() if i < 2 else strip()
            m.header.stamp = rospy.Time(100 + i)
            pub.publish(m)
            time.sleep(0.2)
        time.sleep(1.0)
        rosnode.kill_nodes([recorder])  # rosbag record closes the bag on shutdown
        bag = None
        deadline = time.time() + 20
        while time.time() < deadline:
            done = [b for b in glob.glob(prefix + "*.bag")]
            if done:
                bag = done[0]
                break
            time.sleep(0.2)
        self.assertIsNotNone(bag, "no closed bag with prefix %s" % prefix)

        env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp")}  # no package on any path
        out = subprocess.run(["/usr/bin/python3", script, bag], capture_output=True, text=True, env=env)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        lines = out.stdout.strip().splitlines()
        self.assertEqual(len(lines), 4, out.stdout)
        self.assertIn("100.000000 /fiv/object_mesh: 8 vertices, 12 triangles, velocities+visible, closed", lines[0])
        self.assertIn("101.000000 /fiv/object_mesh: 8 vertices, 12 triangles", lines[1])
        self.assertIn("102.000000 /fiv/object_mesh: 4 vertices, 2 triangles, positions only, open", lines[2])
        self.assertEqual(lines[3], "3 Mesh messages")
        os.remove(bag)


if __name__ == "__main__":
    rospy.init_node("check_read_mesh_from_bag")
    rostest.rosrun("fluid_in_video", "check_read_mesh_from_bag", ReadMeshFromBag, sys.argv)
