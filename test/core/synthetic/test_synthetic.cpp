// Unit tests of the synthetic ground-truth renderer: the self-check figures (the same code as
// `fiv_synth --self-check`) on every scene, plus exact properties of the GT layout, the
// noise model, the gravity frame, occlusion in the flow, the speed parameter, and of the lamp
// scenes: camera pose, cast shadows, exposure flicker, the public ray query.
#include "fluid_in_video/synthetic/scene.h"
#include "fluid_in_video/synthetic/self_check.h"

#include <Eigen/LU>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

using fiv::synthetic::Frame;
using fiv::synthetic::SceneParams;
using fiv::synthetic::SceneRenderer;
using fiv::synthetic::SelfCheckParams;
using fiv::synthetic::SelfCheckReport;

namespace {

SceneParams params(const std::string& scene) {
  SceneParams p;
  p.scene = scene;
  return p;
}

}  // namespace

TEST(SyntheticScene, ParamsValidateRejectsBadValues) {
  SceneParams p;
  EXPECT_EQ(p.validate(), "");
  auto bad = [](auto change) {
    SceneParams q;
    change(&q);
    return !q.validate().empty();
  };
  EXPECT_TRUE(bad([](SceneParams* q) { q->scene = "teapot"; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->width = 8; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->fx = 0; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->baseline = -0.1; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->frames = 0; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->fps = 0; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->noise_sigma = -1; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->right_gain = 0; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->supersample = 9; }));
  EXPECT_TRUE(bad([](SceneParams* q) { q->ambient = 1.5; }));
  SceneParams q;
  q.fps = 0;
  EXPECT_THROW(SceneRenderer r(q), std::invalid_argument);
}

TEST(SyntheticScene, DeterministicAndSeedOnlyChangesNoise) {
  const SceneRenderer a(params("walker"));
  SceneParams p2 = params("walker");
  p2.seed = 7;
  const SceneRenderer b(p2);
  const Frame f1 = a.render(9), f2 = a.render(9), g = b.render(9);
  EXPECT_EQ(cv::norm(f1.left_rgb, f2.left_rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.right_rgb, f2.right_rgb, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(f1.left_rgb, g.left_rgb, cv::NORM_L1), 0.5 * f1.left_rgb.total());  // different noise
  EXPECT_EQ(cv::norm(f1.left_mask, g.left_mask, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.left_depth, g.left_depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.left_velocity, g.left_velocity, cv::NORM_INF), 0.0);
  // Ground truth of a frame does not depend on the sequence length.
  SceneParams p3 = params("walker");
  p3.frames = 24;
  const Frame h = SceneRenderer(p3).render(9);
  EXPECT_EQ(cv::norm(f1.left_depth, h.left_depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.left_rgb, h.left_rgb, cv::NORM_INF), 0.0);
}

TEST(SyntheticScene, FrameLayoutAndPlacement) {
  for (const std::string scene : {"walker", "two_objects"}) {
    const SceneRenderer r(params(scene));
    const fiv::StereoCamera cam = r.camera();
    ASSERT_EQ(cam.validate(), "");
    EXPECT_EQ(r.numFrames(), 35);
    const Frame bg = r.render(0);
    EXPECT_TRUE(bg.background_only);
    EXPECT_EQ(cv::countNonZero(bg.left_mask), 0);
    EXPECT_TRUE(bg.object_mesh.empty());
    EXPECT_EQ(cv::norm(bg.left_velocity, cv::NORM_INF), 0.0);
    EXPECT_FALSE(bg.background_mesh.empty());

    const Frame f = r.render(17);
    EXPECT_FALSE(f.background_only);
    EXPECT_EQ(f.left_rgb.type(), CV_8UC3);
    EXPECT_EQ(f.left_mask.type(), CV_8UC1);
    EXPECT_EQ(f.left_depth.type(), CV_32FC1);
    EXPECT_EQ(f.left_disparity.type(), CV_32FC1);
    EXPECT_EQ(f.left_velocity.type(), CV_32FC3);
    EXPECT_EQ(f.left_flow.type(), CV_32FC2);
    EXPECT_EQ(f.right_flow.type(), CV_32FC2);
    EXPECT_EQ(f.left_rgb.cols, 320);
    EXPECT_EQ(f.left_rgb.rows, 240);
    EXPECT_NEAR(f.time, 17 / 15.0, 1e-12);
    // Objects 1.5 - 2.5 m away, a sizeable share of the image, a few pixels per frame.
    std::vector<double> depths, flows;
    int x0 = 1 << 30, x1 = -1, y0 = 1 << 30, y1 = -1;
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        if (!f.left_mask.at<std::uint8_t>(y, x)) continue;
        depths.push_back(f.left_depth.at<float>(y, x));
        const cv::Vec2f fl = f.left_flow.at<cv::Vec2f>(y, x);
        if (std::isfinite(fl[0])) flows.push_back(std::hypot(fl[0], fl[1]));
        x0 = std::min(x0, x); x1 = std::max(x1, x); y0 = std::min(y0, y); y1 = std::max(y1, y);
      }
    ASSERT_FALSE(depths.empty());
    std::sort(depths.begin(), depths.end());
    std::sort(flows.begin(), flows.end());
    EXPECT_GT(depths.front(), 1.4) << scene;
    EXPECT_LT(depths.back(), 3.0) << scene;
    EXPECT_GT(depths[depths.size() / 2], 1.5) << scene;
    EXPECT_LT(depths[depths.size() / 2], 2.5) << scene;
    const double share = depths.size() / (320.0 * 240.0);
    const double box_share = (x1 - x0 + 1.0) * (y1 - y0 + 1.0) / (320.0 * 240.0);
    EXPECT_GT(share, 0.06) << scene;
    EXPECT_LT(share, 0.35) << scene;
    EXPECT_GT(box_share, 0.15) << scene;
    EXPECT_GT(flows[flows.size() / 2], 0.5) << scene;
    EXPECT_LT(flows[flows.size() / 2], 8.0) << scene;
    EXPECT_LT(flows[flows.size() * 99 / 100], 15.0) << scene;
    // Every pixel sees something (closed room): depth finite everywhere.
    EXPECT_EQ(cv::countNonZero(f.left_depth == f.left_depth), 320 * 240);
  }
}

