// sensor_msgs/Image <-> the stages' cv::Mat inputs, with the reason when a message cannot be
// used (the checks every nodelet made on its own before).
#pragma once

#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>

#include <string>

namespace fiv {

// CV_8UC3 RGB of an rgb8 / bgr8 / rgba8 / bgra8 / mono8 image (shares the message's buffer when it is
// rgb8: copy it to keep it past the message); empty with *why otherwise.
cv::Mat imageToRgb(const sensor_msgs::ImageConstPtr& msg, std::string* why);
// CV_8UC1 of a mono8 / 8UC1 mask (shared); empty with *why otherwise.
cv::Mat imageToMask(const sensor_msgs::ImageConstPtr& msg, std::string* why);
// CV_32FC1 of a 32FC1 image (shared); empty with *why otherwise.
cv::Mat imageToFloat(const sensor_msgs::ImageConstPtr& msg, std::string* why);

}  // namespace fiv
