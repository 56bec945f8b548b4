#include "fluid_in_video/eval_pipeline/disparity_scores.h"

#include <cmath>

namespace fiv {
namespace eval_pipeline {

DisparityScore scoreForegroundDisparity(const cv::Mat1f& disparity, const cv::Mat1f& truth, const cv::Mat& truth_mask,
                                        double threshold) {
  CV_Assert(truth_mask.type() == CV_8UC1 && disparity.size() == truth.size() && truth.size() == truth_mask.size());
  DisparityScore s;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      const float t = truth(y, x);
      if (!truth_mask.at<unsigned char>(y, x) || !std::isfinite(t)) continue;
      ++s.truth_pixels;
      const float d = disparity(y, x);
      if (!std::isfinite(d)) continue;
      ++s.covered;
      if (std::abs(d - t) > threshold) ++s.bad;
    }
  return s;
}

DisparityScore& operator+=(DisparityScore& a, const DisparityScore& b) {
  a.truth_pixels += b.truth_pixels;
  a.covered += b.covered;
  a.bad += b.bad;
  return a;
}

}  // namespace eval_pipeline
}  // namespace fiv
