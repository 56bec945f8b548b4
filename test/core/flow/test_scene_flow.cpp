// Partial scene flow on exact fixtures: a textured fronto-parallel plane translating in 3D
// (known flow, depth and velocity), with analytic flows and with flows computed from rendered
// images; a depth step whose neighbourhood must stay unmeasured; the backward difference.
#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

using namespace fiv;
using namespace fiv::flow;

namespace {

StereoCamera makeCamera() {
  StereoCamera c;
  c.fx = c.fy = 300;
  c.cx = c.cx_right = 160;
  c.cy = 120;
  c.baseline = 0.12;
  c.width = 320;
  c.height = 240;
  return c;
}

const Eigen::Vector3d kVelocity(0.3, -0.15, -0.3);  // m/s
const double kZ0 = 2.0;                             // m, plane depth at t = 0
const double kDt = 1.0 / 15.0;                      // s

// Left pixel -> point on the plane at depth z; right pixel likewise (left frame coordinates).
Eigen::Vector3d liftLeft(const StereoCamera& c, double u, double v, double z) { return c.unproject(u, v, z); }
Eigen::Vector3d liftRight(const StereoCamera& c, double u, double v, double z) {
  return Eigen::Vector3d((u - c.cx_right) * z / c.fx + c.baseline, (v - c.cy) * z / c.fy, z);
}

// Exact flow t -> t + dt of the translating plane, per camera.
cv::Mat exactFlow(const StereoCamera& c, bool right, double t, double dt) {
  cv::Mat f(c.height, c.width, CV_32FC2);
  const double z = kZ0 + kVelocity.z() * t;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector3d p = right ? liftRight(c, x, y, z) : liftLeft(c, x, y, z);
      const Eigen::Vector3d q = p + kVelocity * dt;
      const Eigen::Vector2d px = right ? c.projectRight(q) : c.project(q);
      f.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(px.x() - x), static_cast<float>(px.y() - y));
    }
  return f;
}

// Band-limited texture on the plane (plane coordinates in metres), grey levels.
double planeTexture(double x, double y) {
  static std::vector<std::array<double, 4>> waves = [] {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ang(0, 2 * M_PI), freq(8, 30), ph(0, 2 * M_PI);
    std::vector<std::array<double, 4>> w;
    for (int i = 0; i < 16; ++i) {
      const double a = ang(rng), f = freq(rng);
      w.push_back({f * std::cos(a), f * std::sin(a), ph(rng), 0});
    }
    return w;
  }();
  double s = 0;
  for (const auto& w : waves) s += std::sin(2 * M_PI * (w[0] * x + w[1] * y) + w[2]);
  return 128 + 110 * s / std::sqrt(2.0 * waves.size()) * 0.9;
}

// Rendered image of the plane at time t (4x4 supersampled).
cv::Mat renderPlane(const StereoCamera& c, bool right, double t) {
  cv::Mat img(c.height, c.width, CV_8UC1);
  const double z = kZ0 + kVelocity.z() * t;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      double acc = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double u = x + (sx + 0.5) / 4 - 0.5, v = y + (sy + 0.5) / 4 - 0.5;
          const Eigen::Vector3d p = right ? liftRight(c, u, v, z) : liftLeft(c, u, v, z);
          acc += planeTexture(p.x() - kVelocity.x() * t, p.y() - kVelocity.y() * t);
        }
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(acc / 16);
    }
  return img;
}

// Vertices on the plane at time t seen by the left camera at random sub-pixel positions.
Mesh planeMesh(const StereoCamera& c, double t, int n, int margin) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(margin, c.width - 1 - margin), uy(margin, c.height - 1 - margin);
  Mesh m;
  const double z = kZ0 + kVelocity.z() * t;
  for (int i = 0; i < n; ++i) m.positions.push_back(c.unproject(ux(rng), uy(rng), z).cast<float>());
  return m;
}

SceneFlowFrame planeFrame(const StereoCamera& c, double t) {
  SceneFlowFrame f;
  f.depth = cv::Mat(c.height, c.width, CV_32FC1, cv::Scalar(kZ0 + kVelocity.z() * t));
  prepareSceneFlowFrame(c, &f);
  return f;
}

