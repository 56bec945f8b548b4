// fiv_lockstep_player: plays a contract bag frame by frame so that offline runs see every
// frame on any machine speed. For each stamp it publishes /clock, the frame's camera_info and
// images (compressed ones decompressed to raw), then waits until a message stamped with at
// least that stamp arrives on ~wait_topic (any type whose first field is a std_msgs/Header,
// read through topic_tools::ShapeShifter) or ~timeout wall seconds pass (warned, counted);
// with an empty ~wait_topic it plays at ~rate instead. /tf_static is published once, latched.
// Exits when the bag is done, so a launch with required="true" ends by itself.
#include "player_utils.h"
#include "ros/stage_reporter.h"

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_msgs/TFMessage.h>
#include <topic_tools/shape_shifter.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fiv {

struct PlayerParams {
  std::string bag;                 // bag file (required)
  std::string wait_topic;          // ack topic; empty = play at `rate`
  double timeout = 10.0;           // s (wall) to wait for the ack of one frame
  double rate = 1.0;               // playback speed factor when wait_topic is empty
  double start_delay = 1.0;        // s (wall) after the start topics have subscribers
  double subscriber_timeout = 10;  // s (wall) to wait for subscribers of the start topics
  std::string start_topics;        // space separated; empty = every image topic of the bag
  double end_delay = 0.5;          // s (wall) after the last frame before exiting
  int max_consecutive_timeouts = 10;  // give up (exit 1) after this many frames in a row without ack; 0 = never
  std::string validate() const {
    if (bag.empty()) return "~bag is not set";
    if (!(timeout > 0)) return "~timeout must be > 0 s";
    if (!(rate > 0)) return "~rate must be > 0";
    if (start_delay < 0 || subscriber_timeout < 0 || end_delay < 0) return "delays must be >= 0 s";
    return "";
  }
};

PlayerParams loadPlayerParams(const ros::NodeHandle& pnh) {
  PlayerParams p;
  pnh.param("bag", p.bag, p.bag);
  pnh.param("wait_topic", p.wait_topic, p.wait_topic);
  pnh.param("timeout", p.timeout, p.timeout);
  pnh.param("rate", p.rate, p.rate);
  pnh.param("start_delay", p.start_delay, p.start_delay);
  pnh.param("subscriber_timeout", p.subscriber_timeout, p.subscriber_timeout);
  pnh.param("start_topics", p.start_topics, p.start_topics);
  pnh.param("end_delay", p.end_delay, p.end_delay);
  pnh.param("max_consecutive_timeouts", p.max_consecutive_timeouts, p.max_consecutive_timeouts);
  return p;
}

class LockstepPlayer {
 public:
  LockstepPlayer(ros::NodeHandle& nh, const PlayerParams& params) : nh_(nh), p_(params) {}

