// Floor plane -> fiv_world (floor_plane.h) on a constructed room: a tilted camera sees a floor,
// a back wall and a box (whose top is parallel to the floor but smaller), with noise and
// outliers. The floor must win over the wall (angle) and the box top (support).
#include "fluid_in_video/fluid/floor_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fiv;
using namespace fiv::fluid;

namespace {
constexpr double kDeg = M_PI / 180.0;
// World (z up) -> camera (x right, y down, z forward) for a camera at height h pitched down by
// `pitch` and rolled by `roll`.
Eigen::Isometry3d cameraFromWorld(double h, double pitch, double roll) {
  Eigen::Matrix3d R_cw;  // columns: camera axes in the world
  R_cw.col(0) = Eigen::Vector3d(1, 0, 0);
  R_cw.col(1) = Eigen::Vector3d(0, -std::sin(pitch), -std::cos(pitch));
  R_cw.col(2) = Eigen::Vector3d(0, std::cos(pitch), -std::sin(pitch));
  R_cw = R_cw * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = R_cw;
  T_wc.translation() = Eigen::Vector3d(0, 0, h);
  return T_wc.inverse();
}
std::vector<Eigen::Vector3f> room(const Eigen::Isometry3d& T_cw, double noise, double outliers, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, noise);
  std::vector<Eigen::Vector3f> pts;
  const auto add = [&](const Eigen::Vector3d& w) {
    pts.push_back((T_cw * w + Eigen::Vector3d(N(rng), N(rng), N(rng))).cast<float>());
  };
  for (int i = 0; i < 6000; ++i) add({-1.5 + 3 * U(rng), 0.5 + 3 * U(rng), 0.0});          // floor
  for (int i = 0; i < 4500; ++i) add({-1.5 + 3 * U(rng), 3.5, 2.0 * U(rng)});              // back wall
  for (int i = 0; i < 1500; ++i) add({0.3 + 0.6 * U(rng), 1.5 + 0.6 * U(rng), 0.45});       // box top
  for (int i = 0; i < 800; ++i) add({0.3 + 0.6 * U(rng), 1.5, 0.45 * U(rng)});              // box front
  const int n_out = int(outliers * pts.size());
  for (int i = 0; i < n_out; ++i) add({-2 + 4 * U(rng), 0.5 + 3 * U(rng), -0.5 + 2.5 * U(rng)});
  return pts;
}
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}
}  // namespace

TEST(FluidFloorPlane, FindsTheFloorNotTheWallOrTheBoxTop) {
  for (double roll : {0.0, 8.0}) {
    const Eigen::Isometry3d T_cw = cameraFromWorld(1.42, 17 * kDeg, roll * kDeg);
    const std::vector<Eigen::Vector3f> pts = room(T_cw, 0.01, 0.1, 3);
    FloorPlaneParams p;  // hint: camera +y, i.e. off by the pitch (17 deg) and the roll
    const FloorPlaneResult r = estimateFloorPlane(pts, p);
    ASSERT_TRUE(r.ok) << r.error;
    const Eigen::Vector3d up_true = T_cw.linear() * Eigen::Vector3d::UnitZ();
    const double err = angleDeg(r.up, up_true);
    std::printf("roll %.0f deg: up error %.3f deg, height %.4f m (true 1.42), %d inliers of %d, %d planes\n", roll, err,
                r.camera_height, r.inliers, r.points, r.planes_tried);
    EXPECT_LE(err, 1.0);
    EXPECT_NEAR(r.camera_height, 1.42, 0.02);  // not the box top (0.97 m below the camera)
    // The frame: z up, the camera's foot at the origin, so the camera is at (0, 0, h).
    const Eigen::Vector3d cam_w = r.world_from_input * Eigen::Vector3d::Zero();
    EXPECT_NEAR(cam_w.z(), 1.42, 0.02);
    EXPECT_NEAR(cam_w.head<2>().norm(), 0.0, 1e-9);
    // A floor point maps to z ~ 0.
    const Eigen::Vector3d floor_c = T_cw * Eigen::Vector3d(0.4, 2.0, 0.0);
    EXPECT_NEAR((r.world_from_input * floor_c).z(), 0.0, 0.02);
  }
}

TEST(FluidFloorPlane, RefusesWhenNoPlaneIsNearDown) {
  // Only the back wall (normal 73 deg from the camera's +y) and outliers: no floor.
  const Eigen::Isometry3d T_cw = cameraFromWorld(1.42, 17 * kDeg, 0);
  std::vector<Eigen::Vector3f> pts;
  for (const auto& q : room(T_cw, 0.005, 0.0, 4)) {
    const Eigen::Vector3d w = T_cw.inverse() * q.cast<double>();
    if (w.y() > 3.45) pts.push_back(q);
  }
  ASSERT_GT(pts.size(), 4000u);
  const FloorPlaneResult r = estimateFloorPlane(pts, FloorPlaneParams());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no plane within"), std::string::npos) << r.error;
  // Bad inputs: too few points, a zero hint.
  EXPECT_FALSE(estimateFloorPlane(std::vector<Eigen::Vector3f>(10, Eigen::Vector3f::Zero()), FloorPlaneParams()).ok);
  FloorPlaneParams bad;
  bad.down_hint.setZero();
  EXPECT_FALSE(bad.validate().empty());
  EXPECT_FALSE(estimateFloorPlane(pts, bad).ok);
}
