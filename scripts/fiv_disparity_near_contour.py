#!/usr/bin/python3
"""The pipeline's disparity and depth error near the object's contour (docs/evaluation.md, issue 15 item 2).

Signed error of the recorded /fiv/disparity against /gt/left/disparity inside the true left mask,
in pixels and as depth (fB/d, mm), split into the band within 4 px of the true contour and the
interior, pooled over the foreground frames, then the first foreground frame alone.

usage: scripts/fiv_disparity_near_contour.py OUT/pipeline_outputs.bag SCENE_gt.bag
"""
import sys

import cv2
import numpy as np
import rosbag


def image(m):
    dtype = {'32FC1': np.float32, 'mono8': np.uint8, '8UC1': np.uint8}[m.encoding]
    return np.frombuffer(m.data, dtype=dtype).reshape(m.height, m.width)


def report(label, stamps, ours, truth, masks):
    errors = {'band': ([], []), 'inner': ([], [])}
    for s in stamps:
        d, t, m = ours[s][0], truth[s][0], masks[s]
        fb = abs(truth[s][1])
        dist = cv2.distanceTransform(m.astype(np.uint8), cv2.DIST_L2, 3)
        ok = m & np.isfinite(d) & (d > 0) & (t > 0)
        for part, sel in (('band', ok & (dist <= 4)), ('inner', ok & (dist > 4))):
            errors[part][0].append((d - t)[sel])
            errors[part][1].append(1000 * (fb / d - fb / t)[sel])
    for part, (ed, ez) in errors.items():
        e, z = np.concatenate(ed), np.concatenate(ez)
        if e.size:
            print('%-5s %-5s %7d px: disparity error median %+.3f p10 %+.3f p90 %+.3f mean |e| %.3f px; '
                  'depth error median %+.1f p10 %+.1f p90 %+.1f mm' %
                  (label, part, e.size, np.median(e), np.percentile(e, 10), np.percentile(e, 90), np.abs(e).mean(),
                   np.median(z), np.percentile(z, 10), np.percentile(z, 90)))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    ours, truth, masks = {}, {}, {}
    with rosbag.Bag(sys.argv[1]) as bag:
        for _, m, _ in bag.read_messages(['/fiv/disparity']):
            ours[m.header.stamp.to_sec()] = (image(m.image).copy(), m.f * m.T)
    with rosbag.Bag(sys.argv[2]) as bag:
        for topic, m, _ in bag.read_messages(['/gt/left/disparity', '/gt/left/mask']):
            s = m.header.stamp.to_sec()
            if topic == '/gt/left/disparity':
                truth[s] = (image(m.image).copy(), m.f * m.T)
            else:
                masks[s] = image(m) > 0
    stamps = sorted(s for s in masks if masks[s].any() and s in ours and s in truth)
    if not stamps:
        sys.exit('no foreground frame with both disparities')
    first = stamps[0]
    print('object disparity median %.1f px (first frame), fB %.1f px m, %d frames' %
          (np.median(truth[first][0][masks[first]]), abs(truth[first][1]), len(stamps)))
    report('all', stamps, ours, truth, masks)
    report('first', stamps[:1], ours, truth, masks)


if __name__ == '__main__':
    main()