  int run() {
    try {
      bag_.open(p_.bag, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      ROS_FATAL("fiv_lockstep_player: cannot open bag '%s': %s", p_.bag.c_str(), e.what());
      return 1;
    }
    if (!index()) return 1;
    reporter_.init(nh_, "player");
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
    if (!tf_static_.transforms.empty()) {
      tf_pub_ = nh_.advertise<tf2_msgs::TFMessage>("/tf_static", 1, true);
      tf_pub_.publish(tf_static_);
    }
    if (!p_.wait_topic.empty()) ack_sub_ = nh_.subscribe(p_.wait_topic, 100, &LockstepPlayer::onAck, this);
    publishClock(frames_.begin()->first);
    waitForSubscribers();
    ROS_INFO("fiv_lockstep_player: %zu frames from %s, %s", frames_.size(), p_.bag.c_str(),
             p_.wait_topic.empty() ? ("at rate " + std::to_string(p_.rate)).c_str()
                                   : ("lockstep on " + p_.wait_topic).c_str());
    ros::Time previous;
    size_t played = 0, timeouts = 0;
    int consecutive = 0;
    for (const auto& frame : frames_) {
      if (!ros::ok()) break;
      if (p_.wait_topic.empty() && !previous.isZero()) {
        const double dt = (frame.first - previous).toSec() / p_.rate;
        if (dt > 0) ros::WallDuration(dt).sleep();
      }
      previous = frame.first;
      reporter_.begin();
      publishClock(frame.first);
      for (const auto& m : frame.second) publishMessage(m);
      ++played;
      if (p_.wait_topic.empty()) {
        ros::spinOnce();
        reporter_.done(frame.first);
        continue;
      }
      if (waitForAck(frame.first)) {
        reporter_.done(frame.first);
        consecutive = 0;
      } else {
        ++timeouts;
        ++consecutive;
        reporter_.dropped(frame.first);
        ROS_WARN("fiv_lockstep_player: no message stamped %.6f on %s within %.1f s (frame %zu); going on",
                 frame.first.toSec(), p_.wait_topic.c_str(), p_.timeout, played - 1);
        if (p_.max_consecutive_timeouts > 0 && consecutive >= p_.max_consecutive_timeouts) {
          ROS_FATAL("fiv_lockstep_player: giving up: nothing on %s for %d frames in a row (is the pipeline "
                    "running, does every image have a camera_info?)", p_.wait_topic.c_str(), consecutive);
          bag_.close();
          return 1;
        }
      }
    }
    ros::WallTime end = ros::WallTime::now() + ros::WallDuration(p_.end_delay);
    while (ros::ok() && ros::WallTime::now() < end) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    ROS_INFO("fiv_lockstep_player: done, %zu of %zu frames played, %zu ack timeouts%s", played, frames_.size(),
             timeouts, decode_errors_ ? (", " + std::to_string(decode_errors_) + " undecodable images").c_str() : "");
    bag_.close();
    return 0;
  }

 private:
  bool index() {
    rosbag::View view(bag_);
    std::set<std::string> ignored;
    for (const rosbag::MessageInstance& m : view) {
      const std::string& type = m.getDataType();
      ros::Time stamp;
      if (m.getTopic() == "/tf_static" && type == "tf2_msgs/TFMessage") {
        auto tf = m.instantiate<tf2_msgs::TFMessage>();
        for (const auto& t : tf->transforms) {
          bool replaced = false;
          for (auto& have : tf_static_.transforms)
            if (have.child_frame_id == t.child_frame_id) have = t, replaced = true;
          if (!replaced) tf_static_.transforms.push_back(t);
        }
        continue;
      } else if (type == "sensor_msgs/Image") {
        stamp = m.instantiate<sensor_msgs::Image>()->header.stamp;
      } else if (type == "sensor_msgs/CompressedImage") {
        stamp = m.instantiate<sensor_msgs::CompressedImage>()->header.stamp;
      } else if (type == "sensor_msgs/CameraInfo") {
        stamp = m.instantiate<sensor_msgs::CameraInfo>()->header.stamp;
      } else {
        ignored.insert(m.getTopic() + " (" + type + ")");
        continue;
      }
      if (stamp.isZero()) stamp = m.getTime();
      frames_[stamp].push_back(m);
      if (type != "sensor_msgs/CameraInfo") image_topics_.insert(outputTopic(m));
      else info_topics_.insert(m.getTopic());
    }
    for (const auto& t : ignored) ROS_INFO("fiv_lockstep_player: not playing %s", t.c_str());
    for (const auto& t : image_topics_) {
      const std::string info = t.substr(0, t.rfind('/') + 1) + "camera_info";
      if (!info_topics_.count(info))
        ROS_WARN("fiv_lockstep_player: %s has no %s in the bag: image_proc/rectify will publish nothing for it",
                 t.c_str(), info.c_str());
    }
    if (frames_.empty()) {
      ROS_FATAL("fiv_lockstep_player: bag '%s' holds no sensor_msgs/Image, CompressedImage or CameraInfo",
                p_.bag.c_str());
      return false;
    }
    return true;
  }

  static std::string outputTopic(const rosbag::MessageInstance& m) {
    const std::string& t = m.getTopic();
    const std::string suffix = "/compressed";
    if (m.getDataType() == "sensor_msgs/CompressedImage" && t.size() > suffix.size() &&
        t.compare(t.size() - suffix.size(), suffix.size(), suffix) == 0)
      return t.substr(0, t.size() - suffix.size());
    return t;
  }

  void publishClock(const ros::Time& t) {
    rosgraph_msgs::Clock c;
    c.clock = t;
    clock_pub_.publish(c);
  }

  ros::Publisher& publisherFor(const std::string& topic, bool info) {
    auto it = pubs_.find(topic);
    if (it != pubs_.end()) return it->second;
    ros::Publisher pub = info ? nh_.advertise<sensor_msgs::CameraInfo>(topic, 10)
                              : nh_.advertise<sensor_msgs::Image>(topic, 10);
    return pubs_.emplace(topic, pub).first->second;
  }

  void publishMessage(const rosbag::MessageInstance& m) {
    const std::string& type = m.getDataType();
    if (type == "sensor_msgs/CameraInfo") {
      publisherFor(m.getTopic(), true).publish(m.instantiate<sensor_msgs::CameraInfo>());
    } else if (type == "sensor_msgs/Image") {
      publisherFor(m.getTopic(), false).publish(m.instantiate<sensor_msgs::Image>());
    } else {
      auto in = m.instantiate<sensor_msgs::CompressedImage>();
      auto out = boost::make_shared<sensor_msgs::Image>();
      std::string error;
      if (!decompress(*in, out.get(), &error)) {
        ++decode_errors_;
        ROS_ERROR_THROTTLE(5.0, "fiv_lockstep_player: %s at %.6f: %s; frame published without it", m.getTopic().c_str(),
                           in->header.stamp.toSec(), error.c_str());
        return;
      }
      publisherFor(outputTopic(m), false).publish(out);
    }
  }

  void waitForSubscribers() {
    std::vector<std::string> topics;
    std::istringstream ss(p_.start_topics);
    for (std::string t; ss >> t;) topics.push_back(t);
    if (topics.empty()) topics.assign(image_topics_.begin(), image_topics_.end());
    // An image's camera_info (sibling topic, as image_transport::CameraSubscriber expects) must
    // be connected too, or the first pair cannot be synchronized downstream.
    std::vector<std::pair<std::string, bool>> wait_for;
    for (const auto& t : topics) {
      if (!image_topics_.count(t)) ROS_WARN("fiv_lockstep_player: start topic %s is not in the bag", t.c_str());
      wait_for.emplace_back(t, false);
      const std::string info = t.substr(0, t.rfind('/') + 1) + "camera_info";
      if (info_topics_.count(info)) wait_for.emplace_back(info, true);
    }
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(p_.subscriber_timeout);
    std::string missing;
    while (ros::ok()) {
      missing.clear();
      for (const auto& t : wait_for)
        if (publisherFor(t.first, t.second).getNumSubscribers() == 0) missing += " " + t.first;
      if (!p_.wait_topic.empty() && ack_sub_.getNumPublishers() == 0) missing += " (no publisher on " + p_.wait_topic + ")";
      if (missing.empty() || ros::WallTime::now() > deadline) break;
      ros::spinOnce();
      ros::WallDuration(0.02).sleep();
    }
    if (!missing.empty())
      ROS_WARN("fiv_lockstep_player: starting after %.1f s without subscribers on:%s", p_.subscriber_timeout,
               missing.c_str());
    const ros::WallTime settle = ros::WallTime::now() + ros::WallDuration(p_.start_delay);
    while (ros::ok() && ros::WallTime::now() < settle) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
  }

  bool waitForAck(const ros::Time& stamp) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(p_.timeout);
    while (ros::ok()) {
      ros::spinOnce();
      if (!latest_ack_.isZero() && latest_ack_ >= stamp) return true;
      if (ros::WallTime::now() > deadline) return false;
      ros::WallDuration(0.001).sleep();
    }
    return false;
  }

