// Partial scene flow: optical flow of each camera lifted to 3D with the depth maps (§4.1).
#include "fluid_in_video/flow/scene_flow.h"

#include "fluid_in_video/flow/optical_flow.h"

#include <Eigen/Cholesky>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace fiv {
namespace flow {

std::string SceneFlowParams::validate() const {
  if (!use_left && !use_right) return "at least one of use_left / use_right must be true";
  if (!(depth_tolerance > 0)) return "depth_tolerance must be > 0 (fraction of depth)";
  if (!(discontinuity_threshold > 0)) return "discontinuity_threshold must be > 0 (fraction of depth)";
  if (discontinuity_radius < 0 || discontinuity_radius > 20) return "discontinuity_radius must be in [0, 20] pixels";
  if (depth_fit && discontinuity_radius < 1) return "depth_fit needs discontinuity_radius >= 1";
  if (max_outlier_fraction < 0 || max_outlier_fraction >= 1) return "max_outlier_fraction must be in [0, 1)";
  if (min_confidence < 0 || min_confidence > 1) return "min_confidence must be in [0, 1]";
  if (!(max_camera_disagreement > 0)) return "max_camera_disagreement must be > 0 m";
  if (!(max_speed > 0)) return "max_speed must be > 0 m/s";
  return "";
}

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

bool validDepth(float z) { return std::isfinite(z) && z > 0; }

// Depth range check in a window around (x, y) (rounded): true when every pixel of the window
// is inside the image, valid, and max - min <= threshold * z_ref.
bool smoothDepth(const cv::Mat& depth, double x, double y, int r, double threshold, double z_ref) {
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  if (cx - r < 0 || cy - r < 0 || cx + r >= depth.cols || cy + r >= depth.rows) return false;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (int yy = cy - r; yy <= cy + r; ++yy) {
    const float* d = depth.ptr<float>(yy);
    for (int xx = cx - r; xx <= cx + r; ++xx) {
      if (!validDepth(d[xx])) return false;
      lo = std::min(lo, d[xx]);
      hi = std::max(hi, d[xx]);
    }
  }
  return hi - lo <= threshold * z_ref;
}

// Robust local plane fit of the depth in the (2r+1)^2 window around the rounded (x, y):
// pixels within threshold * median of the window median are inliers; false (a depth
// discontinuity or a hole) when the window leaves the image or more than max_outlier_fraction
// of it is invalid or outlying. *z = the least-squares plane z = c0 + c1 dx + c2 dy through the
// inliers evaluated at the sub-pixel (x, y): exact on planes, averages stereo noise.
bool fitDepth(const cv::Mat& depth, double x, double y, int r, double threshold, double max_outlier_fraction,
              float* z) {
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  if (cx - r < 0 || cy - r < 0 || cx + r >= depth.cols || cy + r >= depth.rows) return false;
  float vals[41 * 41];
  int n = 0;
  const int total = (2 * r + 1) * (2 * r + 1);
  for (int yy = cy - r; yy <= cy + r; ++yy) {
    const float* d = depth.ptr<float>(yy);
    for (int xx = cx - r; xx <= cx + r; ++xx)
      if (validDepth(d[xx])) vals[n++] = d[xx];
  }
  const int max_out = static_cast<int>(std::floor(max_outlier_fraction * total + 1e-9));
  if (total - n > max_out || n < 3) return false;
  std::nth_element(vals, vals + n / 2, vals + n);
  const double med = vals[n / 2];
  // The normal equations of (1, dx, dy): the six distinct sums of row row^T and of row z, each
  // in the order of the pixels (the same numbers as the full 3x3 outer products).
  double s_dx = 0, s_dy = 0, s_xx = 0, s_xy = 0, s_yy = 0, s_z = 0, s_xz = 0, s_yz = 0;
  int inliers = 0;
  const double limit = threshold * med;
  for (int yy = cy - r; yy <= cy + r; ++yy) {
    const float* d = depth.ptr<float>(yy);
    const double dy = yy - y;
    for (int xx = cx - r; xx <= cx + r; ++xx) {
      if (!validDepth(d[xx]) || std::fabs(d[xx] - med) > limit) continue;
      const double dx = xx - x, z = d[xx];
      s_dx += dx, s_dy += dy;
      s_xx += dx * dx, s_xy += dx * dy, s_yy += dy * dy;
      s_z += z, s_xz += dx * z, s_yz += dy * z;
      ++inliers;
    }
  }
  if (total - inliers > max_out || inliers < 3) return false;
  Eigen::Matrix3d A;
  A << inliers, s_dx, s_dy, s_dx, s_xx, s_xy, s_dy, s_xy, s_yy;
  const Eigen::Vector3d b(s_z, s_xz, s_yz);
  const Eigen::Vector3d c = A.ldlt().solve(b);
  if (!std::isfinite(c[0]) || c[0] <= 0) return false;
  *z = static_cast<float>(c[0]);
  return true;
}

bool inMask(const cv::Mat& mask, double x, double y) {
  if (mask.empty()) return true;
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  if (ix < 0 || iy < 0 || ix >= mask.cols || iy >= mask.rows) return false;
  return mask.at<std::uint8_t>(iy, ix) != 0;
}

enum class Outcome { kMeasured, kNotVisible, kDiscontinuity, kConfidence };

// One camera's prediction of the vertex position at b. `right` selects the camera model.
// One camera's prediction of the vertex displacement a -> b. `right` selects the camera model.
Outcome predict(const StereoCamera& cam, bool right, const Eigen::Vector3d& p, const cv::Mat& depth_a,
                const cv::Mat& depth_b, const cv::Mat& mask_b, const CameraFlow& cf,
                const SceneFlowParams& prm, Eigen::Vector3d* displacement, double* weight) {
  const Eigen::Vector2d x = right ? cam.projectRight(p) : cam.project(p);
  const int ix = static_cast<int>(std::lround(x.x())), iy = static_cast<int>(std::lround(x.y()));
  if (ix < 0 || iy < 0 || ix >= depth_a.cols || iy >= depth_a.rows) return Outcome::kNotVisible;
  const float za = depth_a.at<float>(iy, ix);
  // Occluded in this camera (something nearer) or not reconstructed there.
  if (!validDepth(za) || std::fabs(za - p.z()) > prm.depth_tolerance * p.z()) return Outcome::kNotVisible;
  const int r = prm.discontinuity_radius;
  double z_start = p.z();  // depth of the vertex at a along this camera's ray
  if (prm.depth_fit) {
    float zf;
    if (!fitDepth(depth_a, x.x(), x.y(), r, prm.discontinuity_threshold, prm.max_outlier_fraction, &zf))
      return Outcome::kDiscontinuity;
    z_start = zf;
  } else if (!smoothDepth(depth_a, x.x(), x.y(), r, prm.discontinuity_threshold, p.z())) {
    return Outcome::kDiscontinuity;
  }
  float f[2];
  if (!sampleBilinear(cf.flow, x.x(), x.y(), f)) return Outcome::kConfidence;
  double conf = 1.0;
  if (!cf.confidence.empty()) {
    float c;
    if (!sampleBilinear(cf.confidence, x.x(), x.y(), &c)) return Outcome::kConfidence;
    conf = c;
  }
  if (conf < prm.min_confidence || conf <= 0) return Outcome::kConfidence;
  const double xb = x.x() + f[0], yb = x.y() + f[1];
  if (!inMask(mask_b, xb, yb)) return Outcome::kConfidence;
  float zb;
  if (prm.depth_fit) {
    if (!fitDepth(depth_b, xb, yb, r, prm.discontinuity_threshold, prm.max_outlier_fraction, &zb))
      return Outcome::kDiscontinuity;
  } else {
    if (!sampleBilinear(depth_b, xb, yb, &zb) || !validDepth(zb)) return Outcome::kDiscontinuity;
    if (!smoothDepth(depth_b, xb, yb, r, prm.discontinuity_threshold, zb)) return Outcome::kDiscontinuity;
  }
  const double cx = right ? cam.cx_right : cam.cx, bx = right ? cam.baseline : 0.0;
  const Eigen::Vector3d p_b((xb - cx) * zb / cam.fx + bx, (yb - cam.cy) * zb / cam.fy, zb);
  // Start point: the vertex itself, or (depth_fit) the same camera ray at the fitted depth of a,
  // so that the depth noise of a and b enters the displacement the same way.
  const Eigen::Vector3d p_a = prm.depth_fit
      ? Eigen::Vector3d((x.x() - cx) * z_start / cam.fx + bx, (x.y() - cam.cy) * z_start / cam.fy, z_start)
      : p;
  *displacement = p_b - p_a;
  *weight = conf;
  return Outcome::kMeasured;
}

}  // namespace

