#!/usr/bin/env python3
"""rostest checker for StereoNodelet in live conditions (issues 3 and 8). A textured plane at
4 px is the background; an object at 8 px is the foreground.
1. background pairs 2 and 3 of 5 never arrive: the background disparity (~4 px) is matched
   from pairs 1, 4, 5 and pair 6 is foreground (disparity ~8 px on the mask; the old
   count-based rule took it as the 4th background pair: all invalid);
2. dynamic_reconfigure max_disparity 6: the next pair's disparities are all <= 6; a refused
   value (min_disparity above max_disparity) is put back and the output keeps working;
3. the node is killed and respawned: its first pair is past the background, so it restores
   and republishes the background disparity (stamped as the first background pair) and
   matches the object at once."""
import struct
import sys
import threading
import time
import unittest

import dynamic_reconfigure.client
import numpy as np
import rosnode
import rospy
import rostest
from sensor_msgs.msg import CameraInfo, Image

import fiv_test_msgs  # this folder

W, H, FX, B = 64, 48, 100.0, 0.1
ROWS, COLS = slice(12, 36), slice(24, 48)


image = fiv_test_msgs.image


def info(right):
    return fiv_test_msgs.info(right, W, H, FX, B)


def stamp(frame):
    return rospy.Time.from_sec(300.0 + 0.1 * (frame - 1))


class Disparity:
    """stereo_msgs/DisparityImage read from a rospy.AnyMsg (stereo_msgs has no Python package
    here): the outer header's stamp and the 32FC1 image that follows it."""

    def __init__(self, raw):
        b = bytes(raw._buff)
        secs, nsecs, n = struct.unpack_from('<III', b, 4)
        self.stamp = rospy.Time(secs, nsecs)
        img = Image()
        img.deserialize(b[16 + n:])  # reads its own fields; f, T, window follow
        self.image = np.frombuffer(bytes(img.data), np.float32).reshape(img.height, img.width)


def disparity(m):
    return m.image


