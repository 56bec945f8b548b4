// Floor plane -> fiv_world against the synthetic scene's ground truth (the transform that
// fiv_synth writes on /tf_static of bags/walker.bag: SceneRenderer::cameraToWorld), from (a) its
// background mesh and (b) 3-D points of a background frame's depth map with stereo-like noise,
// as the stereo stage's /fiv/background/mesh or disparity points would give.
#include "fluid_in_video/fluid/floor_plane.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fiv;
using namespace fiv::fluid;

namespace {
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}
synthetic::SceneParams walkerBagParams() {
  synthetic::SceneParams p;  // as bags/walker.bag (bags/README.md): walker scene, 24 object frames
  p.scene = "walker";
  p.frames = 24;
  return p;
}
}  // namespace

TEST(FluidFloorSynthetic, UpVectorAndHeightMatchTheWalkerBagGroundTruth) {
  const synthetic::SceneRenderer scene(walkerBagParams());
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d t_cw;
  scene.cameraToWorld(&R_cw, &t_cw);
  const Eigen::Vector3d up_true = R_cw.transpose() * Eigen::Vector3d::UnitZ();  // world z in the camera frame
  const synthetic::Frame f = scene.render(0);
  ASSERT_TRUE(f.background_only);

  // (a) the closed background mesh
  const FloorPlaneResult rm = estimateFloorPlane(f.background_mesh, FloorPlaneParams());
  ASSERT_TRUE(rm.ok) << rm.error;
  const double err_mesh = angleDeg(rm.up, up_true);

  // (b) points from the depth map, depth noise sigma = 1 % of z (about 0.25 px of disparity at
  // 2.5 m) and 5 % outliers.
  const StereoCamera cam = scene.camera();
  std::mt19937 rng(2);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Eigen::Vector3f> pts;
  for (int v = 0; v < f.left_depth.rows; v += 2)
    for (int u = 0; u < f.left_depth.cols; u += 2) {
      double z = f.left_depth.at<float>(v, u);
      if (!(z > 0) || !std::isfinite(z)) continue;
      z *= 1 + 0.01 * N(rng);
      if (U(rng) < 0.05) z *= 0.5 + U(rng);
      pts.emplace_back(float((u - cam.cx) * z / cam.fx), float((v - cam.cy) * z / cam.fy), float(z));
    }
  const FloorPlaneResult rp = estimateFloorPlane(pts, FloorPlaneParams());
  ASSERT_TRUE(rp.ok) << rp.error;
  const double err_pts = angleDeg(rp.up, up_true);
  std::printf("up error: mesh %.3f deg (height %.4f m), noisy depth points %.3f deg (height %.4f m); true height %.4f m\n",
              err_mesh, rm.camera_height, err_pts, rp.camera_height, t_cw.z());
  EXPECT_LE(err_mesh, 0.1);
  EXPECT_LE(err_pts, 1.0);  // measured 0.16 deg
  EXPECT_NEAR(rm.camera_height, t_cw.z(), 0.01);
  EXPECT_NEAR(rp.camera_height, t_cw.z(), 0.02);
  // The whole transform: rotation and the camera position in fiv_world.
  const Eigen::Matrix3d dR = rm.world_from_input.linear() * R_cw.transpose();
  EXPECT_LE(Eigen::AngleAxisd(dR).angle() * 180 / M_PI, 0.5);
  EXPECT_LE((rm.world_from_input.translation() - t_cw).norm(), 0.01);
}
