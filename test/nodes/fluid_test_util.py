"""Helpers of the fluid-stage rostest checkers (check_fluid_nodelet.py, check_floor_plane_nodelet.py):
ground truth from the synthetic walker bags, mesh <-> message, transforms, closedness and an
inside test (generalised winding number) in numpy."""

import numpy as np
import rosbag
from fluid_in_video.msg import Mesh
from geometry_msgs.msg import TransformStamped
from genpy.dynamic import generate_dynamic

from fiv_test_msgs import edge_defects  # noqa: F401  (this folder; re-exported for the fluid checkers)

# tf2_msgs has no Python package on Debian (only C++ headers): the class from its definition
# (the same md5 as tf2_msgs/TFMessage, so roscpp's tf listener accepts it).
TFMessage = generate_dynamic('tf2_msgs/TFMessage', 'geometry_msgs/TransformStamped[] transforms\n' + '=' * 80 +
                             '\nMSG: geometry_msgs/TransformStamped\n' + TransformStamped._full_text)['tf2_msgs/TFMessage']


def quat_to_matrix(q):
    x, y, z, w = q
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def transform_to_rt(tf):
    """geometry_msgs/Transform -> (R, t) with p_parent = R p_child + t."""
    r, t = tf.rotation, tf.translation
    return quat_to_matrix((r.x, r.y, r.z, r.w)), np.array([t.x, t.y, t.z])


def read_static_tf(bag_path, parent, child):
    """The first parent -> child TransformStamped on /tf_static of a bag, or None."""
    with rosbag.Bag(bag_path) as bag:
        for _, msg, _ in bag.read_messages(topics=['/tf_static']):
            for t in msg.transforms:
                if t.header.frame_id == parent and t.child_frame_id == child:
                    return t
    return None


def read_gt_meshes(bag_path, n):
    """The first n /gt/object_mesh messages and the /gt/background_mesh of a fiv_synth ground-truth bag."""
    objects, background = [], None
    with rosbag.Bag(bag_path) as bag:
        for topic, msg, _ in bag.read_messages(topics=['/gt/object_mesh', '/gt/background_mesh']):
            if topic == '/gt/background_mesh' and background is None:
                background = msg
            elif topic == '/gt/object_mesh' and len(objects) < n and len(msg.triangles) > 0:
                objects.append(msg)
            if len(objects) >= n and background is not None:
                break
    return objects, background


def to_mesh_msg(m):
    """A bag's dynamic message class -> fluid_in_video/Mesh of this package (publishable)."""
    out = Mesh()
    out.header.stamp, out.header.frame_id = m.header.stamp, m.header.frame_id
    out.positions, out.normals, out.velocities = list(m.positions), list(m.normals), list(m.velocities)
    out.visible, out.triangles = list(bytearray(m.visible)) if m.visible else [], list(m.triangles)
    return out


def mesh_arrays(m):
    return (np.asarray(m.positions, np.float64).reshape(-1, 3), np.asarray(m.triangles, np.int64).reshape(-1, 3))


def inside_samples(verts, tris, origin, h, shape):
    """Inside mask [z, y, x] of a closed mesh at the points origin + h * (i, j, k): parity of the
    crossings of a +x ray from each point (the lattice is offset by a tiny irrational fraction of h
    so that no ray meets an edge or a vertex exactly)."""
    nz, ny, nx = shape
    o = np.asarray(origin, np.float64) + h * np.array([0.0, 1e-4 * np.pi, 1e-4 * np.e])
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
    jlo, jhi = np.ceil((lo[:, 1] - o[1]) / h).astype(int), np.floor((hi[:, 1] - o[1]) / h).astype(int)
    klo, khi = np.ceil((lo[:, 2] - o[2]) / h).astype(int), np.floor((hi[:, 2] - o[2]) / h).astype(int)
    counts = np.zeros((nz, ny, nx + 1), np.int32)
    for dj in range(int(np.max(jhi - jlo, initial=-1)) + 1):
        for dk in range(int(np.max(khi - klo, initial=-1)) + 1):
            j, k = jlo + dj, klo + dk
            sel = (j <= jhi) & (k <= khi) & (j >= 0) & (j < ny) & (k >= 0) & (k < nz)
            if not np.any(sel):
                continue
            A, B, C, js, ks = a[sel], b[sel], c[sel], j[sel], k[sel]
            qy, qz = o[1] + h * js, o[2] + h * ks
            d = (B[:, 1] - A[:, 1]) * (C[:, 2] - A[:, 2]) - (C[:, 1] - A[:, 1]) * (B[:, 2] - A[:, 2])
            u = ((B[:, 1] - qy) * (C[:, 2] - qz) - (C[:, 1] - qy) * (B[:, 2] - qz))
            v = ((C[:, 1] - qy) * (A[:, 2] - qz) - (A[:, 1] - qy) * (C[:, 2] - qz))
            w = d - u - v
            hit = (np.abs(d) > 1e-15) & (((u > 0) & (v > 0) & (w > 0)) | ((u < 0) & (v < 0) & (w < 0)))
            if not np.any(hit):
                continue
            u, v, w, d = u[hit] / d[hit], v[hit] / d[hit], w[hit] / d[hit], None
            x = u * A[hit, 0] + v * B[hit, 0] + w * C[hit, 0]
            i0 = np.clip(np.ceil((x - o[0]) / h).astype(int), 0, nx)
            np.add.at(counts, (ks[hit], js[hit], i0), 1)
    return (np.cumsum(counts, axis=2)[:, :, :nx] % 2) == 1