double medianError(const Mesh& m, int* measured) {
  std::vector<double> e;
  for (size_t i = 0; i < m.positions.size(); ++i)
    if (m.visible[i]) e.push_back((m.velocities[i].cast<double>() - kVelocity).norm());
  *measured = static_cast<int>(e.size());
  if (e.empty()) return 1e9;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

}  // namespace

TEST(SceneFlow, ParamsValidate) {
  SceneFlowParams p;
  EXPECT_EQ(p.validate(), "");
  p.use_left = p.use_right = false;
  EXPECT_NE(p.validate(), "");
  p = SceneFlowParams();
  p.min_confidence = 2;
  EXPECT_NE(p.validate(), "");
}

TEST(SceneFlow, WarpDepthToRightShiftsByDisparity) {
  const StereoCamera c = makeCamera();
  const SceneFlowFrame f = planeFrame(c, 0);
  const double d = c.disparityFromDepth(kZ0);  // 18 px
  EXPECT_NEAR(d, 18.0, 1e-9);
  EXPECT_FLOAT_EQ(f.right_depth.at<float>(100, 100), static_cast<float>(kZ0));
  // Right columns whose left source x = xr + d lies outside the image stay unknown.
  EXPECT_TRUE(std::isnan(f.right_depth.at<float>(100, c.width - 5)));
  EXPECT_FALSE(std::isnan(f.right_depth.at<float>(100, c.width - 20)));
}

// Exact flows: every vertex away from the borders is measured by both cameras and gets the
// plane's velocity to 1e-4 m/s.
TEST(SceneFlow, ExactFlowGivesExactVelocity) {
  const StereoCamera c = makeCamera();
  const SceneFlowFrame a = planeFrame(c, 0), b = planeFrame(c, kDt);
  CameraFlow lf{exactFlow(c, false, 0, kDt), cv::Mat()}, rf{exactFlow(c, true, 0, kDt), cv::Mat()};
  Mesh m = planeMesh(c, 0, 2000, 30);
  const SceneFlowStats st = computePartialSceneFlow(c, a, b, lf, rf, kDt, SceneFlowParams(), &m);
  EXPECT_EQ(st.measured, 2000);
  EXPECT_EQ(st.measured_both, 2000);
  double worst = 0;
  for (size_t i = 0; i < m.positions.size(); ++i) worst = std::max(worst, (m.velocities[i].cast<double>() - kVelocity).norm());
  EXPECT_LT(worst, 1e-4);
  // Right camera alone gives the same answer.
  SceneFlowParams right_only;
  right_only.use_left = false;
  const SceneFlowStats st2 = computePartialSceneFlow(c, a, b, lf, rf, kDt, right_only, &m);
  EXPECT_EQ(st2.measured_right_only, 2000);
  int measured = 0;
  EXPECT_LT(medianError(m, &measured), 1e-4);
}

