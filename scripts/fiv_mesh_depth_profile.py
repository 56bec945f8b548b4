#!/usr/bin/python3
"""Where a recorded object mesh is too large: front and back depth against the truth, per frame.

Rasterises /fiv/object_mesh of a recording (launch/record_pipeline.launch) and /gt/object_mesh
of the ground-truth bag (fiv_synth --gt) into the left camera (nearest and farthest surface per
pixel, perspective-correct) and prints per foreground frame: silhouette pixels of each and of
both, the median front-depth difference, the median thickness of each and the median / p90
back-depth difference over the pixels both cover (m). A back difference well above the front
one says the hidden side is too deep (docs/evaluation.md). Needs rosbag and numpy only.

With --peak-speed V (m/s, the scorer's peak_speed_mps) it also splits the vertex velocity
error (against the nearest true vertex's velocity, every foreground frame but the first) into
the parts along and across the viewing ray, medians in % of V, visible and hidden vertices.

usage: scripts/fiv_mesh_depth_profile.py --recorded OUT/pipeline_outputs.bag --gt SCENE_gt.bag
                                         [--frames 0,12,23] [--peak-speed V]
"""
import argparse

import numpy as np
import rosbag


def meshes(path, topic):
    out = {}
    with rosbag.Bag(path) as bag:
        for _, m, _ in bag.read_messages(topics=[topic]):
            out[round(m.header.stamp.to_sec(), 3)] = m
    return out


def camera(path):
    with rosbag.Bag(path) as bag:
        for _, m, _ in bag.read_messages(topics=['/stereo/left/camera_info']):
            return m.P[0], m.P[5], m.P[2], m.P[6], m.width, m.height
    raise SystemExit('%s: no /stereo/left/camera_info' % path)


def raster(m, cam):
    fx, fy, cx, cy, w, h = cam
    p = np.array(m.positions, dtype=np.float64).reshape(-1, 3)
    tris = np.array(m.triangles, dtype=np.int64).reshape(-1, 3)
    u, v, z = fx * p[:, 0] / p[:, 2] + cx, fy * p[:, 1] / p[:, 2] + cy, p[:, 2]
    front, back = np.full((h, w), np.inf), np.full((h, w), -np.inf)
    for a, b, c in tris:
        xs, ys = np.array([u[a], u[b], u[c]]), np.array([v[a], v[b], v[c]])
        x0, x1 = max(int(np.floor(xs.min())), 0), min(int(np.ceil(xs.max())), w - 1)
        y0, y1 = max(int(np.floor(ys.min())), 0), min(int(np.ceil(ys.max())), h - 1)
        d = (ys[1] - ys[2]) * (xs[0] - xs[2]) + (xs[2] - xs[1]) * (ys[0] - ys[2])
        if x1 < x0 or y1 < y0 or abs(d) < 1e-12:
            continue
        gx, gy = np.meshgrid(np.arange(x0, x1 + 1.0), np.arange(y0, y1 + 1.0))
        l0 = ((ys[1] - ys[2]) * (gx - xs[2]) + (xs[2] - xs[1]) * (gy - ys[2])) / d
        l1 = ((ys[2] - ys[0]) * (gx - xs[2]) + (xs[0] - xs[2]) * (gy - ys[2])) / d
        inside = (l0 >= 0) & (l1 >= 0) & (1 - l0 - l1 >= 0)
        if not inside.any():
            continue
        zz = 1.0 / (l0 / z[a] + l1 / z[b] + (1 - l0 - l1) / z[c])
        f, k = front[y0:y1 + 1, x0:x1 + 1], back[y0:y1 + 1, x0:x1 + 1]
        f[inside] = np.minimum(f[inside], zz[inside])
        k[inside] = np.maximum(k[inside], zz[inside])
    return front, back


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--recorded', required=True, help='recording of record_pipeline.launch')
    ap.add_argument('--gt', required=True, help='ground-truth bag of the same scene')
    ap.add_argument('--frames', default='', help='foreground frame indices, comma-separated (default all)')
    ap.add_argument('--peak-speed', type=float, default=0.0, help='m/s: also the velocity error split along / across the ray')
    a = ap.parse_args()
    cam = camera(a.recorded)
    rec, gt = meshes(a.recorded, '/fiv/object_mesh'), meshes(a.gt, '/gt/object_mesh')
    keys = sorted(gt)
    if a.frames:
        keys = [keys[int(i)] for i in a.frames.split(',')]
    print('stamp  px result / truth / both  front diff  thickness result / truth  back diff median / p90 (m)')
    for k in keys:
        r = rec.get(k) or rec[min(rec, key=lambda s: abs(s - k))]
        fr, br = raster(r, cam)
        fg, bg = raster(gt[k], cam)
        both = np.isfinite(fr) & np.isfinite(fg)
        if not both.any():
            print('%.3f  no common pixels' % k)
            continue
        print('%.3f  %d / %d / %d  %+.3f  %.3f / %.3f  %+.3f / %+.3f' % (
            k, np.isfinite(fr).sum(), np.isfinite(fg).sum(), both.sum(), np.median(fr[both] - fg[both]),
            np.median((br - fr)[both]), np.median((bg - fg)[both]), np.median(br[both] - bg[both]),
            np.percentile(br[both] - bg[both], 90)))
    if a.peak_speed > 0:
        velocity_split(rec, gt, a.peak_speed)


def velocity_split(rec, gt, peak):
    rows = {'visible': [], 'hidden': []}
    for k in sorted(gt)[1:]:
        r = rec.get(k)
        if r is None or not r.velocities or not r.visible:
            continue
        p = np.array(r.positions, dtype=np.float32).reshape(-1, 3)
        v = np.array(r.velocities, dtype=np.float64).reshape(-1, 3)
        vis = np.frombuffer(bytes(r.visible), dtype=np.uint8)
        gp = np.array(gt[k].positions, dtype=np.float32).reshape(-1, 3)
        gv = np.array(gt[k].velocities, dtype=np.float64).reshape(-1, 3)
        nearest = np.concatenate([np.argmin(((c[:, None, :] - gp[None, :, :]) ** 2).sum(2), axis=1)
                                  for c in np.array_split(p, max(1, len(p) // 256))])
        e = v - gv[nearest]
        ray = p / np.linalg.norm(p, axis=1, keepdims=True)
        along = (e * ray).sum(1)
        across = np.linalg.norm(e - along[:, None] * ray, axis=1)
        for name, sel in (('visible', vis == 1), ('hidden', vis == 0)):
            if sel.any():
                rows[name].append((np.median(np.linalg.norm(e[sel], axis=1)), np.median(np.abs(along[sel])), np.median(across[sel])))
    for name, r in rows.items():
        if r:
            m = np.mean(np.array(r), axis=0) / peak * 100
            print('%s vertices: velocity error median %.1f %% of peak, along the ray %.1f %%, across %.1f %% (mean over %d frames)' % (name, m[0], m[1], m[2], len(r)))


if __name__ == '__main__':
    main()
