#!/usr/bin/python3
"""Reads fluid_in_video/Mesh messages from a bag and prints vertex / triangle counts.

Needs only rosbag (Debian's python3-rosbag, /usr/bin/python3); the fluid_in_video package does
NOT have to be on the path: rosbag builds the message classes from the definitions stored in
the bag. Arrays come back as tuples (uint8[] as bytes).

usage: fiv_read_mesh_from_bag.py BAG [--topic TOPIC ...] [--max N]
Prints one line per message: stamp, topic, vertices, triangles, whether velocities / normals /
visibility are present, and whether the mesh is closed (every edge shared by two triangles).
Exit status 1 when the bag holds no Mesh message or a message is inconsistent.
"""
import argparse
import collections
import sys

import rosbag

MESH_TYPE = "fluid_in_video/Mesh"


def closed(triangles):
    edges = collections.Counter()
    for i in range(0, len(triangles), 3):
        a, b, c = triangles[i], triangles[i + 1], triangles[i + 2]
        for u, v in ((a, b), (b, c), (c, a)):
            edges[(u, v) if u < v else (v, u)] += 1
    return bool(edges) and all(n == 2 for n in edges.values())


def check(msg):
    """Returns (vertices, triangles, problems)."""
    problems = []
    if len(msg.positions) % 3:
        problems.append("positions not a multiple of 3")
    nv = len(msg.positions) // 3
    nt = len(msg.triangles) // 3
    if len(msg.triangles) % 3:
        problems.append("triangles not a multiple of 3")
    for name in ("normals", "velocities"):
        n = len(getattr(msg, name))
        if n not in (0, 3 * nv):
            problems.append("%s has %d values for %d vertices" % (name, n, nv))
    if len(msg.visible) not in (0, nv):
        problems.append("visible has %d values for %d vertices" % (len(msg.visible), nv))
    if msg.triangles and max(msg.triangles) >= nv:
        problems.append("triangle index %d >= %d vertices" % (max(msg.triangles), nv))
    return nv, nt, problems


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("bag")
    parser.add_argument("--topic", action="append", help="topic(s) to read (default: every Mesh topic)")
    parser.add_argument("--max", type=int, default=0, help="stop after N messages (0 = all)")
    args = parser.parse_args(argv)

    with rosbag.Bag(args.bag) as bag:
        topics_info = bag.get_type_and_topic_info().topics
        topics = args.topic or sorted(t for t, i in topics_info.items() if i.msg_type == MESH_TYPE)
        wrong = [t for t in topics if t in topics_info and topics_info[t].msg_type != MESH_TYPE]
        if wrong:
            print("not %s: %s" % (MESH_TYPE, ", ".join(wrong)), file=sys.stderr)
            return 1
        count, bad = 0, 0
        for topic, msg, _ in bag.read_messages(topics=topics):
            nv, nt, problems = check(msg)
            flags = [name for name in ("normals", "velocities", "visible") if len(getattr(msg, name))]
            print("%.6f %s: %d vertices, %d triangles, %s, %s%s" % (
                msg.header.stamp.to_sec(), topic, nv, nt, "+".join(flags) if flags else "positions only",
                "closed" if closed(msg.triangles) else "open",
                ("; INVALID: " + "; ".join(problems)) if problems else ""))
            count += 1
            bad += bool(problems)
            if args.max and count >= args.max:
                break
    if count == 0:
        print("no %s message in %s (topics: %s)" % (MESH_TYPE, args.bag, ", ".join(sorted(topics_info)) or "none"),
              file=sys.stderr)
        return 1
    print("%d Mesh messages%s" % (count, (", %d invalid" % bad) if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
