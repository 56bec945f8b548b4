// The light from the background's shading (light_estimate.h) on lamp_walker, whose lamp is known:
// its empty first frame and exact depth (ground-truth geometry input), the direction towards the
// lamp from the background's centroid; and as the compositor stage makes it in the pipeline
// (light_from_background: the background's graph-cut stereo disparity, made planar, the first
// frame after the background frames): a lamp is taken, a directional fit (walker) is not.
#include "reference_case.h"

#include "fluid_in_video/render/compositor_stage.h"
#include "fluid_in_video/render/light_estimate.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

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

// The compositor stage's light on `scene` as in the pipeline (reference_case.h: the background's
// graph-cut disparity from the mean of the background pairs, the first frame after them, the
// object left out by the ground-truth mask).
void stageLight(const std::string& scene, fiv::render::LightEstimate* e, bool* taken,
                fiv::synthetic::SceneLight* truth) {
  fiv::synthetic::SceneParams sp;
  sp.scene = scene;
  sp.frames = 1;
  const fiv::synthetic::SceneRenderer ren(sp);
  const fiv::stereo::StereoResult bg = fiv::render_tools::backgroundStereo(ren, sp.background_frames);
  ASSERT_TRUE(bg.ok) << bg.error;
  ASSERT_TRUE(fiv::render::CompositorStageParams().light_from_background) << "config/compositor.yaml's default";
  const fiv::render_tools::StageLight l = fiv::render_tools::stageLight(ren, sp.background_frames, bg.disparity);
  *e = l.estimate;
  *taken = l.taken;
  *truth = ren.light();
}

TEST(LightEstimate, TheStageFindsTheLampOnStereoDepth) {
  fiv::render::LightEstimate e;
  bool taken = false;
  fiv::synthetic::SceneLight lamp;
  stageLight("lamp_walker", &e, &taken, &lamp);
  ASSERT_TRUE(e.ok) << e.error;
  EXPECT_TRUE(taken);
  const Eigen::Vector3d truth = (lamp.position - e.centroid).normalized();
  const double angle = std::acos(std::clamp(truth.dot(e.directionFrom(e.centroid)), -1.0, 1.0)) * 180 / M_PI;
  const Eigen::Vector3d configured = fiv::render::CompositorParams().light_direction.cast<double>().normalized();
  const double configured_angle = std::acos(std::clamp(truth.dot(configured), -1.0, 1.0)) * 180 / M_PI;
  std::printf("lamp_walker through the stage, stereo depth: %s estimated %.1f deg from the lamp's direction (the "
              "configured light %.1f deg), %d px, rms %.1f grey levels; the lamp at (%.3f, %.3f, %.3f) m, camera frame\n",
              e.point ? "a lamp" : "a directional light", angle, configured_angle, e.pixels, e.rms, lamp.position.x(),
              lamp.position.y(), lamp.position.z());
  EXPECT_LE(angle, 30.0);  // docs/render.md "Light" has the measured angle
  EXPECT_LT(angle, configured_angle);
}

// The walker's room (a floor, one wall, a box): the best fit is a directional light, which flat
// surfaces do not fix (each is one grey level, its albedo unknown): the stage keeps light_direction.
TEST(LightEstimate, TheStageKeepsTheConfiguredLightForADirectionalFit) {
  fiv::render::LightEstimate e;
  bool taken = true;
  fiv::synthetic::SceneLight light;
  stageLight("walker", &e, &taken, &light);
  ASSERT_TRUE(e.ok) << e.error;
  ASSERT_FALSE(light.point);
  EXPECT_FALSE(e.point);
  EXPECT_FALSE(taken);
  const double angle = std::acos(std::clamp(light.direction.normalized().dot(e.direction), -1.0, 1.0)) * 180 / M_PI;
  std::printf("walker through the stage, stereo depth: the directional fit %.1f deg from the scene's light, not taken\n",
              angle);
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
