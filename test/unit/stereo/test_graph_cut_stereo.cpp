// Exact small cases for the graph-cut stereo core.
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace {

using fiv::stereo::computeDisparity;
using fiv::stereo::DataTerm;
using fiv::stereo::GraphCutStereoParams;

// Random texture (deterministic), smoothed a little so that it is band limited.
cv::Mat texture(int w, int h, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_8UC3);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

// Right view of a fronto-parallel plane at integer disparity d: right(x) = left(x + d).
cv::Mat shiftLeft(const cv::Mat& src, int d) {
  cv::Mat out = src.clone();
  for (int y = 0; y < src.rows; ++y)
    for (int x = 0; x < src.cols; ++x) out.at<cv::Vec3b>(y, x) = src.at<cv::Vec3b>(y, std::min(x + d, src.cols - 1));
  return out;
}

double fractionExact(const cv::Mat1f& d, float value, int margin_left) {
  int n = 0, ok = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = margin_left; x < d.cols; ++x) {
      ++n;
      if (std::isfinite(d(y, x)) && std::abs(d(y, x) - value) < 0.5f) ++ok;
    }
  return static_cast<double>(ok) / n;
}

class PlaneTest : public ::testing::TestWithParam<DataTerm> {};

TEST_P(PlaneTest, FrontoParallelPlaneGivesItsDisparity) {
  const cv::Mat left = texture(96, 64, 3);
  const cv::Mat right = shiftLeft(left, 7);
  GraphCutStereoParams p;
  p.data_term = GetParam();
  p.min_disparity = 0;
  p.max_disparity = 15;
  const auto r = computeDisparity(left, right, cv::Mat(), p);
  ASSERT_TRUE(r.ok) << r.error;
  // Every pixel whose match is in view: exactly 7 after the graph cut, within 0.25 after the
  // sub-pixel fit and filter (the true value is 7 exactly).
  EXPECT_GT(fractionExact(r.raw_disparity, 7.f, 16), 0.995);
  int far = 0;
  for (int y = 0; y < r.disparity.rows; ++y)
    for (int x = 16; x < r.disparity.cols - 2; ++x) far += std::abs(r.disparity(y, x) - 7.f) > 0.25f;
  EXPECT_LT(far, 10);
  EXPECT_LE(r.energy_final, r.energy_initial);
}

INSTANTIATE_TEST_SUITE_P(DataTerms, PlaneTest,
                         ::testing::Values(DataTerm::kBirchfieldTomasi, DataTerm::kCensus, DataTerm::kBTCensus));

}  // namespace
