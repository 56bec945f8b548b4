// The latest camera_info pair of a rectified stereo camera, converted once per change
// (camera_conversions.h). The left stamps go to a callback (the background period's estimate).
#pragma once

#include "fluid_in_video/common/stereo_camera.h"

#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>

#include <functional>
#include <mutex>
#include <string>

namespace fiv {

class CameraInfoCache {
 public:
  // Subscribes stereo/{left,right}/camera_info (relative to nh).
  void subscribe(ros::NodeHandle& nh, std::function<void(double)> on_left_stamp = nullptr);
  // False with the reason when no usable pair has arrived.
  bool get(StereoCamera* camera, std::string* error);

 private:
  void left(const sensor_msgs::CameraInfoConstPtr& m);
  void right(const sensor_msgs::CameraInfoConstPtr& m);
  std::mutex mutex_;
  ros::Subscriber sub_l_, sub_r_;
  sensor_msgs::CameraInfoConstPtr l_, r_;
  std::function<void(double)> on_stamp_;
  StereoCamera camera_;
  bool dirty_ = false, ok_ = false;
  std::string why_;
};

}  // namespace fiv
