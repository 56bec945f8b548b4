// Exact small cases for the graph-cut stereo core.
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <limits>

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

namespace {

TEST(GraphCutStereoInput, BadInputGivesReasonNotCrash) {
  const cv::Mat a = texture(64, 48, 1);
  GraphCutStereoParams p;
  p.max_disparity = 8;
  auto r = computeDisparity(a, texture(60, 48, 2), cv::Mat(), p);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("size"), std::string::npos);
  cv::Mat grey;
  cv::cvtColor(a, grey, cv::COLOR_BGR2GRAY);
  r = computeDisparity(a, grey, cv::Mat(), p);
  EXPECT_FALSE(r.ok);
  r = computeDisparity(a, a, cv::Mat1b(10, 10, 255), p);
  EXPECT_FALSE(r.ok);
  cv::Mat f;
  a.convertTo(f, CV_32FC3);
  r = computeDisparity(f, f, cv::Mat(), p);
  EXPECT_FALSE(r.ok);
  GraphCutStereoParams bad = p;
  bad.max_disparity = -3;
  r = computeDisparity(a, a, cv::Mat(), bad);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("max_disparity"), std::string::npos);
}

TEST(GraphCutStereoInput, EmptyMaskGivesAllInvalid) {
  const cv::Mat a = texture(64, 48, 1);
  GraphCutStereoParams p;
  p.max_disparity = 8;
  const auto r = computeDisparity(a, shiftLeft(a, 3), cv::Mat1b(a.size(), 0), p);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.active_pixels, 0);
  EXPECT_EQ(cv::countNonZero(r.disparity == r.disparity), 0);  // NaN != NaN everywhere
}

TEST(GraphCutStereoInput, AllForegroundMaskEqualsWholeImage) {
  const cv::Mat a = texture(64, 48, 1);
  const cv::Mat b = shiftLeft(a, 4);
  GraphCutStereoParams p;
  p.max_disparity = 10;
  const auto whole = computeDisparity(a, b, cv::Mat(), p);
  const auto full = computeDisparity(a, b, cv::Mat1b(a.size(), 255), p);
  ASSERT_TRUE(whole.ok && full.ok);
  EXPECT_EQ(full.active_pixels, 64 * 48);
  EXPECT_EQ(cv::norm(whole.raw_disparity, full.raw_disparity, cv::NORM_INF), 0.0);
}

TEST(GraphCutStereo, LowerBoundIsRespected) {
  // A plane at 3 px, but the per-pixel lower bound says >= 6 on the right half: no label there
  // may fall below it, and the left half still finds 3.
  const cv::Mat a = texture(96, 48, 5);
  const cv::Mat b = shiftLeft(a, 3);
  cv::Mat1f lower(a.size(), std::numeric_limits<float>::quiet_NaN());
  lower.colRange(48, 96).setTo(6.f);
  GraphCutStereoParams p;
  p.max_disparity = 12;
  const auto r = computeDisparity(a, b, cv::Mat(), p, lower);
  ASSERT_TRUE(r.ok);
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 48; x < 96; ++x) ASSERT_GE(r.raw_disparity(y, x), 6.f);
  }
  EXPECT_GT(fractionExact(r.raw_disparity.colRange(0, 40), 3.f, 8), 0.95);
}

TEST(DiscontinuityFilter, NeverMixesThreeLevelsApart) {
  cv::Mat1f d(20, 20, 5.f);
  d.colRange(10, 20).setTo(8.f);                          // a step of 3 levels: never mixed
  fiv::stereo::discontinuityPreservingFilter(&d, 10, 3.0);
  for (int y = 0; y < 20; ++y) {
    EXPECT_FLOAT_EQ(d(y, 9), 5.f);
    EXPECT_FLOAT_EQ(d(y, 10), 8.f);
  }
  // A 1-level bump is smoothed away, a 2-level step is blended (both below 3 levels).
  d(3, 3) = 6.f;
  d.colRange(15, 20).setTo(10.f);
  fiv::stereo::discontinuityPreservingFilter(&d, 10, 3.0);
  EXPECT_GT(d(10, 14), 8.2f);
  EXPECT_LT(std::abs(d(3, 3) - 5.f), 0.1f);
  cv::Mat1f s(5, 5, 5.f);
  s(2, 2) = std::numeric_limits<float>::quiet_NaN();      // NaN stays NaN, neighbours unaffected
  fiv::stereo::discontinuityPreservingFilter(&s, 3, 3.0);
  EXPECT_TRUE(std::isnan(s(2, 2)));
  EXPECT_FLOAT_EQ(s(1, 1), 5.f);
}

}  // namespace

