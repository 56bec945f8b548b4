#include "bag_frames.h"

#include "fiv_ros/camera_conversions.h"

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>
#include <vector>

namespace fiv {
namespace batch {

namespace {

namespace enc = sensor_msgs::image_encodings;

const std::string kLeft = "/stereo/left/image_raw", kRight = "/stereo/right/image_raw";
const std::string kLeftInfo = "/stereo/left/camera_info", kRightInfo = "/stereo/right/camera_info";

// rgb8 copy of an image message, rectified like image_proc/rectify (initUndistortRectifyMap with
// K, D, R, P; linear interpolation) when camera_info has distortion or a rotation.
struct Rectifier {
  bool needed = false;
  cv::Mat map1, map2;
  void init(const sensor_msgs::CameraInfo& info) {
    bool distorted = false;
    for (double d : info.D) distorted |= std::abs(d) > 1e-12;
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    bool rotated = false;
    for (int i = 0; i < 9; ++i) rotated |= std::abs(info.R[i] - I[i]) > 1e-9;
    needed = distorted || rotated;
    if (!needed) return;
    cv::Matx33d K(info.K.data()), R(info.R.data());
    cv::Matx34d P(info.P.data());
    cv::initUndistortRectifyMap(K, cv::Mat(info.D, true), R, cv::Mat(P).colRange(0, 3),
                                cv::Size(info.width, info.height), CV_32FC1, map1, map2);
  }
  cv::Mat apply(const cv::Mat& img) const {
    if (!needed) return img;
    cv::Mat out;
    cv::remap(img, out, map1, map2, cv::INTER_LINEAR);
    return out;
  }
};

cv::Mat toRgb(const sensor_msgs::ImageConstPtr& msg, std::string* error) {
  const std::string& e = msg->encoding;
  // mono8 (a monochrome stereo camera) becomes grey rgb8, as in the nodelets.
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8 && e != enc::MONO8) {
    *error = "encoding '" + e + "' (need rgb8, bgr8, rgba8, bgra8 or mono8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvCopy(msg, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& ex) {
    *error = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

struct Pair {
  sensor_msgs::ImageConstPtr left, right;
  bool complete() const { return left && right; }
};

}  // namespace

struct BagFrames::Impl {
  rosbag::Bag bag;
  sensor_msgs::CameraInfoConstPtr info_l, info_r;
  StereoCamera camera;
  bool have_camera = false;
  Rectifier rect_l, rect_r;

  pipeline::PipelineFrame convert(double stamp, const Pair& p) {
    pipeline::PipelineFrame f;
    f.stamp = stamp;
    f.camera = camera;
    std::string why;
    cv::Mat l = toRgb(p.left, &why), r;
    if (!l.empty()) r = toRgb(p.right, &why);
    if (why.empty() && !have_camera) why = "no usable camera_info pair";
    if (why.empty() && (l.size() != r.size() || l.cols != camera.width || l.rows != camera.height))
      why = "image sizes differ (left/right/camera_info)";
    if (why.empty()) {
      f.left = rect_l.apply(l);
      f.right = rect_r.apply(r);
    } else {
      f.error = why;
      f.left = l;  // the video still gets the frame (unchanged)
      if (f.left.empty()) {
        try {
          f.left = cv_bridge::toCvCopy(p.left, enc::RGB8)->image;
        } catch (const std::exception&) {
        }
      }
    }
    return f;
  }
};

BagFrames::BagFrames() = default;
BagFrames::~BagFrames() = default;

bool BagFrames::open(const std::string& path, std::string* error) {
  impl_ = std::make_unique<Impl>();
  try {
    impl_->bag.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    *error = "cannot open " + path + ": " + e.what();
    return false;
  }
  return true;
}

int BagFrames::pairs() const {
  return static_cast<int>(rosbag::View(impl_->bag, rosbag::TopicQuery(std::vector<std::string>{kLeft})).size());
}

bool BagFrames::worldFromCamera(const std::string& world_frame, Eigen::Isometry3d* T, std::string* why) const {
  tf2::BufferCore buffer;
  for (const rosbag::MessageInstance& m :
       rosbag::View(impl_->bag, rosbag::TopicQuery(std::vector<std::string>{"/tf_static"}))) {
    auto tfm = m.instantiate<tf2_msgs::TFMessage>();
    if (!tfm) continue;
    for (const auto& t : tfm->transforms) buffer.setTransform(t, "bag", true);
  }
  T->setIdentity();
  try {
    *T = tf2::transformToEigen(buffer.lookupTransform(world_frame, "stereo_left_optical", ros::Time(0)));
  } catch (const tf2::TransformException& e) {
    *why = e.what();
    return false;
  }
  return true;
}

void BagFrames::read(int max_frames, const std::function<void(pipeline::PipelineFrame&&)>& frame,
                     const std::function<void(const std::string&, const std::string&)>& problem) {
  Impl& I = *impl_;
  std::map<ros::Time, Pair> pending;
  int done = 0;
  auto emit = [&](const ros::Time& t, const Pair& p) {
    frame(I.convert(t.toSec(), p));
    ++done;
  };
  const auto full = [&] { return max_frames > 0 && done >= max_frames; };
  for (const rosbag::MessageInstance& m :
       rosbag::View(I.bag, rosbag::TopicQuery(std::vector<std::string>{kLeft, kRight, kLeftInfo, kRightInfo}))) {
    if (full()) break;
    const std::string& topic = m.getTopic();
    if (topic == kLeftInfo || topic == kRightInfo) {
      auto info = m.instantiate<sensor_msgs::CameraInfo>();
      if (!info) continue;
      const bool left = topic == kLeftInfo;
      const auto& old = left ? I.info_l : I.info_r;
      const bool changed = !old || old->K != info->K || old->D != info->D || old->P != info->P;
      (left ? I.info_l : I.info_r) = info;
      if (changed && I.info_l && I.info_r) {
        std::string why;
        I.have_camera = cameraInfoToStereoCamera(*I.info_l, *I.info_r, &I.camera, &why);
        if (!I.have_camera) problem("camera", "unusable camera_info: " + why);
        I.rect_l.init(*I.info_l);
        I.rect_r.init(*I.info_r);
      }
      continue;
    }
    auto img = m.instantiate<sensor_msgs::Image>();
    if (!img) continue;
    Pair& p = pending[img->header.stamp];
    (topic == kLeft ? p.left : p.right) = img;
    // Pairs leave in stamp order once complete; an earlier image whose partner never came is
    // dropped when a later pair completes (as the exact-time synchroniser does). A complete pair
    // waits for the first camera_info pair, but not forever (then it goes with the reason).
    while (!pending.empty() && !full()) {
      auto it = pending.begin();
      if (it->second.complete()) {
        if (!I.have_camera && !(I.info_l && I.info_r) && pending.size() <= 30) break;
        emit(it->first, it->second);
        pending.erase(it);
        continue;
      }
      bool later_complete = false;
      for (auto j = std::next(it); j != pending.end(); ++j) later_complete |= j->second.complete();
      if (!later_complete) break;
      problem("unpaired", "image at " + std::to_string(it->first.toSec()) + " has no partner with the same stamp");
      pending.erase(it);
    }
  }
  // End of the bag: complete pairs still waiting go (with the reason when there is no
  // camera_info); images without a partner are reported.
  for (auto& kv : pending) {
    if (full()) break;
    if (kv.second.complete()) emit(kv.first, kv.second);
    else problem("unpaired", "image at " + std::to_string(kv.first.toSec()) + " has no partner with the same stamp");
  }
}

}  // namespace batch
}  // namespace fiv
