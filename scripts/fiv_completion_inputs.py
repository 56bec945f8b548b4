#!/usr/bin/python3
"""What the completion got on one recorded frame, and the same frame's ground truth, as files for
`fiv_completion_eval points` (docs/evaluation.md, the hidden side's depth).

The recording must hold the completion's input: record_pipeline.launch
extra_topics:="/fiv/scene_flow /stereo/right/camera_info" (fiv_eval_pipeline.sh passes it on).
Writes into OUT_DIR:
  camera.txt                       fx fy cx cy cx_right baseline width height (the rectified pair)
  pipeline_points.ply              the scene-flow mesh's vertices and normals (the completion's points)
  pipeline_left.png, _right.png    the pipeline's masks
  gt_points.ply                    the true left depth inside the true mask, normals from the depth map
                                   (the same rule as test/core/completion/depth_points.h)
  gt_left.png, gt_right.png        the true masks
  truedepth_points.ply             the pipeline's points that lie on the true object, moved to the true
                                   depth of their pixel, with the pipeline's normals (depth error only)
  truenormal_points.ply            the same points at the pipeline's depth with the true normals
  truth.ply                        the true closed object mesh
and prints the depth and normal errors of the pipeline's points against the truth at their pixels.

usage: scripts/fiv_completion_inputs.py --recorded OUT/pipeline_outputs.bag --gt SCENE_gt.bag
                                        --stamp 1000.333 --out DIR [--ns /fiv] [--camera /stereo]
"""
import argparse
import os

import numpy as np
import rosbag


def image(m):
    if m.encoding == '32FC1':
        return np.frombuffer(m.data, np.float32).reshape(m.height, m.width)
    return np.frombuffer(m.data, np.uint8).reshape(m.height, m.width, -1)[:, :, 0]


def write_png(path, mask):
    import cv2
    cv2.imwrite(path, (mask > 0).astype(np.uint8) * 255)


def write_points(path, p, n):
    with open(path, 'wb') as f:
        f.write(('ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n'
                 'property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n' % len(p)).encode())
        f.write(np.hstack([p, n]).astype('<f4').tobytes())


def write_mesh(path, m):
    p = np.array(m.positions, np.float64).reshape(-1, 3)
    t = np.array(m.triangles, np.int64).reshape(-1, 3)
    with open(path, 'w') as f:
        f.write('ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n'
                'element face %d\nproperty list uchar int vertex_indices\nend_header\n' % (len(p), len(t)))
        f.writelines('%.7f %.7f %.7f\n' % tuple(q) for q in p)
        f.writelines('3 %d %d %d\n' % tuple(q) for q in t)


def at_stamp(path, topics, stamp):
    out = {}
    with rosbag.Bag(path) as bag:
        for topic, m, _ in bag.read_messages(topics=topics):
            if topic.endswith('camera_info') and topic not in out:
                out[topic] = m
            elif hasattr(m, 'header') and abs(m.header.stamp.to_sec() - stamp) < 1e-3:
                out[topic] = m
    missing = [t for t in topics if t not in out]
    if missing:
        raise SystemExit('%s: nothing at %.3f on %s' % (path, stamp, ' '.join(missing)))
    return out


