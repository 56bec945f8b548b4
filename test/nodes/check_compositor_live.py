#!/usr/bin/python3
"""rostest checker for the compositor nodelet in live mode (compositor_live.test).

A liquid ball and a foreground depth (the left half of the image at 1 m, in front of the ball)
with stamp 1, then a burst of frames with later stamps, faster than the compositor renders:
  1. the last frame comes out, the composites' stamps only increase and some frames are skipped;
  2. every frame is either rendered or reported skipped on /fiv/stats (stage "compositor",
     reason "live: a newer frame came in");
  3. each composite shows the ball of stamp 1 on the right half and the depth of stamp 1 hides
     it on the left half (the newest inputs at or before the frame, not waited for).
"""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from check_compositor import F, H, W, ball_volume, left_info, make_image
from fluid_in_video.msg import StageStats, VoxelGrid
from sensor_msgs.msg import CameraInfo, Image

BURST = 25  # below the live subscriber queue (live_queue_size, 30): ROS itself drops none


class CompositorLiveTest(unittest.TestCase):
    def setUp(self):
        self.out = []
        self.stats = []
        rospy.Subscriber("/fiv/composite/image", Image, self.out.append, queue_size=100)
        rospy.Subscriber("/fiv/stats", StageStats, self.stats.append, queue_size=200)
        self.info = rospy.Publisher("/stereo/left/camera_info", CameraInfo, queue_size=1, latch=True)
        self.image = rospy.Publisher("/stereo/left/image_rect_color", Image, queue_size=BURST + 5)
        self.volume = rospy.Publisher("/fiv/fluid/volume", VoxelGrid, queue_size=10)
        self.depth = rospy.Publisher("/fiv/depth", Image, queue_size=10)
        self.bg = rospy.Publisher("/fiv/background/depth", Image, queue_size=1, latch=True)
        self.info.publish(left_info())
        self.bg.publish(self.depth_image(np.full((H, W), 4.0, np.float32), rospy.Time(0)))
        deadline = time.time() + 30
        while time.time() < deadline and min(p.get_num_connections() for p in (self.image, self.volume, self.depth)) == 0:
            time.sleep(0.1)
        self.assertGreater(self.image.get_num_connections(), 0, "the compositor never subscribed")
        time.sleep(1.0)

    @staticmethod
    def depth_image(d, stamp):
        msg = Image()
        msg.header.stamp = stamp
        msg.header.frame_id = "stereo_left_optical"
        msg.height, msg.width, msg.encoding, msg.step = H, W, "32FC1", 4 * W
        msg.data = d.astype(np.float32).tobytes()
        return msg

    def test_newest_frames_with_the_newest_inputs(self):
        u = np.indices((H, W))[1]
        near = np.where(u < W // 2, 1.0, np.nan).astype(np.float32)  # the left half: an object at 1 m
        self.volume.publish(ball_volume(rospy.Time(1)))
        self.depth.publish(self.depth_image(near, rospy.Time(1)))
        time.sleep(0.5)
        frames = {}
        for k in range(2, 2 + BURST):
            msg, img = make_image(rospy.Time(k), k)
            frames[msg.header.stamp] = img
            self.image.publish(msg)
        last = rospy.Time(1 + BURST)
        deadline = time.time() + 30
        while time.time() < deadline and not any(m.header.stamp == last for m in self.out):
            time.sleep(0.05)
        time.sleep(1.0)  # the skipped frames' reports
        stamps = [m.header.stamp for m in self.out]
        # 1. the newest frame always runs; in order; a burst is not rendered frame by frame
        self.assertIn(last, stamps, "the last frame of the burst never came out")
        self.assertEqual(stamps, sorted(set(stamps)), "composites out of order or repeated")
        self.assertLess(len(stamps), BURST, "no frame of the burst was skipped")
        # 2. every frame rendered or reported skipped
        mine = [s for s in self.stats if s.stage == "compositor"]
        self.assertTrue(mine, "no compositor stats")
        self.assertEqual(mine[-1].frames_processed, len(stamps))
        self.assertEqual(mine[-1].frames_dropped, BURST - len(stamps))
        skipped = [s for s in mine if s.drop_reason]
        self.assertEqual(len(skipped), BURST - len(stamps))
        self.assertTrue(all(s.drop_reason == "live: a newer frame came in" for s in skipped))
        self.assertFalse({s.header.stamp for s in skipped} & set(stamps), "a skipped frame was rendered")
        # 3. the ball of stamp 1, hidden on the left by the depth of stamp 1
        cx, cy = (W - 1) / 2.0, (H - 1) / 2.0
        v = np.indices((H, W))[0]
        r = F * 0.4 / np.sqrt(2.0 ** 2 - 0.4 ** 2)
        inside_right = ((u - cx) ** 2 + (v - cy) ** 2 < (0.8 * r) ** 2) & (u > cx + 2)
        for m in self.out:
            out = np.frombuffer(m.data, np.uint8).reshape(H, W, 3)
            changed = np.any(np.abs(out.astype(int) - frames[m.header.stamp].astype(int)) > 2, axis=2)
            self.assertGreater(changed[inside_right].mean(), 0.5, "the ball of stamp 1 did not show")
            self.assertEqual(int(changed[:, :W // 2].sum()), 0, "the depth of stamp 1 did not hide the ball")


if __name__ == "__main__":
    rospy.init_node("check_compositor_live")
    rostest.rosrun("fluid_in_video", "compositor_live", CompositorLiveTest, sys.argv)
