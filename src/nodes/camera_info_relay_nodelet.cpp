// CameraInfoRelay: republishes a camera_info stamped with the frame_id of another one.
// A stereo driver stamps each camera_info with its own optical frame; stock stereo_image_proc
// asserts in image_geometry::StereoCameraModel that left and right frames are equal, which aborts
// the whole process. The geometry is all in K/P, so the right info relayed with the left's frame
// is what that assert wants. Plumbing only, no algorithm.
//   in:  reference (sensor_msgs/CameraInfo, whose frame_id is copied: the left info),
//        in (sensor_msgs/CameraInfo: the right info)
//   out: out (in, with header.frame_id = the reference's, or ~frame_id when set)
// Infos that arrive before the first reference wait for it (at most ~queue_size of them).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>

#include <deque>
#include <mutex>
#include <string>

namespace fiv {

class CameraInfoRelayNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("frame_id", frame_id_, frame_id_);
    pnh.param("queue_size", queue_size_, queue_size_);
    pub_ = nh.advertise<sensor_msgs::CameraInfo>("out", 10);
    if (frame_id_.empty()) sub_ref_ = nh.subscribe("reference", 10, &CameraInfoRelayNodelet::onReference, this);
    sub_in_ = nh.subscribe("in", 10, &CameraInfoRelayNodelet::onInfo, this);
  }

  void onReference(const sensor_msgs::CameraInfoConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (m->header.frame_id == frame_id_) return;
    if (!frame_id_.empty())
      NODELET_WARN("camera_info relay: the reference frame changed from '%s' to '%s'", frame_id_.c_str(),
                   m->header.frame_id.c_str());
    frame_id_ = m->header.frame_id;
    while (!pending_.empty()) {
      publish(*pending_.front());
      pending_.pop_front();
    }
  }

  void onInfo(const sensor_msgs::CameraInfoConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (frame_id_.empty()) {
      pending_.push_back(m);
      if (static_cast<int>(pending_.size()) > queue_size_) pending_.pop_front();
      return;
    }
    publish(*m);
  }

  void publish(const sensor_msgs::CameraInfo& m) {
    sensor_msgs::CameraInfo out = m;
    if (out.header.frame_id != frame_id_ && !told_) {
      NODELET_INFO("camera_info relay: %s in frame '%s' relayed in '%s' (stock stereo_image_proc needs one frame)",
                   sub_in_.getTopic().c_str(), out.header.frame_id.c_str(), frame_id_.c_str());
      told_ = true;
    }
    out.header.frame_id = frame_id_;
    pub_.publish(out);
  }

  std::mutex mutex_;
  std::string frame_id_;
  int queue_size_ = 30;
  bool told_ = false;
  std::deque<sensor_msgs::CameraInfoConstPtr> pending_;
  ros::Subscriber sub_ref_, sub_in_;
  ros::Publisher pub_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CameraInfoRelayNodelet, nodelet::Nodelet)
