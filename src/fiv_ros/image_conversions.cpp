#include "fiv_ros/image_conversions.h"

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>

namespace fiv {

namespace enc = sensor_msgs::image_encodings;

cv::Mat imageToRgb(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
  const std::string& e = msg->encoding;
  // mono8 (a monochrome stereo camera) becomes grey rgb8.
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8 && e != enc::MONO8) {
    *why = "encoding '" + e + "' (need rgb8, bgr8, rgba8, bgra8 or mono8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& ex) {
    *why = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

cv::Mat imageToMask(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
  if (msg->encoding != enc::MONO8 && msg->encoding != enc::TYPE_8UC1) {
    *why = "mask encoding '" + msg->encoding + "' (need mono8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg)->image;
  } catch (const cv_bridge::Exception& ex) {
    *why = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

cv::Mat imageToFloat(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
  if (msg->encoding != enc::TYPE_32FC1) {
    *why = "encoding '" + msg->encoding + "' (need 32FC1)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg)->image;
  } catch (const cv_bridge::Exception& ex) {
    *why = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

}  // namespace fiv
