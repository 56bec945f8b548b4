#!/usr/bin/python3
"""rostest checker for pipeline.launch (bagtools): every input pair of the bag comes out of
image_proc/rectify (left and right) and out of the video writer (acks and the frames of the
closed mp4), in order, and the player ends by itself when the bag is done.

Private parameters:
  bag           the bag being played (its /stereo/left/image_raw[/compressed] stamps are expected)
  video         the mp4 the writer writes
  ns            the pipeline's namespace (pipeline.launch ns:=, default /fiv): the node and topic
                names below without a default of their own are under it
  camera        the camera's namespace (pipeline.launch camera:=, default /stereo; relative: under ns)
  player        player node name (default <ns>/fiv_player)
  manager       nodelet manager (default <ns>/fiv_manager); killed at the end so the writer closes the file
  min_fraction  fraction of the pairs that must come out (1.0 = every pair: offline/lockstep;
                live runs may drop frames but never reorder them)
  wait_s        wall seconds to wait for the player to end (default 60)
  full_pipeline when true (the whole pipeline runs): every pair also comes out of the compositor,
                every non-empty <ns>/object_mesh is closed (each edge in exactly two
                triangles), at least object_fraction of the object frames have one, and the
                fluid changes at least min_fluid_frames composite frames (>= 100 pixels more
                than 30 grey levels away from the rectified input)
  left_topic    the image the compositor reads, recorded and compared (default
                <camera>/left/image_rect_color; multicam: /camN/image_raw)
  right_topic   the other image recorded (default <camera>/right/image_rect_color; "" = none)
  bag_image_topics  space separated bag topics whose stamps are the expected frames (default
                "/stereo/left/image_raw /stereo/left/image_raw/compressed")
  mesh_topic    the closed object meshes (default <ns>/object_mesh)
  start_topic   an Image topic of the bag to subscribe to (default "" = none): when it is one of
                the player's start_topics, the player waits for this checker
"""
import collections
import os
import re
import subprocess
import sys
import time
import unittest
from xmlrpc.client import ServerProxy

import rosbag
import rosgraph
import rosnode
import rospkg
import rospy
import rostest
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Header

import numpy as np


def pipeline_namespaces():
    """(ns, camera) as global names from the private parameters ~ns (pipeline.launch ns:=, default
    /fiv) and ~camera (camera:=, default /stereo; a relative camera is under ns)."""
    ns = "/" + rospy.get_param("~ns", "/fiv").strip("/")
    camera = rospy.get_param("~camera", "/stereo")
    camera = "/" + camera.strip("/") if camera.startswith("/") else ns + "/" + camera.strip("/")
    return ns, camera


def in_pipeline(name):
    """name under the pipeline's namespace (~ns, default /fiv: pipeline.launch ns:=)."""
    return pipeline_namespaces()[0] + "/" + name


def node_pid(name):
    """The pid of a running node through its XML-RPC API, or None."""
    caller = rospy.get_name()
    try:
        uri = rosnode.get_api_uri(rosgraph.Master(caller), name, skip_cache=True)
        if not uri:
            return None
        code, _, pid = ServerProxy(uri).getPid(caller)
        return pid if code == 1 else None
    except Exception:  # noqa: BLE001 - gone / not yet registered
        return None


LOG_LEVELS = {"DEBUG": Log.DEBUG, "INFO": Log.INFO, "WARN": Log.WARN, "ERROR": Log.ERROR, "FATAL": Log.FATAL}


def rosout_file_logs(seen):
    """(path of this run's rosout.log, its (level, node, text) lines whose text is not in seen): with
    a rosout node (plain roslaunch) the lines logged before a checker subscribed are only there."""
    path = os.path.join(rospkg.get_log_dir(), rospy.get_param("/run_id", ""), "rosout.log")
    logs = []
    if os.path.exists(path):
        with open(path, errors="replace") as fh:
            for line in fh:
                m = re.match(r"^\S+ (DEBUG|INFO|WARN|ERROR|FATAL) (\S+) \[[^\]]*\] \[topics: [^\]]*\] (.*)$",
                             line.rstrip("\n"))
                if m and m.group(3) not in seen:
                    logs.append((LOG_LEVELS[m.group(1)], m.group(2), m.group(3)))
    return path, logs