def deep_inside_cells(verts, tris, grid_origin, dx, dims, depth, sub=4):
    """Cells of a grid (cell centres grid_origin + dx * (i, j, k), dims (nx, ny, nz)) whose centre
    lies more than `depth` inside a closed mesh: every sample of a dx/sub lattice within `depth`
    of the centre is inside. Boolean [z, y, x]."""
    nx, ny, nz = dims
    h = dx / sub
    r = int(np.ceil(depth / h))
    go = np.asarray(grid_origin, np.float64)
    lo_c = np.maximum(np.floor((verts.min(axis=0) - go) / dx).astype(int), 0)
    hi_c = np.minimum(np.ceil((verts.max(axis=0) - go) / dx).astype(int), np.array([nx, ny, nz]) - 1)
    out = np.zeros((nz, ny, nx), bool)
    if np.any(hi_c < lo_c):
        return out
    fo = go + dx * lo_c - h * r  # fine lattice through the cell centres, padded by r samples
    fshape = tuple(int(x) for x in (sub * (hi_c - lo_c)[::-1] + 2 * r + 1))
    mask = inside_samples(verts, tris, fo, h, fshape)
    g = np.arange(-r, r + 1)
    oz, oy, ox = np.meshgrid(g, g, g, indexing='ij')
    ball = (ox ** 2 + oy ** 2 + oz ** 2) * h * h <= depth * depth
    oz, oy, ox = oz[ball], oy[ball], ox[ball]
    k, j, i = np.indices(tuple((hi_c - lo_c + 1)[::-1]))
    k, j, i = k.ravel(), j.ravel(), i.ravel()
    fk, fj, fi = r + sub * k, r + sub * j, r + sub * i
    cand = mask[fk, fj, fi]
    k, j, i, fk, fj, fi = k[cand], j[cand], i[cand], fk[cand], fj[cand], fi[cand]
    deep = np.ones(len(k), bool)
    for s in range(0, len(oz), 512):
        deep &= mask[fk[:, None] + oz[None, s:s + 512], fj[:, None] + oy[None, s:s + 512],
                     fi[:, None] + ox[None, s:s + 512]].all(axis=1)
    out[k[deep] + lo_c[2], j[deep] + lo_c[1], i[deep] + lo_c[0]] = True
    return out


def winding_numbers(points, verts, tris, chunk=256):
    """Generalised winding number (Jacobson et al. 2013) of a closed mesh at each point: ~1 inside, ~0 outside."""
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    w = np.zeros(len(points))
    for s in range(0, len(points), chunk):
        p = points[s:s + chunk, None, :]
        A, B, C = a[None] - p, b[None] - p, c[None] - p
        la, lb, lc = (np.linalg.norm(X, axis=2) for X in (A, B, C))
        det = np.einsum('ijk,ijk->ij', A, np.cross(B, C))
        den = (la * lb * lc + np.einsum('ijk,ijk->ij', A, B) * lc + np.einsum('ijk,ijk->ij', B, C) * la +
               np.einsum('ijk,ijk->ij', C, A) * lb)
        w[s:s + chunk] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return w


def grid_arrays(vol):
    """VoxelGrid message -> (phi[z, y, x], cell centres (N, 3) in the same order, voxel size)."""
    nx, ny, nz = vol.dimensions
    phi = np.asarray(vol.data, np.float32).reshape(nz, ny, nx)
    k, j, i = np.indices((nz, ny, nx))
    o = np.array([vol.origin.x, vol.origin.y, vol.origin.z])
    centres = o + vol.voxel_size * np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)
    return phi, centres, vol.voxel_size