def depth_points(depth, mask, cam):
    """depth_points.h's rule: a pixel whose 4 neighbours are foreground with depth within 3 cm."""
    fx, fy, cx, cy = cam[:4]
    h, w = depth.shape
    vv, uu = np.mgrid[0:h, 0:w]
    z = depth.astype(np.float64)
    p = np.stack([(uu - cx) * z / fx, (vv - cy) * z / fy, z], -1)
    ok = mask.copy()
    ok[0, :] = ok[-1, :] = ok[:, 0] = ok[:, -1] = False
    ok &= np.isfinite(z)
    for du, dv in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        ok &= np.roll(mask, (-dv, -du), (0, 1)) & (np.abs(np.roll(z, (-dv, -du), (0, 1)) - z) < 0.03)
    n = np.cross(np.roll(p, -1, 1) - np.roll(p, 1, 1), np.roll(p, -1, 0) - np.roll(p, 1, 0))
    norm = np.linalg.norm(n, axis=-1)
    ok &= norm > 0
    n /= np.maximum(norm, 1e-30)[..., None]
    n[(n * p).sum(-1) > 0] *= -1
    return p, n, ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--recorded', required=True)
    ap.add_argument('--gt', required=True)
    ap.add_argument('--stamp', type=float, required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--ns', default='/fiv')
    ap.add_argument('--camera', default='/stereo')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rec = at_stamp(a.recorded, [a.ns + '/scene_flow', a.ns + '/left/mask', a.ns + '/right/mask',
                                a.camera + '/left/camera_info', a.camera + '/right/camera_info'], a.stamp)
    gt = at_stamp(a.gt, ['/gt/left/depth', '/gt/left/mask', '/gt/right/mask', '/gt/object_mesh'], a.stamp)
    li, ri = rec[a.camera + '/left/camera_info'], rec[a.camera + '/right/camera_info']
    fx, fy, cx, cy = li.P[0], li.P[5], li.P[2], li.P[6]
    cam = (fx, fy, cx, cy, ri.P[2], -ri.P[3] / ri.P[0], li.width, li.height)
    with open(os.path.join(a.out, 'camera.txt'), 'w') as f:
        f.write('%.17g %.17g %.17g %.17g %.17g %.17g %d %d\n' % cam)
    sf = rec[a.ns + '/scene_flow']
    P = np.array(sf.positions, np.float64).reshape(-1, 3)
    N = np.array(sf.normals, np.float64).reshape(-1, 3)
    if len(N) != len(P):
        raise SystemExit('%s/scene_flow at %.3f has no normals' % (a.ns, a.stamp))
    write_points(os.path.join(a.out, 'pipeline_points.ply'), P, N)
    write_png(os.path.join(a.out, 'pipeline_left.png'), image(rec[a.ns + '/left/mask']))
    write_png(os.path.join(a.out, 'pipeline_right.png'), image(rec[a.ns + '/right/mask']))
    depth = image(gt['/gt/left/depth'])
    gmask = image(gt['/gt/left/mask']) > 0
    gp, gn, gok = depth_points(depth, gmask, cam)
    write_points(os.path.join(a.out, 'gt_points.ply'), gp[gok], gn[gok])
    write_png(os.path.join(a.out, 'gt_left.png'), gmask)
    write_png(os.path.join(a.out, 'gt_right.png'), image(gt['/gt/right/mask']))
    write_mesh(os.path.join(a.out, 'truth.ply'), gt['/gt/object_mesh'])
    # The pipeline's points against the truth at their pixels (where the truth has a point).
    h, w = depth.shape
    u = np.clip(np.rint(fx * P[:, 0] / P[:, 2] + cx).astype(int), 0, w - 1)
    v = np.clip(np.rint(fy * P[:, 1] / P[:, 2] + cy).astype(int), 0, h - 1)
    on = gok[v, u]
    dz = P[on, 2] - depth[v[on], u[on]]
    ang = np.degrees(np.arccos(np.clip((N[on] * gn[v[on], u[on]]).sum(1), -1, 1)))
    write_points(os.path.join(a.out, 'truedepth_points.ply'), gp[v[on], u[on]], N[on])
    write_points(os.path.join(a.out, 'truenormal_points.ply'), P[on], gn[v[on], u[on]])
    import cv2
    rim = cv2.distanceTransform((image(rec[a.ns + '/left/mask']) > 0).astype(np.uint8), cv2.DIST_L2, 5)[v[on], u[on]]
    print('%.3f: %d pipeline points (%d on the true object), %d true points' % (a.stamp, len(P), on.sum(), gok.sum()))
    for lo, hi in ((0, 4), (4, 10), (10, 1e9)):
        s = (rim >= lo) & (rim < hi)
        if s.any():
            print('  %2d-%s px from the mask contour: %5d points, depth error median %+.1f p90 %+.1f mm, normal error '
                  'median %.1f p90 %.1f deg' % (lo, '%d' % hi if hi < 1e9 else 'inf', s.sum(), 1e3 * np.median(dz[s]),
                                                 1e3 * np.percentile(dz[s], 90), np.median(ang[s]), np.percentile(ang[s], 90)))


if __name__ == '__main__':
    main()