class Recorder:
    def __init__(self, topic, msg_type):
        self.stamps = []
        self.sub = rospy.Subscriber(topic, msg_type, self.cb, queue_size=1000)

    def cb(self, msg):
        stamp = msg.header.stamp if hasattr(msg, "header") else msg.stamp
        self.stamps.append(stamp.to_nsec())


def wait_connected(recorders, wait_s):
    """Waits (wall time, up to wait_s) until each subscriber is connected to a publisher: the
    master has them registered at once, but the connection comes later, and a frame published
    before it is never seen. Returns the topics still without a publisher."""
    deadline = time.time() + wait_s
    while time.time() < deadline and any(r.sub.get_num_connections() == 0 for r in recorders):
        time.sleep(0.05)
    return [r.sub.resolved_name for r in recorders if r.sub.get_num_connections() == 0]


def node_alive(name):
    try:
        return rosnode.rosnode_ping(name, max_count=1, verbose=False)
    except Exception:  # noqa: BLE001 - rosnode raises several kinds when the node is gone
        return False


def wait_player_end(player, wait_s, poll=0.2):
    """Waits (wall time: the graph runs on sim time) until the player has come up and ended by
    itself: "" then, else what went wrong."""
    deadline = time.time() + wait_s
    seen_alive = False
    while time.time() < deadline:
        alive = node_alive(player)
        seen_alive |= alive
        if seen_alive and not alive:
            break
        time.sleep(poll)
    if not seen_alive:
        return "player %s never came up" % player
    if node_alive(player):
        return "player %s still running after %.0f s" % (player, wait_s)
    return ""


def ffprobe_frames(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                          "stream=nb_read_frames", "-of", "csv=p=0", path], capture_output=True, text=True)
    return int(out.stdout.strip()) if out.returncode == 0 and out.stdout.strip().isdigit() else -1


def image_array(msg):
    img = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)[:, :msg.width * 3]
    img = img.reshape(msg.height, msg.width, 3)
    return img[:, :, ::-1] if msg.encoding == "bgr8" else img


def boundary_edges(triangles):
    count = collections.Counter()
    for t in range(0, len(triangles), 3):
        a, b, c = triangles[t:t + 3]
        for u, v in ((a, b), (b, c), (c, a)):
            count[(min(u, v), max(u, v))] += 1
    return sum(1 for n in count.values() if n != 2)


class ImageKeeper:
    """Keeps rgb images by stamp (the run is short: 320x240 x 30 frames), or only their stamps."""

    def __init__(self, topic, keep=True):
        self.images = {}
        self.stamps = []
        self.keep = keep
        self.sub = rospy.Subscriber(topic, Image, self.cb, queue_size=1000)

    def cb(self, msg):
        self.stamps.append(msg.header.stamp.to_nsec())
        if self.keep and msg.encoding in ("rgb8", "bgr8"):
            self.images[msg.header.stamp.to_nsec()] = image_array(msg)


