#include "fiv_ros/camera_info_cache.h"

#include "fiv_ros/camera_conversions.h"

namespace fiv {

void CameraInfoCache::subscribe(ros::NodeHandle& nh, std::function<void(double)> on_left_stamp) {
  on_stamp_ = std::move(on_left_stamp);
  sub_l_ = nh.subscribe("stereo/left/camera_info", 100, &CameraInfoCache::left, this);
  sub_r_ = nh.subscribe("stereo/right/camera_info", 100, &CameraInfoCache::right, this);
}

bool CameraInfoCache::get(StereoCamera* camera, std::string* error) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!l_ || !r_) {
    *error = std::string("no camera_info yet on ") + (!l_ ? sub_l_.getTopic() : sub_r_.getTopic());
    return false;
  }
  if (dirty_) {
    ok_ = cameraInfoToStereoCamera(*l_, *r_, &camera_, &why_);
    dirty_ = false;
  }
  if (!ok_) {
    *error = "unusable camera_info: " + why_;
    return false;
  }
  *camera = camera_;
  return true;
}

void CameraInfoCache::left(const sensor_msgs::CameraInfoConstPtr& m) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    l_ = m;
    dirty_ = true;
  }
  if (on_stamp_) on_stamp_(m->header.stamp.toSec());
}

void CameraInfoCache::right(const sensor_msgs::CameraInfoConstPtr& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  r_ = m;
  dirty_ = true;
}

}  // namespace fiv