TEST(SyntheticScene, GravityFrameFloorIsZeroHeight) {
  const SceneRenderer r(params("walker"));
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  r.cameraToWorld(&R, &t);
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Camera looks slightly down: optical axis has a negative world z component.
  EXPECT_LT(R.col(2).z(), -0.1);
  EXPECT_GT(R.col(2).z(), -0.6);
  // The bottom image rows see the floor: their points have world z = 0.
  const Frame f = r.render(0);
  const fiv::StereoCamera cam = r.camera();
  int n = 0;
  for (int x = 0; x < 320; x += 7) {
    const Eigen::Vector3d pw = R * cam.unproject(x, 236, f.left_depth.at<float>(236, x)) + t;
    EXPECT_NEAR(pw.z(), 0.0, 1e-4);
    ++n;
  }
  EXPECT_GT(n, 40);
  // Object mesh stays above the floor.
  const Frame g = r.render(20);
  double zmin = 1e9;
  for (const Eigen::Vector3f& p : g.object_mesh.positions) zmin = std::min(zmin, (R * p.cast<double>() + t).z());
  EXPECT_GT(zmin, 0.0);
  EXPECT_LT(zmin, 0.1);  // but the walker's feet are near it
}

TEST(SyntheticScene, NoiseModelAndRightGainOffset) {
  const SceneRenderer r(params("two_objects"));
  const SceneParams& p = r.params();
  const Frame noisy = r.render(12, true), clean = r.render(12, false);
  for (int side = 0; side < 2; ++side) {
    const cv::Mat& a = side ? noisy.right_rgb : noisy.left_rgb;
    const cv::Mat& b = side ? clean.right_rgb : clean.left_rgb;
    double sum = 0, sum2 = 0;
    long n = 0;
    for (int y = 0; y < a.rows; ++y)
      for (int x = 0; x < a.cols; ++x)
        for (int k = 0; k < 3; ++k) {
          const int c = b.at<cv::Vec3b>(y, x)[k];
          if (c < 10 || c > 245) continue;  // clipping
          const double d = a.at<cv::Vec3b>(y, x)[k] - c;
          sum += d;
          sum2 += d * d;
          ++n;
        }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_LT(std::abs(mean), 0.05) << side;
    // Both images are rounded: two (nearly independent) uniform quantizations of variance 1/12.
    EXPECT_NEAR(sd, std::sqrt(p.noise_sigma * p.noise_sigma + 1.0 / 6.0), 0.05) << side;
  }
  // The right camera is brighter by gain/offset: over the background of the empty room the
  // (noise-free) right image equals gain * left + offset where both see the same point.
  SceneParams q = params("two_objects");
  q.right_gain = 1.2;
  q.right_offset = 5.0;
  const Frame f = SceneRenderer(q).render(0, false);
  double err = 0;
  long n = 0;
  for (int y = 40; y < 130; ++y)
    for (int x = 40; x < 280; ++x) {
      // Back wall: constant disparity fx*B/z only along rows of constant depth; sample at x-d.
      const double d = f.left_disparity.at<float>(y, x);
      const int xr = static_cast<int>(std::lround(x - d));
      if (std::abs((x - d) - xr) > 0.1 || xr < 0) continue;
      const cv::Vec3b l = f.left_rgb.at<cv::Vec3b>(y, x), rr = f.right_rgb.at<cv::Vec3b>(y, xr);
      for (int k = 0; k < 3; ++k) err += std::abs(rr[k] - (1.2 * l[k] + 5.0));
      n += 3;
    }
  ASSERT_GT(n, 100);
  EXPECT_LT(err / n, 2.0);
}

