// The background's planes (planar_depth.h): a floor and a back wall seen by a 320x240 camera with
// stereo-like disparity noise, a ball standing on the floor and a hole of unknown depth.
#include "fluid_in_video/render/planar_depth.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace {

using fiv::render::PlanarDepthParams;
using fiv::render::PlanarDepthReport;
using fiv::render::planarizeDepth;

TEST(PlanarDepth, FloorAndWallTakeTheirPlanesTheBallKeepsItsDepth) {
  const double f = 300, cx = 160, cy = 120, fb = f * 0.12;  // 12 cm baseline
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Camera frame (y down): floor 0.6 m below the camera, wall at z = 4 m, ball r 0.3 on the floor.
  const Eigen::Vector3d ball(0.5, 0.3, 2.6);
  const double r = 0.3;
  cv::Mat1f truth(240, 320), noisy(240, 320);
  cv::Mat1b on_ball(240, 320, std::uint8_t(0));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> noise(-0.25, 0.25);  // px of disparity
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const Eigen::Vector3d d((u - cx) / f, (v - cy) / f, 1.0);
      double z = 4.0;                           // wall
      if (d.y() > 0) z = std::min(z, 0.6 / d.y());  // floor
      const double b = d.dot(ball), c = ball.squaredNorm() - r * r, disc = b * b - d.squaredNorm() * c;
      if (disc >= 0) {
        const double t = (b - std::sqrt(disc)) / d.squaredNorm();
        if (t < z) z = t, on_ball(v, u) = 1;
      }
      truth(v, u) = float(z);
      noisy(v, u) = float(fb / (fb / z + noise(rng)));
    }
  noisy(cv::Rect(20, 20, 10, 10)).setTo(nan);
  PlanarDepthReport rep;
  std::string err;
  const cv::Mat1f out = planarizeDepth(noisy, fb, PlanarDepthParams(), &rep, &err);
  ASSERT_TRUE(err.empty()) << err;
  EXPECT_EQ(rep.planes, 2);
  double before = 0, after = 0;
  int n = 0, ball_changed = 0, ball_px = 0;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      if (!std::isfinite(noisy(v, u))) {
        EXPECT_TRUE(std::isnan(out(v, u)));
        continue;
      }
      if (on_ball(v, u)) {
        ++ball_px;
        ball_changed += out(v, u) != noisy(v, u);
        continue;
      }
      const double t = truth(v, u);
      before += std::pow((noisy(v, u) - t) / t, 2), after += std::pow((out(v, u) - t) / t, 2), ++n;
    }
  before = std::sqrt(before / n), after = std::sqrt(after / n);
  std::printf("floor and wall: relative depth error rms %.4f -> %.4f; ball: %d of %d pixels changed; %d px on planes\n",
              before, after, ball_changed, ball_px, rep.pixels_on_planes);
  EXPECT_LT(after, 0.4 * before);  // measured 0.0144 -> 0.0045 (the rows where floor and wall meet within 0.3 px go to the wall)
  // Only the ball's rim, where it meets the floor within the inlier distance, may take the floor's.
  EXPECT_LT(ball_changed, ball_px / 10);

  // Unusable inputs: the depth comes back unchanged, with the reason.
  const cv::Mat1f same = planarizeDepth(noisy, 0.0, PlanarDepthParams(), nullptr, &err);
  EXPECT_FALSE(err.empty());
  cv::Mat1f a = same.clone(), b = noisy.clone();
  cv::patchNaNs(a, -1.0);
  cv::patchNaNs(b, -1.0);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

}  // namespace