// A depth step (left half of the image nearer): vertices within the discontinuity window of
// the step are not measured by the left camera's prediction; those far from it are.
TEST(SceneFlow, DepthDiscontinuityLeavesVerticesUnmeasured) {
  const StereoCamera c = makeCamera();
  SceneFlowFrame a = planeFrame(c, 0);
  a.depth(cv::Rect(0, 0, 160, c.height)).setTo(cv::Scalar(1.5));
  const SceneFlowFrame b = a;  // static scene
  CameraFlow lf{cv::Mat(c.height, c.width, CV_32FC2, cv::Scalar(0, 0)), cv::Mat()};
  Mesh m;
  for (int u = 150; u <= 170; ++u) {
    const double z = u < 160 ? 1.5 : kZ0;
    m.positions.push_back(c.unproject(u, 100, z).cast<float>());
  }
  SceneFlowParams p;
  p.use_right = false;
  const SceneFlowStats st = computePartialSceneFlow(c, a, b, lf, CameraFlow(), kDt, p, &m);
  const int r = p.discontinuity_radius;
  int expected_rejected = 0;
  for (int k = 0; k < static_cast<int>(m.positions.size()); ++k) {
    const int u = 150 + k;
    // Columns of the window [u - r, u + r] on the other side of the step (159 | 160): more than
    // max_outlier_fraction of the window there makes it a discontinuity.
    const int other = u < 160 ? std::max(0, u + r - 159) : std::max(0, 160 - (u - r));
    const bool near_step = other > p.max_outlier_fraction * (2 * r + 1);
    expected_rejected += near_step;
    EXPECT_EQ(m.visible[k], near_step ? 0 : 1) << "u=" << u;
    if (!near_step) {
      EXPECT_LT(m.velocities[k].norm(), 1e-5f);  // zero flow and equal depth: at rest
    }
  }
  EXPECT_GT(expected_rejected, 0);
  EXPECT_EQ(st.rejected_discontinuity, expected_rejected);
  // An occluded vertex (behind the near half, seen by no camera) is not visible.
  Mesh hidden;
  hidden.positions.push_back(c.unproject(100, 100, 2.5).cast<float>());
  const SceneFlowStats st2 = computePartialSceneFlow(c, a, b, lf, CameraFlow(), kDt, p, &hidden);
  EXPECT_EQ(st2.rejected_not_visible, 1);
  EXPECT_EQ(hidden.visible[0], 0);
}

// End to end on rendered images: flows from the default back end, forward (t -> t+1) and
// backward (t+1 -> t, dt < 0) differences both recover the velocity (median error < 1 % of
// the speed; at 2 m one pixel of flow is 6.7 mm, i.e. 0.1 m/s at 15 fps).
TEST(SceneFlow, RenderedPlaneForwardAndBackward) {
  const StereoCamera c = makeCamera();
  const cv::Mat l0 = renderPlane(c, false, 0), l1 = renderPlane(c, false, kDt);
  const cv::Mat r0 = renderPlane(c, true, 0), r1 = renderPlane(c, true, kDt);
  FlowParams fp;
  fp.mask_mode = "none";
  const FlowResult fl = computeFlow(l0, l1, cv::Mat(), cv::Mat(), fp);
  const FlowResult fr = computeFlow(r0, r1, cv::Mat(), cv::Mat(), fp);
  const SceneFlowFrame a = planeFrame(c, 0), b = planeFrame(c, kDt);
  const double speed = kVelocity.norm();

  Mesh fwd = planeMesh(c, 0, 1500, 25);
  computePartialSceneFlow(c, a, b, CameraFlow{fl.flow, fl.confidence}, CameraFlow{fr.flow, fr.confidence}, kDt,
                          SceneFlowParams(), &fwd);
  int nf = 0;
  const double ef = medianError(fwd, &nf);
  std::printf("forward: %d / 1500 measured, median velocity error %.4f m/s (%.2f %% of speed)\n", nf, ef, 100 * ef / speed);
  EXPECT_GT(nf, 1200);
  EXPECT_LT(ef, 0.01 * speed);

  // Backward: the vertices of frame b, moved along the flow b -> a (the backward flows that
  // computeFlow returned), dt = -kDt.
  cv::Mat conf_bl = confidenceFromError(forwardBackwardError(fl.backward, fl.flow), fp.fb_sigma, fp.fb_max_error);
  cv::Mat conf_br = confidenceFromError(forwardBackwardError(fr.backward, fr.flow), fp.fb_sigma, fp.fb_max_error);
  Mesh bwd = planeMesh(c, kDt, 1500, 25);
  computePartialSceneFlow(c, b, a, CameraFlow{fl.backward, conf_bl}, CameraFlow{fr.backward, conf_br}, -kDt,
                          SceneFlowParams(), &bwd);
  int nb = 0;
  const double eb = medianError(bwd, &nb);
  std::printf("backward: %d / 1500 measured, median velocity error %.4f m/s (%.2f %% of speed)\n", nb, eb, 100 * eb / speed);
  EXPECT_GT(nb, 1200);
  EXPECT_LT(eb, 0.01 * speed);
}

