// The published disparity inside the true foreground: how much of it is covered, and how much
// of what is covered is off by more than a threshold (Middlebury's bad-N, here over the object).
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>

namespace fiv {
namespace eval_pipeline {

struct DisparityScore {
  std::size_t truth_pixels = 0;  // pixels of the true mask with a finite true disparity
  std::size_t covered = 0;       // of those, pixels with a finite estimate
  std::size_t bad = 0;           // of the covered, |estimate - truth| > threshold
  double coverage() const { return truth_pixels ? double(covered) / truth_pixels : 0.0; }
  double badFraction() const { return covered ? double(bad) / covered : 0.0; }
};

// disparity, truth: CV_32FC1 of one size (pixels; NaN / inf = none); truth_mask: CV_8UC1,
// nonzero = foreground. Sums of two scores are the pooled score (operator+=).
DisparityScore scoreForegroundDisparity(const cv::Mat1f& disparity, const cv::Mat1f& truth, const cv::Mat& truth_mask,
                                        double threshold = 1.0);
DisparityScore& operator+=(DisparityScore& a, const DisparityScore& b);

}  // namespace eval_pipeline
}  // namespace fiv
