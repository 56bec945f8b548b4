#!/usr/bin/env python3
"""rostest checker for SegmentationNodelet in live conditions (issues 3 and 8):
1. background pairs 2 and 3 of 5 never arrive: pairs 1, 4, 5 get empty masks and build the
   model, pair 6 (an object in view) is foreground (the old count-based rule took it as the
   4th background pair and gave it an empty mask);
2. dynamic_reconfigure bc_min_blob_area above the object's area removes it from the next
   mask; set back, it returns;
3. the node is killed and respawned: its first pair is past the background, so it restores the
   saved model (parameter-server record) and segments the object at once, instead of learning
   a background from it;
4. a second input on the same roscore (another room, later stamps: a second bag) after another
   respawn: the record is of the first input (its signature does not match), so the node learns
   this input's background from its own empty pairs instead of restoring the first one's."""
import sys
import threading
import time
import unittest

import dynamic_reconfigure.client
import numpy as np
import rosnode
import rospy
import rostest
from sensor_msgs.msg import Image

import fiv_test_msgs  # this folder

W, H = 64, 48
OBJ = (slice(16, 32), slice(24, 40))  # 16 x 16 = 256 pixels


image = fiv_test_msgs.image


def stamp(frame):
    return rospy.Time.from_sec(200.0 + 0.1 * (frame - 1))


class Live(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.masks = {}
        rospy.Subscriber('/fiv/left/mask', Image, self.on_mask)
        self.pl = rospy.Publisher('/stereo/left/image_rect_color', Image, queue_size=10)
        self.pr = rospy.Publisher('/stereo/right/image_rect_color', Image, queue_size=10)
        rng = np.random.RandomState(11)
        self.bg = rng.randint(30, 220, (H, W, 3)).astype(np.uint8)
        self.fg = self.bg.copy()
        self.fg[OBJ] = (255, 0, 255)
        self.bg2 = np.random.RandomState(12).randint(30, 220, (H, W, 3)).astype(np.uint8)  # the second bag's room
        self.fg2 = self.bg2.copy()
        self.fg2[OBJ] = (0, 255, 255)

    def on_mask(self, m):
        with self.lock:
            self.masks[round(m.header.stamp.to_sec(), 3)] = np.frombuffer(bytes(m.data), np.uint8).reshape(m.height, m.width)

    def send(self, frame, img):
        st = stamp(frame)
        self.pl.publish(image(img, 'rgb8', st))
        self.pr.publish(image(img, 'rgb8', st))

    def mask(self, frame, timeout=20.0):
        key = round(stamp(frame).to_sec(), 3)
        t0 = time.time()
        while time.time() - t0 < timeout:
            with self.lock:
                if key in self.masks:
                    return self.masks[key]
            time.sleep(0.05)
        self.fail('no mask for frame %d' % frame)

    def wait_connected(self, timeout=30.0):
        t0 = time.time()
        while (self.pl.get_num_connections() < 1 or self.pr.get_num_connections() < 1) and time.time() - t0 < timeout:
            time.sleep(0.1)
        time.sleep(1.0)

    def object_fraction(self, m):
        return float((m[OBJ] > 0).mean()), int((m > 0).sum() - (m[OBJ] > 0).sum())

    def test_live(self):
        self.wait_connected()
        # 1. Background pairs 2 and 3 dropped.
        for f in (1, 4, 5):
            self.send(f, self.bg)
            self.assertEqual(int((self.mask(f) > 0).sum()), 0, 'background frame %d must give an empty mask' % f)
        self.send(6, self.fg)
        inside, outside = self.object_fraction(self.mask(6))
        self.assertGreater(inside, 0.9, 'frame 6 is after the background period: its object must be foreground')
        self.assertLess(outside, 20)
        self.assertEqual(rospy.get_param('/fiv/segmentation/background_record/count'), 3, 'model from the 3 received pairs')

        # 2. Live parameter: components smaller than bc_min_blob_area are removed.
        client = dynamic_reconfigure.client.Client('/fiv/segmentation', timeout=20)
        cfg = client.update_configuration({'bc_min_blob_area': 1000})
        self.assertEqual(cfg['bc_min_blob_area'], 1000)
        self.send(7, self.fg)
        self.assertEqual(int((self.mask(7) > 0).sum()), 0, 'a 256-pixel object must go with bc_min_blob_area 1000')
        client.update_configuration({'bc_min_blob_area': 30})
        self.send(8, self.fg)
        self.assertGreater(self.object_fraction(self.mask(8))[0], 0.9, 'the object must return with bc_min_blob_area 30')

        # 3. Respawn mid-sequence.
        self.respawn()
        self.send(12, self.fg)
        inside, outside = self.object_fraction(self.mask(12))
        self.assertGreater(inside, 0.9, 'the respawned node must restore the model, not learn the object as background')
        self.assertLess(outside, 20)
        first_record = rospy.get_param('/fiv/segmentation/background_record/start')

        # 4. A second input, later stamps: its own background, learned from its empty pairs.
        self.respawn()
        for f in range(30, 35):
            self.send(f, self.bg2)
            self.assertEqual(int((self.mask(f) > 0).sum()), 0,
                             'pair %d of the second input is its background: an empty mask (restoring the first '
                             'input\'s background makes it all foreground)' % f)
        self.send(35, self.fg2)
        inside, outside = self.object_fraction(self.mask(35))
        self.assertGreater(inside, 0.9, 'the second input\'s object must be foreground against its own background')
        self.assertLess(outside, 20)
        self.assertAlmostEqual(rospy.get_param('/fiv/segmentation/background_record/start'), stamp(30).to_sec(), places=3)
        self.assertNotAlmostEqual(first_record, stamp(30).to_sec(), places=3)
        self.assertEqual(rospy.get_param('/fiv/segmentation/background_record/count'), 5)

    def respawn(self):
        rosnode.kill_nodes(['/fiv/segmentation'])
        time.sleep(2.0)
        rospy.wait_for_service('/fiv/segmentation/set_parameters', timeout=30)
        self.wait_connected()


if __name__ == '__main__':
    rospy.init_node('check_segmentation_live')
    rostest.rosrun('fluid_in_video', 'check_segmentation_live', Live, sys.argv)
