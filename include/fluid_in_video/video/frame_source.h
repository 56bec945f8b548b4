// Frames of one camera from a video file (anything cv::VideoCapture decodes) or a folder of
// images (png, jpg, jpeg, bmp, tif, tiff, ppm, pgm; sorted by file name), ROS-free.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace video {

class FrameSource {
 public:
  // Opens path and counts its frames (a video is decoded once to count, since container frame
  // counts are unreliable). False, with the reason in *error, when the path does not exist,
  // cannot be decoded, holds no frame, or its images differ in size.
  bool open(const std::string& path, std::string* error);

  int count() const { return count_; }
  cv::Size size() const { return size_; }
  double fps() const { return fps_; }  // container frame rate; 0 for a folder or when unknown
  bool isVideo() const { return is_video_; }
  const std::string& path() const { return path_; }

  // Next frame as CV_8UC3 in RGB order. False at the end or on a decode error / size change
  // (reason in *error; empty error means the end was reached).
  bool next(cv::Mat* rgb, std::string* error);

 private:
  std::string path_;
  bool is_video_ = false;
  std::vector<std::string> files_;
  cv::VideoCapture capture_;
  int count_ = 0;
  int index_ = 0;
  cv::Size size_;
  double fps_ = 0.0;
};

// Converts a decoded OpenCV image (1, 3 or 4 channels, BGR order, 8 or 16 bit) to CV_8UC3 RGB.
// False for an empty image or an unsupported type.
bool toRgb8(const cv::Mat& bgr_like, cv::Mat* rgb);

}  // namespace video
}  // namespace fiv