class Live(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.disp, self.bg = {}, []
        rospy.Subscriber('/fiv/disparity', rospy.AnyMsg, self.on_disp)
        rospy.Subscriber('/fiv/background/disparity', rospy.AnyMsg, self.on_bg)
        self.pub = {k: rospy.Publisher(t, c, queue_size=10, latch=(c is CameraInfo)) for k, t, c in [
            ('l', '/stereo/left/image_rect_color', Image), ('r', '/stereo/right/image_rect_color', Image),
            ('m', '/fiv/left/mask', Image), ('li', '/stereo/left/camera_info', CameraInfo),
            ('ri', '/stereo/right/camera_info', CameraInfo)]}
        self.pub['li'].publish(info(False))
        self.pub['ri'].publish(info(True))
        rng = np.random.RandomState(7)
        tex = rng.randint(0, 255, (H, W + 16, 3)).astype(np.uint8)
        self.bl, self.br = tex[:, 8:8 + W].copy(), tex[:, 12:12 + W].copy()        # plane at 4 px
        obj = rng.randint(0, 255, (H, W + 16, 3)).astype(np.uint8)
        self.fl, self.fr = self.bl.copy(), self.br.copy()
        self.fl[ROWS, COLS] = obj[ROWS, 8 + COLS.start:8 + COLS.stop]               # object at 8 px
        self.fr[ROWS, COLS.start - 8:COLS.stop - 8] = obj[ROWS, 8 + COLS.start:8 + COLS.stop]
        self.empty = np.zeros((H, W), np.uint8)
        self.mask = self.empty.copy()
        self.mask[ROWS, COLS] = 255

    def on_disp(self, raw):
        m = Disparity(raw)
        with self.lock:
            self.disp[round(m.stamp.to_sec(), 3)] = m.image

    def on_bg(self, raw):
        m = Disparity(raw)
        with self.lock:
            self.bg.append(m)

    def send(self, frame, fg):
        st = stamp(frame)
        self.pub['l'].publish(image(self.fl if fg else self.bl, 'rgb8', st))
        self.pub['r'].publish(image(self.fr if fg else self.br, 'rgb8', st))
        self.pub['m'].publish(image(self.mask if fg else self.empty, 'mono8', st))

    def result(self, frame, timeout=30.0):
        key = round(stamp(frame).to_sec(), 3)
        t0 = time.time()
        while time.time() - t0 < timeout:
            with self.lock:
                if key in self.disp:
                    return self.disp[key]
            time.sleep(0.05)
        self.fail('no disparity for frame %d' % frame)

    def wait_connected(self, timeout=30.0):
        t0 = time.time()
        while any(self.pub[k].get_num_connections() < 1 for k in ('l', 'r', 'm')) and time.time() - t0 < timeout:
            time.sleep(0.1)
        time.sleep(1.0)

    def object_disparities(self, d):
        v = d[ROWS, COLS.start + 2:COLS.stop - 2]  # away from the occlusion at the object's left edge
        return v[np.isfinite(v)]

    def test_live(self):
        self.wait_connected()
        # 1. Background pairs 2 and 3 dropped.
        for f in (1, 4, 5):
            self.send(f, False)
            self.assertFalse(np.isfinite(self.result(f)).any(), 'background frame %d: all invalid' % f)
        self.send(6, True)
        v = self.object_disparities(self.result(6))
        self.assertGreater(v.size, 0.8 * 24 * 20, 'frame 6 is after the background period: the object is matched')
        self.assertLess(abs(float(np.median(v)) - 8.0), 0.5)
        time.sleep(0.5)
        with self.lock:
            self.assertEqual(len(self.bg), 1)
            b = disparity(self.bg[0])
        self.assertLess(abs(float(np.nanmedian(b[:, 8:])) - 4.0), 0.5, 'background plane at 4 px')
        self.assertEqual(rospy.get_param('/fiv/stereo/background_record/count'), 3, 'background from the 3 received pairs')

        # 2. Live label range, then a refused value.
        client = dynamic_reconfigure.client.Client('/fiv/stereo', timeout=20)
        self.assertEqual(client.update_configuration({'max_disparity': 6})['max_disparity'], 6)
        self.send(7, True)
        v = self.object_disparities(self.result(7))
        self.assertGreater(v.size, 0)
        self.assertLessEqual(float(v.max()), 6.5, 'max_disparity 6 applies from the next pair')
        cfg = client.update_configuration({'min_disparity': 10})
        self.assertEqual(cfg['min_disparity'], 0, 'min_disparity > max_disparity must be refused and put back')
        self.send(8, True)
        v = self.object_disparities(self.result(8))
        self.assertGreater(v.size, 0.8 * 24 * 20)
        self.assertLessEqual(float(v.max()), 6.5)
        client.update_configuration({'max_disparity': 12})

        # 3. Respawn mid-sequence.
        rosnode.kill_nodes(['/fiv/stereo'])
        time.sleep(2.0)
        rospy.wait_for_service('/fiv/stereo/set_parameters', timeout=30)
        self.wait_connected()
        with self.lock:
            self.bg = []
        self.send(12, True)
        v = self.object_disparities(self.result(12))
        self.assertGreater(v.size, 0.8 * 24 * 20, 'the respawned node must match the object, not take it as background')
        self.assertLess(abs(float(np.median(v)) - 8.0), 0.5)
        time.sleep(1.0)
        with self.lock:
            self.assertEqual(len(self.bg), 1, 'the restored background disparity is republished')
            self.assertAlmostEqual(self.bg[0].stamp.to_sec(), stamp(1).to_sec(), places=3)
            b = disparity(self.bg[0])
        self.assertLess(abs(float(np.nanmedian(b[:, 8:])) - 4.0), 0.5)


if __name__ == '__main__':
    rospy.init_node('check_stereo_live')
    rostest.rosrun('fluid_in_video', 'check_stereo_live', Live, sys.argv)
