#!/usr/bin/python3
# Plays a multi-camera bag (fiv_make_multicam_bag: /camN/image_raw raw, /camN/camera_info,
# /tf_static) frame by frame into a running visual-hull nodelet and reports what it publishes:
#   visual_hull_bag_report.py BAG [--cameras cam1,cam2,cam3,cam4] [--timeout 120] [--csv OUT.csv]
# Lockstep: each frame's camera_info and images, then it waits (wall time, up to --timeout s)
# for the nodelet's /fiv/stats report of that stamp, so no frame is lost on a loaded machine.
# Per stamp: vertices, edges not in exactly two triangles, connected components, enclosed volume
# (m^3), bounding box (m), measured (visible) vertices, speed median / p90 / max (m/s), processing
# ms, and whether the mesh is the previous shape kept (same triangles as the last one, nothing
# visible). Summary: frames after the background period, meshes, closed meshes, kept shapes,
# empty meshes. Start the nodelet first, e.g.
#   roslaunch fluid_in_video completion.launch standalone:=true input:=multicam
# (no use_sim_time: the nodelet works on header stamps).
import argparse
import sys
import time

import numpy as np
import rosbag
import rospy
from fluid_in_video.msg import Mesh, StageStats


def components(n, tris):
    # Connected components of the vertex graph by min-label propagation (no scipy on Debian's
    # ROS python here); converges in about the mesh's graph diameter iterations.
    if n == 0:
        return 0
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    label = np.arange(n)
    while True:
        m = np.minimum(label[e[:, 0]], label[e[:, 1]])
        new = label.copy()
        np.minimum.at(new, e[:, 0], m)
        np.minimum.at(new, e[:, 1], m)
        new = new[new]  # pointer jumping
        if np.array_equal(new, label):
            break
        label = new
    used = np.zeros(n, bool)
    used[tris.ravel()] = True
    return len(np.unique(label[used]))


def open_edges(tris):
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return int((counts != 2).sum())


def volume(p, tris):
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    return float(np.einsum('ij,ij->i', a, np.cross(b, c)).sum() / 6.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('bag')
    ap.add_argument('--cameras', default='cam1,cam2,cam3,cam4')
    ap.add_argument('--timeout', type=float, default=120.0)
    ap.add_argument('--csv', default='')
    a = ap.parse_args(rospy.myargv()[1:])
    rospy.init_node('visual_hull_bag_report', anonymous=True)
    cams = a.cameras.split(',')
    topics = ['/%s/%s' % (c, t) for c in cams for t in ('camera_info', 'image_raw')]
    meshes, stats = {}, {}
    rospy.Subscriber('/fiv/object_mesh', Mesh, lambda m: meshes.setdefault(m.header.stamp, []).append(m), queue_size=50)
    rospy.Subscriber('/fiv/stats', StageStats, lambda m: stats.setdefault(m.header.stamp, m) if m.stage == 'visual_hull' else None,
                     queue_size=50)
    bag = rosbag.Bag(a.bag)
    tf_pub = None
    for _, m, _ in bag.read_messages(topics=['/tf_static']):
        tf_pub = rospy.Publisher('/tf_static', m.__class__, queue_size=1, latch=True)
        tf_pub.publish(m)
        break
    if tf_pub is None:
        sys.exit('visual_hull_bag_report: no /tf_static in %s' % a.bag)
    pubs = {}
    for topic, m, _ in bag.read_messages(topics=topics):
        if topic not in pubs:
            pubs[topic] = rospy.Publisher(topic, m.__class__, queue_size=10)
        if len(pubs) == len(topics):
            break
    deadline = time.time() + 60
    while time.time() < deadline and not all(p.get_num_connections() > 0 for p in pubs.values()):
        time.sleep(0.2)
    if not all(p.get_num_connections() > 0 for p in pubs.values()):
        sys.exit('visual_hull_bag_report: the nodelet did not subscribe %s' % [t for t, p in pubs.items() if not p.get_num_connections()])
    time.sleep(1.0)
    frame, frame_stamp, order = [], None, []

    def flush():
        for topic, m in sorted(frame, key=lambda x: not x[0].endswith('camera_info')):
            pubs[topic].publish(m)
            if topic.endswith('camera_info'):
                time.sleep(0.01)
        order.append(frame_stamp)
        deadline = time.time() + a.timeout
        while time.time() < deadline and frame_stamp not in stats and not rospy.is_shutdown():
            time.sleep(0.02)
        if frame_stamp not in stats:
            rospy.logwarn('visual_hull_bag_report: no report for %.3f within %.0f s', frame_stamp.to_sec(), a.timeout)

    t0 = time.time()
    for topic, m, _ in bag.read_messages(topics=topics):
        if frame_stamp is not None and m.header.stamp != frame_stamp:
            flush()
            frame = []
        frame_stamp = m.header.stamp
        frame.append((topic, m))
    if frame:
        flush()
    time.sleep(1.0)
    wall = time.time() - t0
    rows, last = [], None
    print('stamp vertices open_edges components volume_m3 bbox_m measured speed_median speed_p90 speed_max ms kept')
    for s in order:
        if s not in meshes:
            continue
        m = meshes[s][-1]
        n = len(m.positions) // 3
        p = np.array(m.positions, np.float64).reshape(-1, 3)
        tris = np.array(m.triangles, np.int64).reshape(-1, 3)
        v = np.array(m.velocities, np.float64).reshape(-1, 3) if len(m.velocities) == 3 * n else np.zeros((0, 3))
        sp = np.linalg.norm(v, axis=1) if len(v) else np.zeros(1)
        kept = last is not None and n > 0 and tuple(m.triangles) == last and sum(m.visible) == 0
        row = dict(stamp=s.to_sec(), vertices=n, open_edges=open_edges(tris) if n else 0, components=components(n, tris) if n else 0,
                   volume=volume(p, tris) if n else 0.0, bbox='x'.join('%.2f' % x for x in (p.max(0) - p.min(0))) if n else '-',
                   measured=int(sum(m.visible)), med=float(np.median(sp)), p90=float(np.percentile(sp, 90)), max=float(sp.max()),
                   ms=stats[s].processing_ms if s in stats else float('nan'), kept=int(kept), copies=len(meshes[s]))
        rows.append(row)
        print('%.3f %d %d %d %.4f %s %d %.3f %.3f %.3f %.0f %d' % (row['stamp'], n, row['open_edges'], row['components'], row['volume'],
              row['bbox'], row['measured'], row['med'], row['p90'], row['max'], row['ms'], kept))
        if n > 0:
            last = tuple(m.triangles)
    reported = [s for s in order if s in stats]
    processed = [s for s in order if s in meshes]
    nonempty = [r for r in rows if r['vertices'] > 0]
    closed = [r for r in nonempty if r['open_edges'] == 0]
    print('summary: %d frames played, %d reported by the nodelet, %d meshes (%d stamps published more than once), %d non-empty, '
          '%d closed, %d one component, %d previous shapes kept, %d empty; %.1f s wall' %
          (len(order), len(reported), len(processed), sum(1 for r in rows if r['copies'] > 1), len(nonempty), len(closed),
           sum(1 for r in nonempty if r['components'] == 1), sum(r['kept'] for r in rows), len(rows) - len(nonempty), wall))
    if a.csv:
        with open(a.csv, 'w') as f:
            keys = list(rows[0].keys()) if rows else []
            f.write(','.join(keys) + '\n')
            for r in rows:
                f.write(','.join(str(r[k]) for k in keys) + '\n')


if __name__ == '__main__':
    main()
