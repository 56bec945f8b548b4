// fiv_make_bag --uncalibrated's rectification (uncalibrated_rectify.h) on a synthetic pair with a
// known calibration: the right camera turned by a known rotation (so the raw pair is not
// rectified), the true correspondence of every background pixel known from the ground-truth
// disparity. Bounds (issue 19): rectified rows agree within 0.5 px, depth within 5 %.
#include "fluid_in_video/synthetic/scene.h"
#include "fluid_in_video/video/uncalibrated_rectify.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

struct Measured {
  double vertical_p95 = 0, depth_median = 0, depth_p95 = 0;
  size_t points = 0;
};

// The rectification estimated from `n` background pairs of the scene, the right image turned by
// (yaw, pitch, roll) degrees, scored on every 6th background pixel seen by both cameras.
Measured run(double yaw, double pitch, double roll, int n, fiv::video::UncalibratedRectification* out) {
  fiv::synthetic::SceneParams sp;
  sp.background_frames = n;
  sp.frames = 1;
  const fiv::synthetic::SceneRenderer scene(sp);
  const double f = sp.fx, w = sp.width, h = sp.height;
  const cv::Matx33d K(f, 0, 0.5 * (w - 1), 0, f, 0.5 * (h - 1), 0, 0, 1);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw * M_PI / 180, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch * M_PI / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(roll * M_PI / 180, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  cv::Matx33d Rc;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rc(r, c) = R(r, c);
  const cv::Matx33d H_turn = K * Rc * K.inv();  // rectified right pixel -> raw right pixel
  std::vector<cv::Mat> left, right;
  fiv::synthetic::Frame first;
  for (int i = 0; i < n; ++i) {
    fiv::synthetic::Frame fr = scene.render(i);
    cv::Mat raw_right;
    cv::warpPerspective(fr.right_rgb, raw_right, cv::Mat(H_turn), fr.right_rgb.size());
    left.push_back(fr.left_rgb);
    right.push_back(raw_right);
    if (i == 0) first = fr;
  }
  fiv::video::UncalibratedParams p;
  p.hfov_deg = 2.0 * std::atan(0.5 * w / f) * 180.0 / M_PI;
  p.baseline = sp.baseline;
  std::string error;
  Measured m;
  if (!fiv::video::estimateUncalibratedRectification(left, right, p, out, &error)) {
    ADD_FAILURE() << error;
    return m;
  }
  std::vector<double> vertical, depth_err;
  for (int y = 0; y < sp.height; y += 6)
    for (int x = 0; x < sp.width; x += 6) {
      const float d = first.left_disparity.at<float>(y, x), z = first.left_depth.at<float>(y, x);
      if (!(d > 0) || !(z > 0)) continue;
      const cv::Point2d raw_r = apply(H_turn, cv::Point2d(x - d, y));
      if (raw_r.x < 0 || raw_r.y < 0 || raw_r.x > w - 1 || raw_r.y > h - 1) continue;  // not seen on the right
      const cv::Point2d l = apply(out->H_left, cv::Point2d(x, y)), r = apply(out->H_right, raw_r);
      vertical.push_back(std::abs(l.y - r.y));
      const double z_est = out->focal * out->baseline / (l.x - r.x);
      depth_err.push_back(std::abs(z_est - z) / z);
    }
  m.points = vertical.size();
  m.vertical_p95 = percentile(vertical, 0.95);
  m.depth_median = percentile(depth_err, 0.5);
  m.depth_p95 = percentile(depth_err, 0.95);
  return m;
}

}  // namespace

TEST(Uncalibrated, TurnedRightCameraRectifiedRowsAndDepth) {
  fiv::video::UncalibratedRectification r;
  const Measured m = run(1.5, -1.0, 0.5, 3, &r);
  ASSERT_GT(m.points, 1000u);
  EXPECT_GT(r.inliers, 200);
  EXPECT_LT(m.vertical_p95, 0.5) << "95th percentile of the rectified row difference (px)";
  EXPECT_LT(m.depth_p95, 0.05) << "95th percentile of the relative depth error";
  RecordProperty("vertical_p95_px", std::to_string(m.vertical_p95));
  RecordProperty("depth_median", std::to_string(m.depth_median));
  RecordProperty("depth_p95", std::to_string(m.depth_p95));
  std::printf("turned right camera: %d inliers of %d matches (disparity rms %.3f px on them), rows p95 %.3f px, depth error median %.2f %% p95 %.2f %% "
              "(%zu background pixels)\n", r.inliers, r.matches, r.disparity_rms, m.vertical_p95, 100 * m.depth_median, 100 * m.depth_p95,
              m.points);
}

TEST(Uncalibrated, StrongerToeInAndTilt) {
  fiv::video::UncalibratedRectification r;
  const Measured m = run(-4.0, 2.0, -1.5, 2, &r);
  ASSERT_GT(m.points, 800u);
  EXPECT_LT(m.vertical_p95, 0.5);
  EXPECT_LT(m.depth_p95, 0.05);
  std::printf("toe-in 4 deg: rows p95 %.3f px, depth error median %.2f %% p95 %.2f %%\n", m.vertical_p95,
              100 * m.depth_median, 100 * m.depth_p95);
}

TEST(Uncalibrated, RejectsBadInput) {
  fiv::video::UncalibratedParams p;
  fiv::video::UncalibratedRectification r;
  std::string error;
  const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_FALSE(fiv::video::estimateUncalibratedRectification({flat}, {flat}, p, &r, &error));  // no baseline
  EXPECT_NE(error.find("baseline"), std::string::npos) << error;
  p.baseline = 0.1;
  EXPECT_FALSE(fiv::video::estimateUncalibratedRectification({flat}, {flat}, p, &r, &error));  // no texture
  EXPECT_NE(error.find("matches"), std::string::npos) << error;
  EXPECT_FALSE(fiv::video::estimateUncalibratedRectification({flat}, {}, p, &r, &error));
}
