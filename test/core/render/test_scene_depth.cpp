// Scene depth for the compositor: disparity -> depth, background/foreground combination.
#include "fluid_in_video/render/scene_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using fiv::render::combineSceneDepth;
using fiv::render::disparityToDepth;

TEST(SceneDepth, DisparityToDepthInvertsFbOverD) {
  cv::Mat1f disp(2, 3);
  disp << 10.f, 20.f, 0.f, -1.f, std::numeric_limits<float>::quiet_NaN(), 40.f;
  const cv::Mat1f z = disparityToDepth(disp, 300.0, 0.12, 0.0, 0.0);
  EXPECT_NEAR(z(0, 0), 300.0 * 0.12 / 10.0, 1e-6);
  EXPECT_NEAR(z(0, 1), 300.0 * 0.12 / 20.0, 1e-6);
  EXPECT_NEAR(z(1, 2), 300.0 * 0.12 / 40.0, 1e-6);
  EXPECT_TRUE(std::isnan(z(0, 2)));  // zero disparity: at infinity, unknown
  EXPECT_TRUE(std::isnan(z(1, 0)));
  EXPECT_TRUE(std::isnan(z(1, 1)));
  // delta_cx shifts the disparity origin as StereoCamera::depthFromDisparity does.
  const cv::Mat1f z2 = disparityToDepth(disp, 300.0, 0.12, 4.0, 0.0);
  EXPECT_NEAR(z2(0, 1), 300.0 * 0.12 / 16.0, 1e-6);
}

TEST(SceneDepth, NearestOfBackgroundAndForeground) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat1f bg(1, 4), fg(1, 4);
  bg << 3.f, 3.f, nan, 3.f;
  fg << nan, 1.5f, 2.f, 4.f;  // a foreground behind the background (4 m) loses
  cv::Mat1f s;
  ASSERT_TRUE(combineSceneDepth(bg, fg, &s, nullptr, 0.0));
  EXPECT_FLOAT_EQ(s(0, 0), 3.f);
  EXPECT_FLOAT_EQ(s(0, 1), 1.5f);
  EXPECT_FLOAT_EQ(s(0, 2), 2.f);
  EXPECT_FLOAT_EQ(s(0, 3), 3.f);
  // The foreground counts its margin nearer (default 2 %): 1.5 m -> 1.47 m; 4 m -> 3.92 m still loses.
  ASSERT_TRUE(combineSceneDepth(bg, fg, &s));
  EXPECT_FLOAT_EQ(s(0, 1), 1.47f);
  EXPECT_FLOAT_EQ(s(0, 2), 1.96f);
  EXPECT_FLOAT_EQ(s(0, 3), 3.f);
  std::string err;
  EXPECT_FALSE(combineSceneDepth(bg, fg, &s, &err, 0.7));
  ASSERT_TRUE(combineSceneDepth(cv::Mat(), fg, &s, nullptr, 0.0));
  EXPECT_FLOAT_EQ(s(0, 3), 4.f);
  EXPECT_TRUE(std::isnan(s(0, 0)));
  ASSERT_TRUE(combineSceneDepth(cv::Mat(), cv::Mat(), &s));
  EXPECT_TRUE(s.empty());
}

TEST(SceneDepth, RejectsMismatchedInputs) {
  std::string err;
  cv::Mat1f s;
  EXPECT_FALSE(combineSceneDepth(cv::Mat1f(4, 4, 1.f), cv::Mat1f(3, 4, 1.f), &s, &err));
  EXPECT_NE(err.find("4x4"), std::string::npos) << err;
  EXPECT_FALSE(combineSceneDepth(cv::Mat1b(4, 4), cv::Mat(), &s, &err));
  EXPECT_NE(err.find("32FC1"), std::string::npos) << err;
}

}  // namespace
