// Foreground extraction of a rectified stereo pair (paper §3.1-3.2, ROS-free): one Segmenter
// per camera (separate models: the cameras are not photometrically calibrated), plus the
// background geometry when it is known. With the background disparity of both views
// (setBackgroundDisparity), Background Cut gets per-pixel geometric evidence
// (backgroundGeometryEvidence: does the pair still match at the background's disparity?), so
// that shadows, lighting changes and flicker on the background stay background. Without it
// (before the stereo stage has the background's disparity, a single camera, or mog2) each
// camera is segmented from appearance alone, as by its Segmenter.
//
//   StereoSegmenter seg(params);
//   for each empty pair: seg.addBackgroundPair(left, right);
//   seg.finishBackground();
//   seg.setBackgroundDisparity(stereo_of_the_empty_pair);   // optional, any time after
//   for each pair: StereoSegmentation r = seg.segment(left, right);
//
// Degenerate input: as the Segmenter's (wrong type or size: ok = false with the reason); a
// background disparity of the wrong size or type is refused by setBackgroundDisparity.
#pragma once

#include "fluid_in_video/segmentation/background_geometry.h"
#include "fluid_in_video/segmentation/segmenter.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace fiv {
namespace segmentation {

struct StereoSegmenterParams {
  std::string backend = "background_cut";  // "background_cut" or "mog2" (mog2 never uses geometry)
  BackgroundCutParams background_cut;
  Mog2Params mog2;
  GeometryEvidenceParams geometry;
  bool use_geometry = true;  // false: appearance only even when a background disparity is given
  std::string validate() const;
};

struct StereoSegmentation {
  bool ok = false;
  std::string error;
  cv::Mat1b left_mask, right_mask;          // 255 = foreground
  cv::Mat1f left_evidence, right_evidence;  // geometric evidence used (empty without geometry)
};

class StereoSegmenter {
 public:
  explicit StereoSegmenter(const StereoSegmenterParams& params = StereoSegmenterParams());
  bool addBackgroundPair(const cv::Mat& left, const cv::Mat& right, std::string* error = nullptr);
  bool finishBackground(std::string* error = nullptr);
  bool ready() const;
  // Background disparity of the empty scene, CV_32FC1 pixels (NaN or <= 0 = unknown), of the
  // left view (left pixel x sees right pixel x - d) and of the right view (right pixel x sees
  // left pixel x + d); an empty right one is warped from the left (warpDisparityToRight).
  bool setBackgroundDisparity(const cv::Mat1f& left, const cv::Mat1f& right = cv::Mat1f(), std::string* error = nullptr);
  bool hasGeometry() const { return !bg_left_.empty(); }
  StereoSegmentation segment(const cv::Mat& left, const cv::Mat& right);
  const StereoSegmenterParams& params() const { return params_; }

 private:
  StereoSegmenterParams params_;
  std::unique_ptr<Segmenter> left_, right_;
  cv::Mat1f bg_left_, bg_right_;
};

}  // namespace segmentation
}  // namespace fiv