TEST(SyntheticScene, FlowIsNaNExactlyWhereTheAppearingObjectCoversTheBackground) {
  const SceneRenderer r(params("walker"));
  const int last_bg = r.params().background_frames - 1;
  const Frame a = r.render(last_bg), b = r.render(last_bg + 1);
  ASSERT_TRUE(a.background_only);
  ASSERT_FALSE(b.background_only);
  int mismatches = 0, nan = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const bool is_nan = !std::isfinite(a.left_flow.at<cv::Vec2f>(y, x)[0]);
      const bool covered = b.left_mask.at<std::uint8_t>(y, x) != 0;
      nan += is_nan;
      mismatches += is_nan != covered;
      if (!is_nan) {
        EXPECT_EQ(a.left_flow.at<cv::Vec2f>(y, x)[0], 0.0f);
      }
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(nan, 1000);
}

TEST(SyntheticScene, MeshesWatertightWithPartsAsComponents) {
  for (const std::string scene : {"walker", "two_objects"}) {
    const SceneRenderer r(params(scene));
    for (double t : {0.4, 1.0, 1.7, 2.3}) {
      const fiv::Mesh m = r.objectMeshAt(t);
      const fiv::MeshTopology topo = fiv::analyzeTopology(m);
      EXPECT_TRUE(topo.watertight()) << scene << " t=" << t;
      EXPECT_EQ(topo.components, scene == "walker" ? 6u : 2u);
      EXPECT_GT(fiv::signedVolume(m), 0.0);
      EXPECT_TRUE(m.hasVelocities());
      EXPECT_TRUE(m.hasNormals());
    }
    const fiv::Mesh bg = r.render(0).background_mesh;
    EXPECT_TRUE(fiv::analyzeTopology(bg).watertight());
    EXPECT_EQ(fiv::analyzeTopology(bg).components, 3u);
  }
}

TEST(SyntheticScene, SpeedScalesMotionTime) {
  SceneParams p1 = params("walker"), p2 = params("walker");
  p2.speed = 2.0;
  const SceneRenderer r1(p1), r2(p2);
  const double t_mid = p1.background_frames / p1.fps + 1.0;
  const fiv::Mesh a = r1.objectMeshAt(t_mid + 0.3), b = r2.objectMeshAt(t_mid + 0.15);
  ASSERT_EQ(a.numVertices(), b.numVertices());
  double dp = 0, dv = 0, vmax = 0;
  for (std::size_t i = 0; i < a.numVertices(); ++i) {
    dp = std::max(dp, static_cast<double>((a.positions[i] - b.positions[i]).norm()));
    dv = std::max(dv, static_cast<double>((2.0f * a.velocities[i] - b.velocities[i]).norm()));
    vmax = std::max(vmax, static_cast<double>(a.velocities[i].norm()));
  }
  EXPECT_LT(dp, 1e-5);
  EXPECT_LT(dv, 1e-4);
  EXPECT_GT(vmax, 0.2);  // it does move
}