cv::Mat warpDepthToRight(const StereoCamera& camera, const cv::Mat& left_depth) {
  cv::Mat right(left_depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (int y = 0; y < left_depth.rows; ++y) {
    const float* d = left_depth.ptr<float>(y);
    float* r = right.ptr<float>(y);
    for (int x = 0; x < left_depth.cols; ++x) {
      if (!validDepth(d[x])) continue;
      const double xr = x - camera.disparityFromDepth(d[x]);
      // Splat to the two pixels around the sub-pixel target: no one-pixel cracks on slanted
      // surfaces; the z-buffer keeps the nearest surface.
      const int x0 = static_cast<int>(std::floor(xr));
      for (int xx = x0; xx <= x0 + 1; ++xx)
        if (xx >= 0 && xx < right.cols && d[x] < r[xx]) r[xx] = d[x];
    }
    for (int x = 0; x < right.cols; ++x)
      if (!std::isfinite(r[x])) r[x] = kNaN;
  }
  return right;
}

void prepareSceneFlowFrame(const StereoCamera& camera, SceneFlowFrame* frame) {
  if (frame->right_depth.empty() && !frame->depth.empty()) frame->right_depth = warpDepthToRight(camera, frame->depth);
}

SceneFlowStats computePartialSceneFlow(const StereoCamera& cam, const SceneFlowFrame& a, const SceneFlowFrame& b,
                                       const CameraFlow& left, const CameraFlow& right, double dt,
                                       const SceneFlowParams& prm, Mesh* mesh) {
  const std::string problem = prm.validate();
  if (!problem.empty()) throw std::invalid_argument("computePartialSceneFlow: " + problem);
  if (!(std::fabs(dt) > 0) || !std::isfinite(dt)) throw std::invalid_argument("computePartialSceneFlow: dt must be non-zero");
  const cv::Size size(cam.width, cam.height);
  auto check = [&](const cv::Mat& m, int type, const char* what, bool optional) {
    if (m.empty() && optional) return;
    if (m.size() != size || m.type() != type)
      throw std::invalid_argument(std::string("computePartialSceneFlow: ") + what + " has the wrong size or type");
  };
  check(a.depth, CV_32FC1, "depth of a", false);
  check(b.depth, CV_32FC1, "depth of b", false);
  check(b.left_mask, CV_8UC1, "left mask of b", true);
  check(b.right_mask, CV_8UC1, "right mask of b", true);
  const bool use_left = prm.use_left && !left.flow.empty();
  const bool use_right = prm.use_right && !right.flow.empty();
  if (use_left) { check(left.flow, CV_32FC2, "left flow", false); check(left.confidence, CV_32FC1, "left confidence", true); }
  if (use_right) {
    check(right.flow, CV_32FC2, "right flow", false);
    check(right.confidence, CV_32FC1, "right confidence", true);
    check(a.right_depth, CV_32FC1, "right depth of a (prepareSceneFlowFrame)", false);
    check(b.right_depth, CV_32FC1, "right depth of b (prepareSceneFlowFrame)", false);
  }

  SceneFlowStats st;
  const std::size_t n = mesh->positions.size();
  st.vertices = static_cast<int>(n);
  mesh->velocities.assign(n, Eigen::Vector3f::Zero());
  mesh->visible.assign(n, 0);
  // Each vertex on its own (both cores through OpenCV's pool), its outcome tallied after in order.
  enum Tally : std::uint8_t { kNotVisible, kDiscontinuity, kConfidence, kDisagreement, kBoth, kLeftOnly, kRightOnly };
  std::vector<std::uint8_t> tally(n, kNotVisible);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const Eigen::Vector3d p = mesh->positions[i].cast<double>();
      if (!(p.z() > 0) || !p.allFinite()) continue;
      Eigen::Vector3d pl = Eigen::Vector3d::Zero(), pr = Eigen::Vector3d::Zero();  // displacements
      double wl = 0, wr = 0;
      Outcome ol = Outcome::kNotVisible, orr = Outcome::kNotVisible;
      if (use_left) ol = predict(cam, false, p, a.depth, b.depth, b.left_mask, left, prm, &pl, &wl);
      if (use_right) orr = predict(cam, true, p, a.right_depth, b.right_depth, b.right_mask, right, prm, &pr, &wr);
      const bool ml = ol == Outcome::kMeasured, mr = orr == Outcome::kMeasured;
      if (!ml && !mr) {
        if (ol == Outcome::kDiscontinuity || orr == Outcome::kDiscontinuity) tally[i] = kDiscontinuity;
        else if (ol == Outcome::kConfidence || orr == Outcome::kConfidence) tally[i] = kConfidence;
        continue;
      }
      if (ml && mr && (pl - pr).norm() > prm.max_camera_disagreement) { tally[i] = kDisagreement; continue; }
      const Eigen::Vector3d disp = ((ml ? wl : 0.0) * pl + (mr ? wr : 0.0) * pr) / ((ml ? wl : 0.0) + (mr ? wr : 0.0));
      const Eigen::Vector3d v = disp / dt;
      if (v.norm() > prm.max_speed) { tally[i] = kDisagreement; continue; }
      mesh->velocities[i] = v.cast<float>();
      mesh->visible[i] = 1;
      tally[i] = ml && mr ? kBoth : ml ? kLeftOnly : kRightOnly;
    }
  });
  for (const std::uint8_t t : tally) {
    switch (t) {
      case kNotVisible: ++st.rejected_not_visible; break;
      case kDiscontinuity: ++st.rejected_discontinuity; break;
      case kConfidence: ++st.rejected_confidence; break;
      case kDisagreement: ++st.rejected_disagreement; break;
      default:
        ++st.measured;
        if (t == kBoth) ++st.measured_both;
        else if (t == kLeftOnly) ++st.measured_left_only;
        else ++st.measured_right_only;
    }
  }
  return st;
}

}  // namespace flow
}  // namespace fiv
