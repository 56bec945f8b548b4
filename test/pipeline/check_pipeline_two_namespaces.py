#!/usr/bin/python3
"""rostest checker for two pipeline.launch runs side by side on one master, in the namespaces of
~namespaces (pipeline_two_namespaces.test: ns:=a / ns:=b, camera:=stereo, clock:=clock, the same
small bag played by each namespace's own player).

Asserts, per namespace N:
  - every frame of the bag comes out of N's compositor (N/composite/image) and N's video writer
    (N/fiv_video_writer/written) exactly once, in order: a second pipeline publishing into N's
    topics would give each stamp twice;
  - N's completion publishes closed object meshes (N/object_mesh) for at least ~object_fraction
    of the object frames;
  - every node of N publishes and subscribes only topics under N (or the global ones tf, rosout,
    diagnostics and the bag's start topic): nothing crosses between the pipelines;
and that no topic under /fiv/ (the default namespace) is published.

Private parameters: bag, namespaces ("a b"), wait_s (wall s for both players to end),
background_frames (5), object_fraction (0.5), start_topic (the bag topic the players wait for).
Wall time throughout: each pipeline runs on its own sim clock (N/clock), this node on none.
"""
import sys
import time
import unittest

import rosbag
import rosgraph
import rosnode
import rospy
import rostest
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from check_pipeline_output import boundary_edges

GLOBAL_TOPICS = {"/rosout", "/tf", "/tf_static", "/diagnostics", "/diagnostics_agg", "/diagnostics_toplevel_state"}


def node_alive(name):
    try:
        return rosnode.rosnode_ping(name, max_count=1, verbose=False)
    except Exception:  # noqa: BLE001 - rosnode raises several kinds when the node is gone
        return False


class Outputs:
    """What one namespace's pipeline published."""

    def __init__(self, ns):
        from fluid_in_video.msg import Mesh  # generated in the devel space
        self.ns = ns
        self.composite, self.written, self.meshes = [], [], []
        self.subs = [
            rospy.Subscriber(ns + "/composite/image", Image, lambda m: self.composite.append(m.header.stamp.to_nsec()),
                             queue_size=1000),
            rospy.Subscriber(ns + "/fiv_video_writer/written", Header, lambda m: self.written.append(m.stamp.to_nsec()),
                             queue_size=1000),
            rospy.Subscriber(ns + "/object_mesh", Mesh, self.on_mesh, queue_size=1000)]

    def on_mesh(self, m):
        self.meshes.append((m.header.stamp.to_nsec(), len(m.positions) // 3, boundary_edges(m.triangles)))


class TwoNamespaces(unittest.TestCase):
    def test_two_pipelines_side_by_side(self):
        with rosbag.Bag(rospy.get_param("~bag")) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(topics=["/stereo/left/image_raw"])})
        self.assertGreater(len(expected), 0)
        namespaces = ["/" + n.strip("/") for n in rospy.get_param("~namespaces", "a b").split()]
        start_topic = rospy.get_param("~start_topic", "")
        outputs = {ns: Outputs(ns) for ns in namespaces}
        start = rospy.Subscriber(start_topic, Image, lambda m: None) if start_topic else None  # noqa: F841 - players wait for it

        # Both players up, then both done (the launch keeps the stages up: player_required false).
        players = [ns + "/fiv_player" for ns in namespaces]
        deadline = time.time() + float(rospy.get_param("~wait_s", 150.0))
        seen, graph = set(), None
        while time.time() < deadline:
            alive = {p for p in players if node_alive(p)}
            seen |= alive
            if graph is None and len(seen) == len(players) and alive == set(players):
                time.sleep(2.0)  # every stage subscribed and advertised
                graph = rosgraph.Master("/check_two_namespaces").getSystemState()
            if len(seen) == len(players) and not alive:
                break
            time.sleep(0.3)
        self.assertEqual(seen, set(players), "players that never came up: %s" % sorted(set(players) - seen))
        self.assertFalse(any(node_alive(p) for p in players), "a player still runs after %.0f s" % (deadline - time.time()))
        time.sleep(1.0)  # stragglers in flight

        background = int(rospy.get_param("~background_frames", 5))
        fraction = float(rospy.get_param("~object_fraction", 0.5))
        for ns, out in outputs.items():
            self.assertEqual(out.written, expected, "%s: video writer acks %d of %d frames (or twice / out of order)" % (
                ns, len(out.written), len(expected)))
            self.assertEqual(out.composite, expected, "%s: %d composite frames for %d bag frames" % (
                ns, len(out.composite), len(expected)))
            self.assertEqual(len(out.meshes), len({s for s, _, _ in out.meshes}), "%s: an object mesh stamp twice" % ns)
            self.assertEqual([s for s, n, b in out.meshes if n > 0 and b > 0], [], "%s: open object meshes" % ns)
            with_mesh = {s for s, n, _ in out.meshes if n > 0} & set(expected[background:])
            self.assertGreaterEqual(len(with_mesh), fraction * (len(expected) - background),
                                    "%s: closed object meshes in %d of %d object frames" % (
                                        ns, len(with_mesh), len(expected) - background))
            rospy.loginfo("%s: %d composite frames, %d acks, object meshes in %d of %d object frames", ns,
                          len(out.composite), len(out.written), len(with_mesh), len(expected) - background)

        # Nothing crosses: each namespace's nodes use only their namespace's topics and the global ones.
        self.assertIsNotNone(graph, "never saw both players running")
        pubs, subs = graph[0], graph[1]
        crossing, default_ns = [], []
        for kind, table in (("publishes", pubs), ("subscribes", subs)):
            for topic, nodes in table:
                if topic.startswith("/fiv/") and kind == "publishes":
                    default_ns.append(topic)
                for node in nodes:
                    ns = next((n for n in namespaces if node.startswith(n + "/")), None)
                    if ns and not topic.startswith(ns + "/") and topic not in GLOBAL_TOPICS | {start_topic}:
                        crossing.append("%s %s %s" % (node, kind, topic))
        self.assertEqual(crossing, [], "nodes using another namespace's or a global topic")
        self.assertEqual(default_ns, [], "topics published under /fiv/")
        for ns in namespaces:
            topics = {t for t, _ in pubs if t.startswith(ns + "/")}
            rospy.loginfo("%s: %d topics published, all by its own nodes", ns, len(topics))
            for t in (ns + "/left/mask", ns + "/object_mesh", ns + "/fluid/volume", ns + "/composite/image", ns + "/clock",
                      ns + "/stereo/left/image_rect_color"):
                self.assertIn(t, topics, "%s not published" % t)


if __name__ == "__main__":
    rospy.init_node("check_two_namespaces")
    rostest.rosrun("fluid_in_video", "check_pipeline_two_namespaces", TwoNamespaces, sys.argv)