class SyntheticSelfCheck : public ::testing::TestWithParam<std::string> {};

TEST_P(SyntheticSelfCheck, GroundTruthIsConsistent) {
  const SceneRenderer r(params(GetParam()));
  SelfCheckParams cp;
  cp.frames = {4, 5, 13, 22, 34};  // last empty frame, first object frame, middle, last
  cp.pixel_stride = 3;
  const SelfCheckReport rep = fiv::synthetic::selfCheck(r, cp);
  std::cout << GetParam() << ":\n" << rep.summary();
  EXPECT_TRUE(rep.passed());
  EXPECT_EQ(rep.frames_checked, 5);
  EXPECT_EQ(rep.object_frames_checked, 4);
  EXPECT_LT(rep.disparity_max_error, 1e-3);
  EXPECT_LT(rep.object_depth_to_mesh_max, cp.tessellation_bound);
  EXPECT_LT(rep.background_depth_to_mesh_max, 1e-4);
  EXPECT_LT(rep.colour_mean_error, cp.colour_mean_bound);
  EXPECT_GT(rep.colour_shifted_mean_error, 3.0 * rep.colour_mean_error);
  EXPECT_GT(rep.colour_samples, 20000);
  EXPECT_LE(rep.advect_to_mesh_max, rep.advect_bound);
  EXPECT_GT(rep.vertex_order_ratio, 3.0);
  EXPECT_LT(rep.vertex_order_ratio, 5.0);
  EXPECT_LE(rep.left_flow_max_error, rep.left_flow_bound);
  EXPECT_LE(rep.right_flow_max_error, rep.right_flow_bound);
  EXPECT_LT(rep.left_flow_bound, 2.5);  // the advection bound itself stays below a few pixels
  EXPECT_LT(rep.background_flow_max, 1e-6);
  EXPECT_GT(rep.occluded_flow_fraction, 0.0);
  EXPECT_EQ(rep.non_watertight_meshes, 0);
}

