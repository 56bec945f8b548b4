#!/usr/bin/python3
"""Makes a `pipeline.launch input:=pointcloud` bag from a fiv_synth input bag and its
ground-truth bag (the stand-in for a depth sensor that gives oriented points and masks):

  make_pointcloud_bag.py INPUT.bag GT.bag OUT.bag [POINTS_TOPIC] [STRIDE]

OUT.bag holds, for every stamp of INPUT.bag:
  /stereo/left/image_raw, /stereo/left/camera_info, /stereo/right/camera_info  (copied)
  /fiv/left/mask, /fiv/right/mask   (mono8, the ground-truth silhouettes /gt/{left,right}/mask)
  POINTS_TOPIC (default /fiv/points) sensor_msgs/PointCloud2 x y z normal_x normal_y normal_z
      (float32, stereo_left_optical): the ground-truth left depth inside the left mask, every
      STRIDE-th pixel (default 2), normals from the cross product of the depth map's
      neighbour differences, turned towards the camera; an empty cloud when the mask is empty
  /tf_static (copied)
No right image: input:=pointcloud renders on the left image only.
"""
import sys

import numpy as np
import rosbag
from sensor_msgs.msg import PointCloud2, PointField


def depth_array(msg):
    return np.frombuffer(msg.data, np.float32).reshape(msg.height, msg.step // 4)[:, :msg.width]


def mask_array(msg):
    return np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)[:, :msg.width]


def oriented_points(depth, mask, fx, fy, cx, cy, stride):
    h, w = depth.shape
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    z = depth.astype(np.float32)
    pts = np.dstack(((u - cx) / fx * z, (v - cy) / fy * z, z))
    # Central differences of the back-projected map (one-sided at the border).
    du = np.zeros_like(pts)
    dv = np.zeros_like(pts)
    du[:, 1:-1] = pts[:, 2:] - pts[:, :-2]
    dv[1:-1, :] = pts[2:, :] - pts[:-2, :]
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=2)
    ok = (mask > 0) & np.isfinite(z) & (z > 0) & np.isfinite(norm) & (norm > 1e-12)
    # Neighbours across the silhouette edge jump in depth: keep pixels whose 4-neighbours are
    # all inside the mask so the differences stay on the object.
    inner = np.zeros_like(ok)
    inner[1:-1, 1:-1] = (mask[1:-1, 1:-1] > 0) & (mask[:-2, 1:-1] > 0) & (mask[2:, 1:-1] > 0) & \
        (mask[1:-1, :-2] > 0) & (mask[1:-1, 2:] > 0)
    ok &= inner
    sel = np.zeros_like(ok)
    sel[::stride, ::stride] = True
    ok &= sel
    p = pts[ok]
    nn = n[ok] / norm[ok][:, None]
    flip = np.einsum("ij,ij->i", nn, p) > 0  # towards the camera: n . p < 0
    nn[flip] *= -1.0
    return p.astype(np.float32), nn.astype(np.float32)


def make_cloud(header, p, n):
    msg = PointCloud2()
    msg.header = header
    msg.height = 1
    msg.width = len(p)
    msg.fields = [PointField(name, 4 * i, PointField.FLOAT32, 1)
                  for i, name in enumerate(("x", "y", "z", "normal_x", "normal_y", "normal_z"))]
    msg.is_bigendian = sys.byteorder == "big"
    msg.point_step = 24
    msg.row_step = 24 * len(p)
    msg.is_dense = True
    msg.data = np.hstack((p, n)).astype(np.float32).tobytes() if len(p) else b""
    return msg


def main(argv):
    if len(argv) < 4:
        sys.stderr.write(__doc__)
        return 2
    in_path, gt_path, out_path = argv[1:4]
    points_topic = argv[4] if len(argv) > 4 else "/fiv/points"
    stride = int(argv[5]) if len(argv) > 5 else 2
    masks = {}
    depths = {}
    with rosbag.Bag(gt_path) as gt:
        for topic, msg, _ in gt.read_messages(topics=["/gt/left/mask", "/gt/right/mask", "/gt/left/depth"]):
            s = msg.header.stamp.to_nsec()
            if topic == "/gt/left/depth":
                depths[s] = depth_array(msg)
            else:
                masks[(topic, s)] = msg
    frames = 0
    with rosbag.Bag(in_path) as bag:
        info = next((m for _, m, _ in bag.read_messages(topics=["/stereo/left/camera_info"])), None)
    with rosbag.Bag(in_path) as bag, rosbag.Bag(out_path, "w") as out:
        for topic, msg, t, conn in bag.read_messages(return_connection_header=True):
            if topic == "/tf_static":
                out.write(topic, msg, t, connection_header=conn)
                continue
            if topic not in ("/stereo/left/image_raw", "/stereo/left/camera_info", "/stereo/right/camera_info"):
                continue
            out.write(topic, msg, t)
            if topic != "/stereo/left/image_raw":
                continue
            s = msg.header.stamp.to_nsec()
            lm = masks.get(("/gt/left/mask", s))
            rm = masks.get(("/gt/right/mask", s))
            if lm is None or rm is None or s not in depths or info is None:
                sys.stderr.write("make_pointcloud_bag: no ground truth (masks, depth, camera_info) for stamp %d\n" % s)
                return 1
            out.write("/fiv/left/mask", lm, t)
            out.write("/fiv/right/mask", rm, t)
            fx, cx, fy, cy = info.P[0], info.P[2], info.P[5], info.P[6]
            p, n = oriented_points(depths[s], mask_array(lm), fx, fy, cx, cy, stride)
            out.write(points_topic, make_cloud(msg.header, p, n), t)
            frames += 1
    print("make_pointcloud_bag: %d frames into %s (%s)" % (frames, out_path, points_topic))
    return 0 if frames else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
