"""Message builders shared by the segmentation/stereo rostest checkers (imported from the
checker's own folder): a numpy image as sensor_msgs/Image, a rectified pinhole camera_info."""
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