class MeshKeeper:
    def __init__(self, topic):
        from fluid_in_video.msg import Mesh  # generated in the devel space
        self.meshes = []
        self.sub = rospy.Subscriber(topic, Mesh, self.cb, queue_size=1000)

    def cb(self, msg):
        self.meshes.append((msg.header.stamp.to_nsec(), len(msg.positions) // 3, boundary_edges(msg.triangles)))


class PipelineOutput(unittest.TestCase):
    def test_every_pair_comes_out(self):
        bag_path = rospy.get_param("~bag")
        video = rospy.get_param("~video")
        ns, camera = pipeline_namespaces()
        player = rospy.get_param("~player", ns + "/fiv_player")
        manager = rospy.get_param("~manager", ns + "/fiv_manager")
        min_fraction = float(rospy.get_param("~min_fraction", 1.0))
        wait_s = float(rospy.get_param("~wait_s", 60.0))

        left_topic = rospy.get_param("~left_topic", camera + "/left/image_rect_color")
        right_topic = rospy.get_param("~right_topic", camera + "/right/image_rect_color")
        bag_topics = rospy.get_param("~bag_image_topics",
                                     "/stereo/left/image_raw /stereo/left/image_raw/compressed").split()
        with rosbag.Bag(bag_path) as bag:
            expected = sorted({m.header.stamp.to_nsec() for _, m, _ in bag.read_messages(topics=bag_topics)})
        self.assertGreater(len(expected), 0, "bag %s has no images on %s" % (bag_path, bag_topics))

        full = bool(rospy.get_param("~full_pipeline", False))
        if full:
            keep = int(rospy.get_param("~min_fluid_frames", 5)) > 0
            composite = ImageKeeper(ns + "/composite/image", keep)
            left_images = ImageKeeper(left_topic, keep)
            objects = MeshKeeper(rospy.get_param("~mesh_topic", ns + "/object_mesh"))
        left = Recorder(left_topic, Image)
        written = Recorder(ns + "/fiv_video_writer/written", Header)
        right = Recorder(right_topic, Image) if right_topic else None  # last: the player waits for it
        start_topic = rospy.get_param("~start_topic", "")
        if start_topic:
            late = wait_connected([r for r in (left, written, right) if r], 20.0)
            if late:
                rospy.logwarn("check_pipeline_output: no publisher yet on %s; starting the player anyway", late)
        start = Recorder(start_topic, Image) if start_topic else None  # noqa: F841 - the player waits for it

        # The launch must end by itself: the player exits when the bag is done. Wall time
        # (the graph runs on sim time).
        self.assertEqual(wait_player_end(player, wait_s), "")
        time.sleep(1.0)  # stragglers in flight

        need = int(min_fraction * len(expected) + 0.999)
        recorders = [("left " + left_topic, left), ("video writer acks", written)]
        if right:
            recorders.append(("right " + right_topic, right))
        for name, rec in recorders:
            self.assertEqual(rec.stamps, sorted(set(rec.stamps)), "%s out of order or duplicated" % name)
            self.assertTrue(set(rec.stamps) <= set(expected), "%s carries stamps that are not in the bag" % name)
            self.assertGreaterEqual(len(rec.stamps), need, "%s: %d of %d pairs came out (need %d)" % (
                name, len(rec.stamps), len(expected), need))
        if min_fraction >= 1.0:
            self.assertEqual(left.stamps, expected)
            if right:
                self.assertEqual(right.stamps, expected)
            self.assertEqual(written.stamps, expected)

        if full:
            self.check_full_pipeline(expected, composite, left_images, objects)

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

    def check_full_pipeline(self, expected, composite, left_images, objects):
        background_frames = int(rospy.get_param("~background_frames", 5))
        object_fraction = float(rospy.get_param("~object_fraction", 0.8))
        min_fluid_frames = int(rospy.get_param("~min_fluid_frames", 5))
        self.assertEqual(composite.stamps, expected, "compositor: %d of %d frames came out" % (
            len(composite.stamps), len(expected)))
        open_meshes = [(s, b) for s, n, b in objects.meshes if n > 0 and b > 0]
        self.assertEqual(open_meshes, [], "object meshes with boundary edges (stamp, count)")
        object_stamps = set(expected[background_frames:])
        with_mesh = {s for s, n, _ in objects.meshes if n > 0} & object_stamps
        self.assertGreaterEqual(len(with_mesh), object_fraction * len(object_stamps),
                                "only %d of %d object frames have a closed object mesh" % (
                                    len(with_mesh), len(object_stamps)))
        changed = 0
        for stamp, img in composite.images.items():
            ref = left_images.images.get(stamp)
            if ref is None or ref.shape != img.shape:
                continue
            diff = np.abs(img.astype(np.int16) - ref.astype(np.int16)).max(axis=2)
            changed += int(np.count_nonzero(diff > 30) >= 100)
        self.assertGreaterEqual(changed, min_fluid_frames, "fluid visible in only %d composite frames" % changed)
        rospy.loginfo("full pipeline: %d composite frames, %d object meshes (all closed), fluid in %d frames",
                      len(composite.stamps), len(with_mesh), changed)


if __name__ == "__main__":
    rospy.init_node("check_pipeline_output")
    rostest.rosrun("fluid_in_video", "check_pipeline_output", PipelineOutput, sys.argv)
