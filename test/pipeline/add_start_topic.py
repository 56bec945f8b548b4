#!/usr/bin/python3
"""Copies a bag and adds /fiv_test/start (a 1x1 mono8 sensor_msgs/Image) with the stamp of every
image of TOPIC, for the pipeline swap tests:

  add_start_topic.py IN.bag OUT.bag [TOPIC=/stereo/left/image_raw] [--pairs N]

--pairs N keeps only the first N stamps of TOPIC: every stamped message (images, camera_info) of a
later stamp is left out, messages without a header (/tf_static) are kept.

The tests add /fiv_test/start to the lockstep player's start_topics and check_pipeline_output.py
subscribes to it (~start_topic), so the player starts only once the checker is listening. Without
it the checker, a Python node started last, missed the first 3 of 12 frames here under load.
"""
import sys

import rosbag
from sensor_msgs.msg import Image


def main(argv):
    pairs = None
    if "--pairs" in argv:
        i = argv.index("--pairs")
        pairs = int(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    src, dst = argv[1], argv[2]
    topic = argv[3] if len(argv) > 3 else "/stereo/left/image_raw"
    n = 0
    with rosbag.Bag(src) as bag, rosbag.Bag(dst, "w") as out:
        last = None
        if pairs is not None:
            stamps = sorted({m.header.stamp for _, m, _ in bag.read_messages(topics=[topic, topic + "/compressed"])})
            last = stamps[min(pairs, len(stamps)) - 1]
        for t, msg, stamp, conn in bag.read_messages(return_connection_header=True):
            if last is not None and hasattr(msg, "header") and msg.header.stamp > last:
                continue
            out.write(t, msg, stamp, connection_header=conn)
            if t in (topic, topic + "/compressed"):
                out.write("/fiv_test/start", Image(header=msg.header, height=1, width=1, encoding="mono8",
                                                   step=1, data=b"\0"), stamp)
                n += 1
    print("add_start_topic: %d stamps of %s into %s" % (n, topic, dst))
    return 0 if n else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