TEST_P(SyntheticSelfCheck, DetectsCorruptedGroundTruthIndependently) {
  // The checker's reference computations must disagree with a wrong velocity: scaling the
  // mesh velocities by 1.5 breaks the second-order advection property.
  const SceneRenderer r(params(GetParam()));
  const double t = 1.2, dt = 1.0 / 15.0;
  const fiv::Mesh m = r.objectMeshAt(t), next = r.objectMeshAt(t + dt);
  double good = 0, bad = 0;
  for (std::size_t i = 0; i < m.numVertices(); ++i) {
    const Eigen::Vector3f x = next.positions[i];
    good = std::max(good, static_cast<double>((x - m.positions[i] - dt * m.velocities[i]).norm()));
    bad = std::max(bad, static_cast<double>((x - m.positions[i] - 1.5f * dt * m.velocities[i]).norm()));
  }
  EXPECT_GT(bad, 2.0 * good);
  // And the distance query finds a point off the mesh.
  // The vertex nearest to the camera, moved 5 cm further towards it (nothing else is there).
  std::size_t front = 0;
  for (std::size_t i = 0; i < m.numVertices(); ++i)
    if (m.positions[i].z() < m.positions[front].z()) front = i;
  const Eigen::Vector3d off = m.positions[front].cast<double>() + Eigen::Vector3d(0, 0, -0.05);
  EXPECT_NEAR(fiv::synthetic::pointToMeshDistance(m, off), 0.05, 0.002);
  EXPECT_LT(fiv::synthetic::pointToMeshDistance(m, m.positions[front].cast<double>()), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SyntheticSelfCheck,
                         ::testing::Values("walker", "two_objects", "lamp_walker", "hall_objects", "creature_box"));

class LampScene : public ::testing::TestWithParam<std::string> {};

// Cameras pitched and yawed: no plane of the room is axis-aligned in the camera frame.
TEST_P(LampScene, CameraPitchedAndYawed) {
  const SceneRenderer r(params(GetParam()));
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  r.cameraToWorld(&R, &t);
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  const Eigen::Vector3d axis = R.col(2);                 // optical axis in the world
  EXPECT_LT(axis.z(), -std::sin(15.0 * M_PI / 180.0));    // pitched down by more than 15 deg
  EXPECT_GT(std::abs(axis.x()), std::sin(8.0 * M_PI / 180.0));  // yawed by more than 8 deg
  const Eigen::Vector3d floor_normal = R.transpose() * Eigen::Vector3d::UnitZ();  // camera frame
  const Eigen::Vector3d wall_normal = R.transpose() * Eigen::Vector3d::UnitY();
  for (const Eigen::Vector3d& n : {floor_normal, wall_normal})
    for (int k = 0; k < 3; ++k) EXPECT_GT(std::abs(n[k]), 0.03) << GetParam() << " axis " << k;  // > ~2 deg off every axis
  // Closed room: every pixel sees something; the background mesh is closed.
  const Frame f = r.render(12, false);
  EXPECT_EQ(cv::countNonZero(f.left_depth == f.left_depth), 320 * 240);
  EXPECT_EQ(cv::countNonZero(f.right_depth == f.right_depth), 320 * 240);
  EXPECT_TRUE(fiv::analyzeTopology(f.background_mesh).watertight());
}

// The objects' cast shadows: GT shadow pixels are background, lie on the floor and on a wall,
// are darker than the empty room by the lamp's share of the light, and the rest of the
// background (away from shadows and objects) is the empty room's colour, exposures undone.
TEST_P(LampScene, CastShadowsOnFloorAndWall) {
  const SceneRenderer r(params(GetParam()));
  const fiv::synthetic::SceneLight light = r.light();
  ASSERT_TRUE(light.point);
  ASSERT_TRUE(light.shadows);
  const Frame bg = r.render(0, false);
  EXPECT_EQ(cv::countNonZero(bg.left_shadow), 0);
  int floor_px = 0, wall_px = 0, frames = 0;
  const fiv::StereoCamera cam = r.camera();
  for (int index : {6, 12, 20}) {
    const Frame f = r.render(index, false);
    for (int side = 0; side < 2; ++side) {
      const cv::Mat& shadow = side ? f.right_shadow : f.left_shadow;
      const cv::Mat& mask = side ? f.right_mask : f.left_mask;
      const cv::Mat& rgb = side ? f.right_rgb : f.left_rgb;
      const cv::Mat& empty = side ? bg.right_rgb : bg.left_rgb;
      const double e = side ? f.right_exposure : f.left_exposure, e0 = side ? bg.right_exposure : bg.left_exposure;
      const double offset = side ? r.params().right_offset : 0.0;
      ASSERT_EQ(cv::countNonZero(shadow & mask), 0);
      cv::Mat near;
      cv::dilate(shadow | mask, near, cv::Mat(), cv::Point(-1, -1), 3);
      double ratio_sum = 0, lit_err = 0;
      long ratio_n = 0, lit_n = 0, lit_bad = 0;
      for (int y = 0; y < 240; ++y)
        for (int x = 0; x < 320; ++x) {
          const cv::Vec3b a = rgb.at<cv::Vec3b>(y, x), b = empty.at<cv::Vec3b>(y, x);
          double sa = 0, sb = 0;
          for (int k = 0; k < 3; ++k) { sa += (a[k] - offset) / e; sb += (b[k] - offset) / e0; }
          bool clipped = false;
          for (int k = 0; k < 3; ++k) clipped = clipped || a[k] >= 250 || b[k] >= 250;
          if (clipped) continue;
          if (shadow.at<std::uint8_t>(y, x)) {
            if (sb > 60) { ratio_sum += sa / sb; ++ratio_n; }
            if (side == 0) {
              const Eigen::Vector3d dir((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
              const std::string part = r.castRay(f.time, true, Eigen::Vector3d::Zero(), dir).part;
              floor_px += part == "floor";
              wall_px += part == "wall" || part == "side_wall";
            }
          } else if (!near.at<std::uint8_t>(y, x)) {
            for (int k = 0; k < 3; ++k) {
              const double d = std::abs((a[k] - offset) / e - (b[k] - offset) / e0);
              lit_err += d;
              lit_bad += d > 1.5;  // two roundings of at most 0.5 / 0.95
            }
            lit_n += 3;
          }
        }
      ASSERT_GT(ratio_n, 100) << GetParam() << " frame " << index << " side " << side;
      // In shadow only the ambient share is left (the lamp adds (1 - ambient) at best).
      EXPECT_LT(ratio_sum / ratio_n, 0.85) << GetParam();
      EXPECT_GT(ratio_sum / ratio_n, 0.1) << GetParam();  // not black: the ambient light stays
      EXPECT_LT(lit_err / lit_n, 0.5) << GetParam();
      EXPECT_LT(static_cast<double>(lit_bad) / lit_n, 0.002) << GetParam();
    }
    ++frames;
  }
  EXPECT_GT(floor_px, 300) << GetParam();
  EXPECT_GT(wall_px, 100) << GetParam();
}

// Exposure flickers within +-5 %, independently per camera and frame, and scales the image.
TEST_P(LampScene, ExposureFlickersByFivePercent) {
  SceneParams p = params(GetParam());
  p.supersample = 1;
  const SceneRenderer r(p);
  const Frame a = r.render(0, false);
  double lo = 2, hi = 0;
  int differ = 0;
  for (int i : {0, 1, 2, 3, 4, 9, 19, 29}) {
    const Frame f = r.render(i, false);
    for (double e : {f.left_exposure, f.right_exposure}) {
      lo = std::min(lo, e);
      hi = std::max(hi, e);
    }
    differ += f.left_exposure != f.right_exposure;
    if (i == 0 || !f.background_only) continue;
    // An empty frame is the first one scaled by the exposure ratio (where nothing clips).
    double err = 0;
    long n = 0;
    for (int y = 0; y < 240; y += 2)
      for (int x = 0; x < 320; x += 2)
        for (int k = 0; k < 3; ++k) {
          const int c = a.left_rgb.at<cv::Vec3b>(y, x)[k];
          if (c < 5 || c > 240) continue;
          err += std::abs(f.left_rgb.at<cv::Vec3b>(y, x)[k] - c * f.left_exposure / a.left_exposure);
          ++n;
        }
    EXPECT_LT(err / n, 0.6) << "frame " << i;
  }
  EXPECT_GE(lo, 0.95);
  EXPECT_LE(hi, 1.05);
  EXPECT_GT(hi - lo, 0.05);
  EXPECT_GT(differ, 0);
}

// The public ray query is the renderer's own: with one sample per pixel (no box filter) the
// noise-free image is the ray's radiance times the exposure, and its depth the ray's.
TEST_P(LampScene, CastRayIsWhatTheRendererDraws) {
  SceneParams p = params(GetParam());
  p.supersample = 1;
  const SceneRenderer r(p);
  const Frame f = r.render(14, false);
  const fiv::StereoCamera cam = r.camera();
  int objects = 0;
  for (int y = 3; y < 240; y += 11)
    for (int x = 5; x < 320; x += 13) {
      const Eigen::Vector3d dir((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
      const fiv::synthetic::RayHit h = r.castRay(f.time, true, Eigen::Vector3d::Zero(), dir);
      ASSERT_TRUE(h.hit);
      EXPECT_NEAR(h.point.z(), f.left_depth.at<float>(y, x), 1e-5);
      EXPECT_EQ(h.object, f.left_mask.at<std::uint8_t>(y, x) != 0);
      objects += h.object;
      EXPECT_NEAR(h.normal.norm(), 1.0, 1e-9);
      EXPECT_LT(h.normal.dot(dir), 0.0);  // faces the camera
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(f.left_rgb.at<cv::Vec3b>(y, x)[k], std::min(255.0, h.radiance[k] * f.left_exposure), 0.5 + 1e-6);
    }
  EXPECT_GT(objects, 5);
}

INSTANTIATE_TEST_SUITE_P(Scenes, LampScene, ::testing::Values("lamp_walker", "hall_objects", "creature_box"));

TEST(SyntheticSelfCheckFrames, EachCheckCatchesItsCorruption) {
  const SceneRenderer r(params("walker"));
  SelfCheckParams cp;
  cp.pixel_stride = 3;
  const Frame good = r.render(13, false);
  const SelfCheckReport base = fiv::synthetic::selfCheckFrames(r, {good}, cp);
  ASSERT_TRUE(base.passed()) << base.summary();

  auto corrupted = [&](auto change) {
    Frame f = good;
    f.left_rgb = good.left_rgb.clone();
    f.right_rgb = good.right_rgb.clone();
    f.left_depth = good.left_depth.clone();
    f.left_disparity = good.left_disparity.clone();
    f.left_velocity = good.left_velocity.clone();
    f.left_flow = good.left_flow.clone();
    change(&f);
    return fiv::synthetic::selfCheckFrames(r, {f}, cp);
  };
  auto onObject = [&](const Frame& f, auto fn) {
    for (int y = 0; y < f.left_mask.rows; ++y)
      for (int x = 0; x < f.left_mask.cols; ++x)
        if (f.left_mask.at<std::uint8_t>(y, x)) fn(y, x);
  };
  {  // disparity off by 0.01 px at one pixel
    const SelfCheckReport rep = corrupted([](Frame* f) { f->left_disparity.at<float>(120, 160) += 0.01f; });
    EXPECT_FALSE(rep.passed());
    EXPECT_GT(rep.disparity_max_error, 0.009);
  }
  {  // object depth 1 % too far (~2 cm), disparity kept consistent
    const SelfCheckReport rep = corrupted([&](Frame* f) {
      onObject(*f, [&](int y, int x) {
        f->left_depth.at<float>(y, x) *= 1.01f;
        f->left_disparity.at<float>(y, x) = static_cast<float>(r.camera().disparityFromDepth(f->left_depth.at<float>(y, x)));
      });
    });
    EXPECT_FALSE(rep.passed());
    EXPECT_GT(rep.object_depth_to_mesh_max, cp.tessellation_bound);
  }
  {  // pixel velocities 30 % too large
    const SelfCheckReport rep = corrupted([&](Frame* f) { onObject(*f, [&](int y, int x) { f->left_velocity.at<cv::Vec3f>(y, x) *= 1.3f; }); });
    EXPECT_FALSE(rep.passed());
    EXPECT_GT(rep.velocity_vs_mesh_max, 10 * base.velocity_vs_mesh_max);
  }
  {  // left flow 2 px off in x on the object
    const SelfCheckReport rep = corrupted([&](Frame* f) { onObject(*f, [&](int y, int x) { f->left_flow.at<cv::Vec2f>(y, x)[0] += 2.0f; }); });
    EXPECT_FALSE(rep.passed());
    EXPECT_GT(rep.left_flow_max_error, rep.left_flow_bound);
  }
  {  // right image shifted by one column (a 1 px disparity error everywhere)
    const SelfCheckReport rep = corrupted([&](Frame* f) {
      good.right_rgb(cv::Rect(0, 0, 319, 240)).copyTo(f->right_rgb(cv::Rect(1, 0, 319, 240)));
    });
    EXPECT_FALSE(rep.passed());
    EXPECT_GT(rep.colour_mean_error, cp.colour_mean_bound);
  }
  {  // mesh velocities 50 % too large: no longer the derivative of the motion
    const SelfCheckReport rep = corrupted([&](Frame* f) {
      for (Eigen::Vector3f& v : f->object_mesh.velocities) v *= 1.5f;
    });
    EXPECT_FALSE(rep.passed());
    EXPECT_LT(rep.vertex_order_ratio, 3.0);
  }
  {  // an open mesh (one triangle removed)
    const SelfCheckReport rep = corrupted([&](Frame* f) { f->object_mesh.triangles.pop_back(); });
    EXPECT_FALSE(rep.passed());
    EXPECT_EQ(rep.non_watertight_meshes, 1);
  }
}
