#!/usr/bin/env python3
"""Counts, during a live run, the frames that came in and the composites that carry fluid.

  live_composites.py OUT_FILE [RAW_TOPIC] [COMPOSITE_TOPIC]

Subscribes to the camera's left image (default /stereo/left/image_raw: the frames in) and the
compositor's output (default /fiv/composite/image). A composite carries fluid when its pixels
differ from the input frame of the same stamp (the compositor publishes the frame itself when it
has no fluid to draw). Every 10 s and at shutdown OUT_FILE gets one line:
  frames_in N composites M with_fluid K unmatched U
(unmatched: composites whose input frame was not seen, e.g. dropped by this node's queue).
Used by scripts/live_memory_bench.sh.
"""
import signal
import sys
import threading

import numpy as np
import rospy
from sensor_msgs.msg import Image


def rgb(msg):
    a = np.frombuffer(msg.data, dtype=np.uint8)
    if msg.encoding in ("rgb8", "bgr8"):
        a = a.reshape(msg.height, msg.step)[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
        return a[:, :, ::-1] if msg.encoding == "bgr8" else a
    if msg.encoding == "mono8":
        a = a.reshape(msg.height, msg.step)[:, :msg.width]
        return np.repeat(a[:, :, None], 3, axis=2)
    return None


def main():
    out = sys.argv[1]
    raw_topic = sys.argv[2] if len(sys.argv) > 2 else "/stereo/left/image_raw"
    comp_topic = sys.argv[3] if len(sys.argv) > 3 else "/fiv/composite/image"
    rospy.init_node("live_composites", anonymous=True, disable_signals=True)
    lock = threading.Lock()
    frames = {}  # stamp ns -> rgb input frame (the newest 600)
    n = {"frames_in": 0, "composites": 0, "with_fluid": 0, "unmatched": 0}

    def on_raw(msg):
        f = rgb(msg)
        with lock:
            n["frames_in"] += 1
            if f is not None:
                frames[msg.header.stamp.to_nsec()] = f
                while len(frames) > 600:
                    del frames[min(frames)]

    def on_comp(msg):
        c = rgb(msg)
        with lock:
            n["composites"] += 1
            f = frames.get(msg.header.stamp.to_nsec())
            if f is None or c is None or f.shape != c.shape:
                n["unmatched"] += 1
            elif not np.array_equal(f, c):
                n["with_fluid"] += 1

    def write(_=None):
        with lock:
            line = "frames_in %(frames_in)d composites %(composites)d with_fluid %(with_fluid)d unmatched %(unmatched)d\n" % n
        with open(out, "w") as fh:
            fh.write(line)

    rospy.Subscriber(raw_topic, Image, on_raw, queue_size=100, buff_size=1 << 24)
    rospy.Subscriber(comp_topic, Image, on_comp, queue_size=100, buff_size=1 << 24)
    rospy.Timer(rospy.Duration(10.0), write)
    # A background job of a script starts with SIGINT ignored: the bench ends this one with SIGTERM.
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    while not stop.is_set() and not rospy.core.is_shutdown():
        stop.wait(0.5)
    write()


if __name__ == "__main__":
    main()
