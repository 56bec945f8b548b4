"""Helpers shared by the rostest checkers (imported from the checker's own folder, or through
sys.path from test/nodes): a numpy image as sensor_msgs/Image, a rectified pinhole camera_info,
the edge defects of a triangle mesh."""
import numpy as np
from sensor_msgs.msg import CameraInfo, Image


def image(arr, enc, stamp):
    m = Image()
    m.header.stamp = stamp
    m.header.frame_id = 'stereo_left_optical'
    m.height, m.width = arr.shape[:2]
    m.encoding = enc
    m.step = arr.strides[0]
    m.data = arr.tobytes()
    return m


def info(right, width, height, fx, baseline):
    """camera_info of a rectified pair, principal point at the centre, right P[3] = -fx * baseline."""
    c = CameraInfo()
    c.header.frame_id = 'stereo_left_optical'
    c.width, c.height = width, height
    c.distortion_model = 'plumb_bob'
    c.D = [0.0] * 5
    c.K = [fx, 0, width / 2, 0, fx, height / 2, 0, 0, 1]
    c.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    c.P = [fx, 0, width / 2, -fx * baseline if right else 0.0, 0, fx, height / 2, 0, 0, 0, 1, 0]
    return c


def edge_defects(tris):
    """(boundary or non-manifold edges, inconsistently oriented edges) of a triangle list: a closed,
    consistently oriented surface uses every undirected edge exactly twice, once each way."""
    if len(tris) == 0:
        return 0, 0
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    lo, hi = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    key = lo * (int(tris.max()) + 1) + hi
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    open_edges = int(np.sum(counts != 2))
    forward = np.bincount(inv, weights=(e[:, 0] < e[:, 1]).astype(np.float64), minlength=len(counts))
    misoriented = int(np.sum((counts == 2) & (forward != 1)))
    return open_edges, misoriented