// Stereo-like depth noise (Gaussian, 0.2 px of disparity, independent per pixel and frame) with
// exact flows: the robust plane fit of the depth windows (depth_fit, default) must cut the
// median velocity error to less than 40 % of that with single-pixel depths (vertices, like
// the stereo stage's, at the noisy depth of their pixel).
TEST(SceneFlow, DepthFitAveragesStereoNoise) {
  const StereoCamera c = makeCamera();
  SceneFlowFrame a = planeFrame(c, 0), b = planeFrame(c, kDt);
  cv::RNG rng(3);
  for (cv::Mat* d : {&a.depth, &b.depth})
    for (int y = 0; y < d->rows; ++y)
      for (int x = 0; x < d->cols; ++x) {
        float& z = d->at<float>(y, x);
        z = static_cast<float>(c.depthFromDisparity(c.disparityFromDepth(z) + rng.gaussian(0.2)));
      }
  a.right_depth.release();
  b.right_depth.release();
  prepareSceneFlowFrame(c, &a);
  prepareSceneFlowFrame(c, &b);
  CameraFlow lf{exactFlow(c, false, 0, kDt), cv::Mat()}, rf{exactFlow(c, true, 0, kDt), cv::Mat()};
  SceneFlowParams fit, single;
  single.depth_fit = false;
  // The noise (0.2 px ~ 2.2 cm at 2 m) must not be mistaken for discontinuities.
  single.discontinuity_threshold = fit.discontinuity_threshold = 0.1;
  single.depth_tolerance = fit.depth_tolerance = 0.1;
  single.max_camera_disagreement = fit.max_camera_disagreement = 0.2;
  // Vertices come from the (noisy) stereo depth too: z of their pixel in the depth of a.
  Mesh m1 = planeMesh(c, 0, 1500, 30);
  for (auto& q : m1.positions) {
    const Eigen::Vector2d px = c.project(q.cast<double>());
    const float z = a.depth.at<float>(static_cast<int>(std::lround(px.y())), static_cast<int>(std::lround(px.x())));
    q = c.unproject(px.x(), px.y(), z).cast<float>();
  }
  Mesh m2 = m1;
  computePartialSceneFlow(c, a, b, lf, rf, kDt, fit, &m1);
  computePartialSceneFlow(c, a, b, lf, rf, kDt, single, &m2);
  int n1 = 0, n2 = 0;
  const double e1 = medianError(m1, &n1), e2 = medianError(m2, &n2);
  std::printf("disparity noise 0.2 px: median velocity error %.4f m/s with depth fit (%d measured), %.4f m/s without (%d)\n",
              e1, n1, e2, n2);
  EXPECT_GT(n1, 1400);
  EXPECT_LT(e1, 0.4 * e2);  // measured 0.067 vs 0.288 m/s
}

TEST(SceneFlow, RejectsBadInput) {
  const StereoCamera c = makeCamera();
  SceneFlowFrame a = planeFrame(c, 0), b = planeFrame(c, kDt);
  CameraFlow lf{exactFlow(c, false, 0, kDt), cv::Mat()};
  Mesh m = planeMesh(c, 0, 10, 30);
  EXPECT_THROW(computePartialSceneFlow(c, a, b, lf, CameraFlow(), 0.0, SceneFlowParams(), &m), std::invalid_argument);
  SceneFlowFrame small;
  small.depth = cv::Mat(10, 10, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(computePartialSceneFlow(c, small, b, lf, CameraFlow(), kDt, SceneFlowParams(), &m), std::invalid_argument);
  // No flow at all: nothing measured, velocities zero, visibility all 0 (sizes match the mesh).
  const SceneFlowStats st = computePartialSceneFlow(c, a, b, CameraFlow(), CameraFlow(), kDt, SceneFlowParams(), &m);
  EXPECT_EQ(st.measured, 0);
  EXPECT_EQ(m.visible.size(), m.positions.size());
  EXPECT_EQ(m.velocities.size(), m.positions.size());
}