  void onAck(const topic_tools::ShapeShifter::ConstPtr& msg) {
    ros::Time stamp;
    std::string error;
    if (!stampFromShapeShifter(*msg, &stamp, &error)) {
      ROS_ERROR_THROTTLE(5.0, "fiv_lockstep_player: cannot read a stamp from %s: %s", p_.wait_topic.c_str(),
                         error.c_str());
      return;
    }
    if (stamp > latest_ack_) latest_ack_ = stamp;
  }

  ros::NodeHandle& nh_;
  PlayerParams p_;
  rosbag::Bag bag_;
  std::map<ros::Time, std::vector<rosbag::MessageInstance>> frames_;
  std::set<std::string> image_topics_, info_topics_;
  tf2_msgs::TFMessage tf_static_;
  std::map<std::string, ros::Publisher> pubs_;
  ros::Publisher clock_pub_, tf_pub_;
  ros::Subscriber ack_sub_;
  ros::Time latest_ack_;
  size_t decode_errors_ = 0;
  StageReporter reporter_;
};

}  // namespace fiv

int main(int argc, char** argv) {
  ros::init(argc, argv, "fiv_lockstep_player");
  ros::NodeHandle nh, pnh("~");
  const fiv::PlayerParams params = fiv::loadPlayerParams(pnh);
  const std::string invalid = params.validate();
  if (!invalid.empty()) {
    ROS_FATAL("fiv_lockstep_player: %s", invalid.c_str());
    return 1;
  }
  fiv::LockstepPlayer player(nh, params);
  const int rc = player.run();
  ros::shutdown();
  return rc;
}
