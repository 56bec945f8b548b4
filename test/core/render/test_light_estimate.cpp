// The light from the background's shading (light_estimate.h) on lamp_walker, whose lamp is known:
// its empty first frame and exact depth (ground-truth geometry input), the direction towards the
// lamp from the background's centroid.
#include "fluid_in_video/render/light_estimate.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace {

TEST(LightEstimate, FindsTheLampOfLampWalker) {
  fiv::synthetic::SceneParams sp;
  sp.scene = "lamp_walker";
  sp.frames = 1;
  const fiv::synthetic::SceneRenderer ren(sp);
  const fiv::StereoCamera cam = ren.camera();
  const fiv::synthetic::Frame f = ren.render(0);
  const fiv::synthetic::SceneLight lamp = ren.light();
  ASSERT_TRUE(lamp.point);
  const fiv::render::LightEstimate e = fiv::render::estimateLight(f.left_rgb, f.left_depth, cam.fx, cam.fy, cam.cx, cam.cy);
  ASSERT_TRUE(e.ok) << e.error;
  const Eigen::Vector3d truth = (lamp.position - e.centroid).normalized();
  const double angle = std::acos(std::clamp(truth.dot(e.directionFrom(e.centroid)), -1.0, 1.0)) * 180 / M_PI;
  const Eigen::Vector3d configured = Eigen::Vector3d(0.3, -1.0, -0.3).normalized();  // config/compositor.yaml
  const double configured_angle = std::acos(std::clamp(truth.dot(configured), -1.0, 1.0)) * 180 / M_PI;
  std::printf("lamp_walker: %s estimated %.1f deg from the lamp's direction (the configured light %.1f deg), %d px, "
              "rms %.1f grey levels\n", e.point ? "a lamp" : "a directional light", angle, configured_angle, e.pixels, e.rms);
  EXPECT_TRUE(e.point);
  EXPECT_LE(angle, 25.0);  // measured 18.0
  EXPECT_LT(angle, configured_angle);
}

TEST(LightEstimate, RefusesUnusableInput) {
  const cv::Mat rgb(40, 40, CV_8UC3, cv::Scalar(100, 100, 100));
  const cv::Mat1f none(40, 40, std::numeric_limits<float>::quiet_NaN());
  const fiv::render::LightEstimate e = fiv::render::estimateLight(rgb, none, 300, 300, 20, 20);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.error.empty());
  EXPECT_FALSE(fiv::render::estimateLight(rgb, cv::Mat1f(10, 10, 1.f), 300, 300, 20, 20).ok);  // size mismatch
}

}  // namespace