namespace {

TEST(GraphCutStereo, ParallelStripsReachTheSameSolution) {
  // Two strips (threads = 2) on a 96 x 96 plane at 5 px: the seam rows are re-optimised, so
  // the plane is found everywhere and the energy is that of the sequential solve within 1 %.
  const cv::Mat a = texture(96, 96, 7);
  const cv::Mat b = shiftLeft(a, 5);
  GraphCutStereoParams p;
  p.max_disparity = 12;
  const auto seq = computeDisparity(a, b, cv::Mat(), p);
  p.threads = 2;
  const auto par = computeDisparity(a, b, cv::Mat(), p);
  ASSERT_TRUE(seq.ok && par.ok);
  EXPECT_GT(fractionExact(par.raw_disparity, 5.f, 12), 0.995);
  EXPECT_LT(par.energy_final, par.energy_initial);
  EXPECT_NEAR(static_cast<double>(par.energy_final), static_cast<double>(seq.energy_final), 0.01 * seq.energy_final);
  p.threads = -1;
  EXPECT_FALSE(computeDisparity(a, b, cv::Mat(), p).ok);
}

}  // namespace

namespace {

// Two planes (6 and 22 px) with sensor noise: the winner-take-all labels are noisy, so the
// moves do change them, at every level of the coarse-to-fine pyramid.
TEST(GraphCutStereo, TrackedEnergyIsTheRecomputedOneAndTracingChangesNothing) {
  const cv::Mat left = texture(128, 96, 11);
  cv::Mat right = left.clone();
  for (int y = 0; y < left.rows; ++y)
    for (int x = 0; x < left.cols; ++x)
      right.at<cv::Vec3b>(y, x) = left.at<cv::Vec3b>(y, std::min(x + (x < 64 ? 6 : 22), left.cols - 1));
  cv::Mat noise(right.size(), CV_16SC3);
  cv::RNG(12).fill(noise, cv::RNG::NORMAL, 0, 12);
  cv::Mat noisy;
  right.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(right, CV_8UC3);
  GraphCutStereoParams p;
  p.max_disparity = 31;
  for (int threads : {1, 2}) {
    p.threads = threads;
    const auto plain = computeDisparity(left, right, cv::Mat(), p);
    fiv::stereo::GraphCutTrace trace;
    const auto traced = computeDisparity(left, right, cv::Mat(), p, cv::Mat(), &trace);
    ASSERT_TRUE(plain.ok && traced.ok);
    EXPECT_LT(traced.energy_final, traced.energy_initial) << threads << " threads";
    ASSERT_GE(trace.levels.size(), 2u) << "coarse-to-fine: a coarser level first";
    EXPECT_EQ(trace.levels.back().depth, 0);
    EXPECT_EQ(trace.levels.back().energy_tracked, traced.energy_final);
    for (const auto& level : trace.levels) {
      EXPECT_EQ(level.energy_tracked, level.energy_recomputed) << "level " << level.depth << ", " << threads << " threads";
      EXPECT_GT(level.pixels, 0);
      EXPECT_FALSE(level.cycles.empty());
      long long lowered = 0;
      for (const auto& c : level.cycles) {
        EXPECT_LE(c.energy_change, 0);
        lowered -= c.energy_change;
      }
      EXPECT_GT(lowered, 0) << "level " << level.depth << ": no move changed the labels";
    }
    // The same disparities bit for bit (NaN included).
    for (const auto& pair : {std::make_pair(plain.disparity, traced.disparity),
                             std::make_pair(plain.raw_disparity, traced.raw_disparity)}) {
      ASSERT_TRUE(pair.first.isContinuous() && pair.second.isContinuous());
      EXPECT_EQ(std::memcmp(pair.first.data, pair.second.data, pair.first.total() * sizeof(float)), 0);
    }
    EXPECT_EQ(plain.energy_final, traced.energy_final);
  }
}

}  // namespace
