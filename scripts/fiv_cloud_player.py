#!/usr/bin/python3
"""fiv_cloud_player: plays the sensor_msgs/PointCloud2 messages of a bag in lockstep with
fiv_lockstep_player, for `pipeline.launch input:=pointcloud`.

The lockstep player plays images and camera_info only; this node indexes the bag's clouds on
~topic (and the messages of ~extra_topics) by header stamp and, whenever a message arrives on
~trigger_topic (default /stereo/left/camera_info, which the player publishes first for every
frame), publishes the cloud with that stamp on ~output_topic and each extra topic's message with that
stamp on ~<topic> (the node's name + the topic). So every frame's cloud arrives with its masks and
camera_info and completion's ExactTime synchroniser matches them.

Why the extra topics: the lockstep player advertises a topic only when it first publishes it,
except its start topics and their camera_info; a subscriber of any other topic connects a
moment later and loses the first frames (seen here: /stereo/right/camera_info of a bag without
a right image, the first 2 of 12 frames never completed). Republished from this node, which is
up before the player starts, they arrive from the first frame on.

Private parameters:
  bag            the bag (absolute path)
  topic          cloud topic in the bag (default /fiv/points)
  output_topic   the topic published (default: ~topic; pipeline.launch: points, under its ns)
  extra_topics   space separated bag topics republished under the node's name (default "")
  trigger_topic  stamps to answer (sensor_msgs/CameraInfo; default /stereo/left/camera_info)
  enabled        false: do nothing (live mode with rosbag play, which plays every topic)
A trigger stamp with no cloud in the bag is logged (throttled) and counted; the summary is
logged at shutdown.
"""
import threading

import rosbag
import rospy
from sensor_msgs.msg import CameraInfo, PointCloud2


class CloudPlayer:
    def __init__(self):
        self.bag_path = rospy.get_param("~bag")
        self.topic = rospy.get_param("~topic", "/fiv/points")
        self.extra_topics = rospy.get_param("~extra_topics", "").split()
        trigger = rospy.get_param("~trigger_topic", "/stereo/left/camera_info")
        self.ready = threading.Event()
        self.published = 0
        self.missing = 0
        self.last = None
        self.clouds = {}
        self.extra = {t: {} for t in self.extra_topics}
        self.output_topic = rospy.get_param("~output_topic", self.topic)
        self.pub = rospy.Publisher(self.output_topic, PointCloud2, queue_size=10)
        self.extra_pubs = {}
        # Subscribed first, so that no trigger is missed while the bag is indexed.
        self.sub = rospy.Subscriber(trigger, CameraInfo, self.on_trigger, queue_size=100)
        with rosbag.Bag(self.bag_path) as bag:
            for topic, msg, _ in bag.read_messages(topics=[self.topic] + self.extra_topics):
                if topic == self.topic:
                    if msg._type != "sensor_msgs/PointCloud2":
                        rospy.logerr("fiv_cloud_player: %s in %s is %s, not sensor_msgs/PointCloud2; ignored",
                                     self.topic, self.bag_path, msg._type)
                        continue
                    self.clouds[msg.header.stamp.to_nsec()] = msg
                else:
                    self.extra[topic][msg.header.stamp.to_nsec()] = msg
                    if topic not in self.extra_pubs:
                        self.extra_pubs[topic] = rospy.Publisher(rospy.get_name() + topic, type(msg), queue_size=10)
        if not self.clouds:
            rospy.logerr("fiv_cloud_player: no sensor_msgs/PointCloud2 on %s in %s: completion will get no geometry",
                         self.topic, self.bag_path)
        else:
            rospy.loginfo("fiv_cloud_player: %d clouds on %s, played on %s at each %s", len(self.clouds), self.topic,
                          self.pub.resolved_name, trigger)
        for t in self.extra_topics:
            if not self.extra[t]:
                rospy.logerr("fiv_cloud_player: extra topic %s is not in %s", t, self.bag_path)
        self.ready.set()

    def on_trigger(self, info):
        self.ready.wait()
        stamp = info.header.stamp.to_nsec()
        if stamp == self.last:  # the same frame announced twice
            return
        self.last = stamp
        for topic, msgs in self.extra.items():
            m = msgs.get(stamp)
            if m is not None:
                self.extra_pubs[topic].publish(m)
        cloud = self.clouds.get(stamp)
        if cloud is None:
            self.missing += 1
            rospy.logwarn_throttle(10, "fiv_cloud_player: no cloud stamped %.6f in the bag (%d so far): that frame "
                                   "gets no completion input", info.header.stamp.to_sec(), self.missing)
            return
        cloud = PointCloud2(header=cloud.header, height=cloud.height, width=cloud.width, fields=cloud.fields,
                            is_bigendian=cloud.is_bigendian, point_step=cloud.point_step, row_step=cloud.row_step,
                            data=cloud.data, is_dense=cloud.is_dense)
        self.pub.publish(cloud)
        self.published += 1

    def summary(self):
        rospy.loginfo("fiv_cloud_player: %d clouds published, %d frames without a cloud", self.published, self.missing)


def main():
    rospy.init_node("fiv_cloud_player")
    if not rospy.get_param("~enabled", True):
        rospy.loginfo("fiv_cloud_player: disabled")
        rospy.spin()
        return
    player = CloudPlayer()
    rospy.on_shutdown(player.summary)
    rospy.spin()


if __name__ == "__main__":
    main()
