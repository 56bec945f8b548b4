#include "fluid_in_video/video/frame_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace fiv {
namespace video {

namespace fs = std::filesystem;

namespace {

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const char* kExt[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"};
  for (const char* e : kExt)
    if (ext == e) return true;
  return false;
}

}  // namespace

bool toRgb8(const cv::Mat& in, cv::Mat* rgb) {
  if (in.empty()) return false;
  cv::Mat img8;
  if (in.depth() == CV_8U) {
    img8 = in;
  } else if (in.depth() == CV_16U) {
    in.convertTo(img8, CV_8U, 1.0 / 257.0);
  } else {
    return false;
  }
  switch (img8.channels()) {
    case 1: cv::cvtColor(img8, *rgb, cv::COLOR_GRAY2RGB); return true;
    case 3: cv::cvtColor(img8, *rgb, cv::COLOR_BGR2RGB); return true;
    case 4: cv::cvtColor(img8, *rgb, cv::COLOR_BGRA2RGB); return true;
    default: return false;
  }
}

bool FrameSource::open(const std::string& path, std::string* error) {
  path_ = path;
  files_.clear();
  count_ = index_ = 0;
  fps_ = 0.0;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    *error = "no such file or folder: " + path;
    return false;
  }
  if (fs::is_directory(path, ec)) {
    is_video_ = false;
    for (const auto& entry : fs::directory_iterator(path, ec))
      if (entry.is_regular_file() && isImageFile(entry.path())) files_.push_back(entry.path().string());
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) {
      *error = "folder holds no image (png/jpg/bmp/tif/ppm/pgm): " + path;
      return false;
    }
    const cv::Mat first = cv::imread(files_.front(), cv::IMREAD_UNCHANGED);
    if (first.empty()) {
      *error = "cannot decode image " + files_.front();
      return false;
    }
    size_ = first.size();
    count_ = static_cast<int>(files_.size());
    return true;
  }
  is_video_ = true;
  cv::VideoCapture counter(path);
  if (!counter.isOpened()) {
    *error = "cannot open video (not a video file, or no decoder): " + path;
    return false;
  }
  fps_ = counter.get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0.0 && fps_ < 1000.0)) fps_ = 0.0;
  cv::Mat frame;
  while (counter.read(frame)) {
    if (count_ == 0) size_ = frame.size();
    ++count_;
  }
  if (count_ == 0) {
    *error = "video holds no decodable frame: " + path;
    return false;
  }
  capture_.open(path);
  if (!capture_.isOpened()) {
    *error = "cannot reopen video " + path;
    return false;
  }
  return true;
}

bool FrameSource::next(cv::Mat* rgb, std::string* error) {
  error->clear();
  if (index_ >= count_) return false;
  cv::Mat raw;
  std::string name;
  if (is_video_) {
    if (!capture_.read(raw)) {
      *error = "video " + path_ + " ended early at frame " + std::to_string(index_);
      return false;
    }
    name = path_ + " frame " + std::to_string(index_);
  } else {
    name = files_[index_];
    raw = cv::imread(name, cv::IMREAD_UNCHANGED);
    if (raw.empty()) {
      *error = "cannot decode image " + name;
      return false;
    }
  }
  if (raw.size() != size_) {
    *error = name + " is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + ", the first frame is " +
             std::to_string(size_.width) + "x" + std::to_string(size_.height);
    return false;
  }
  if (!toRgb8(raw, rgb)) {
    *error = name + ": unsupported pixel type (need 8/16-bit, 1/3/4 channels)";
    return false;
  }
  ++index_;
  return true;
}

}  // namespace video
}  // namespace fiv
