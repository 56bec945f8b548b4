// Velocity completion scored per part on closed ground-truth meshes (issue 4): the vertices a
// camera sees are measured with their true velocities, the rest are completed, and the error
// of the hidden ones is collected per part (= connected component of the true mesh: the
// synthetic walker's torso, head, arms and legs; two_objects' crate and ball). Shared by
// test_velocity_completion (unit test with a bound) and fiv_completion_eval (mode "parts").
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/completion/velocity_completion.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fiv {
namespace completion_test {

// A vertex is seen by a camera when it projects inside that camera's object mask and its depth
// is within tol_abs + tol_rel * z of the depth map at the nearest pixel (pixel centres at
// integer coordinates). Right-camera depth is z in the right frame, which equals the left z
// (rectified pair, pure x translation). right_depth empty: left camera only.
inline std::vector<std::uint8_t> cameraVisible(const Mesh& m, const StereoCamera& cam, const cv::Mat& left_depth,
                                               const cv::Mat& left_mask, const cv::Mat& right_depth, const cv::Mat& right_mask,
                                               double tol_abs = 0.01, double tol_rel = 0.01) {
  std::vector<std::uint8_t> vis(m.numVertices(), 0);
  auto seen = [&](const Eigen::Vector2d& uv, double z, const cv::Mat& depth, const cv::Mat& mask) {
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (depth.empty() || u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return false;
    if (!mask.empty() && !mask.at<std::uint8_t>(v, u)) return false;
    const float d = depth.at<float>(v, u);
    return std::isfinite(d) && std::abs(z - d) <= tol_abs + tol_rel * z;
  };
  for (std::size_t i = 0; i < m.numVertices(); ++i) {
    const Eigen::Vector3d p = m.positions[i].cast<double>();
    if (!(p.z() > 0)) continue;
    vis[i] = seen(cam.project(p), p.z(), left_depth, left_mask) || seen(cam.projectRight(p), p.z(), right_depth, right_mask);
  }
  return vis;
}

// The true meshes have one closed component per rigid part, and a rigid component is completed
// exactly (its rigid fit is the answer), so scoring them as they are tests little. The
// reconstructed surfaces the completion stage sees fuse touching parts into one component; to
// score that case on the truth, joinParts adds an edge (as a degenerate triangle a-b-b) from
// every vertex to the nearest vertex of each other part within radius, which makes the
// articulated figure one connected mesh with its joints, as in the hinge test.
inline Mesh joinParts(const Mesh& m, const std::vector<int>& part, float radius, std::size_t* joints = nullptr) {
  Mesh out = m;
  const float r2 = radius * radius;
  int parts = 0;
  for (int p : part) parts = std::max(parts, p + 1);
  std::size_t added = 0;
  std::vector<float> best(parts);
  std::vector<int> arg(parts);
  for (std::size_t a = 0; a < m.numVertices(); ++a) {
    std::fill(best.begin(), best.end(), r2);
    std::fill(arg.begin(), arg.end(), -1);
    for (std::size_t b = 0; b < m.numVertices(); ++b) {
      if (part[b] == part[a]) continue;
      const float d = (m.positions[b] - m.positions[a]).squaredNorm();
      if (d < best[part[b]]) { best[part[b]] = d; arg[part[b]] = static_cast<int>(b); }
    }
    for (int p = 0; p < parts; ++p)
      if (arg[p] >= 0) { out.triangles.emplace_back(static_cast<int>(a), arg[p], arg[p]); ++added; }
  }
  if (joints) *joints = added;
  return out;
}

// Accumulates hidden-vertex velocity errors (% of the frame's peak true speed) per part over a
// sequence of frames of the same mesh topology. The previous frame's completed velocities are
// the fallback (velocity of a part nobody sees, and the CG start), as in the completion stage.
class PartVelocityEvaluator {
 public:
  explicit PartVelocityEvaluator(const completion::VelocityCompletionParams& params = completion::VelocityCompletionParams())
      : params_(params) {}

  // truth: the mesh to complete, with true velocities; part: the part of each vertex.
  completion::VelocityCompletionResult addFrame(const Mesh& truth, const std::vector<int>& part,
                                                const std::vector<std::uint8_t>& measured) {
    int parts = 0;
    for (int p : part) parts = std::max(parts, p + 1);
    if (static_cast<int>(err_.size()) < parts) {
      err_.resize(parts);
      measured_.resize(parts, 0);
      unmeasured_frames_.resize(parts, 0);
    }
    if (prev_.size() != truth.numVertices()) prev_.clear();
    completion::VelocityCompletionResult r = completion::completeVelocities(truth, measured, truth.velocities, prev_, params_);
    if (!r.error.empty()) return r;
    double peak = 0;
    for (const auto& v : truth.velocities) peak = std::max(peak, static_cast<double>(v.norm()));
    std::vector<std::size_t> seen(parts, 0);
    for (std::size_t i = 0; i < truth.numVertices(); ++i) {
      if (measured[i]) { ++seen[part[i]]; continue; }
      if (peak > 0) err_[part[i]].push_back(100.0 * (r.velocities[i] - truth.velocities[i]).norm() / peak);
    }
    for (int p = 0; p < parts; ++p) {
      measured_[p] += seen[p];
      if (seen[p] == 0) ++unmeasured_frames_[p];
    }
    ++frames_;
    max_iterations_ = std::max(max_iterations_, r.iterations);
    prev_ = r.velocities;
    return r;
  }

  int parts() const { return static_cast<int>(err_.size()); }
  int frames() const { return frames_; }
  int maxIterations() const { return max_iterations_; }
  std::size_t hidden(int p) const { return err_[p].size(); }        // hidden vertex-frames
  std::size_t measured(int p) const { return measured_[p]; }        // measured vertex-frames
  int unmeasuredFrames(int p) const { return unmeasured_frames_[p]; }  // frames with no measured vertex
  double quantile(int p, double q) const {                          // % of peak speed
    if (err_[p].empty()) return 0.0;
    std::vector<double> e = err_[p];
    const std::size_t k = std::min(e.size() - 1, static_cast<std::size_t>(q * e.size()));
    std::nth_element(e.begin(), e.begin() + k, e.end());
    return e[k];
  }
  double median(int p) const { return quantile(p, 0.5); }

 private:
  completion::VelocityCompletionParams params_;
  std::vector<Eigen::Vector3f> prev_;
  std::vector<std::vector<double>> err_;
  std::vector<std::size_t> measured_;
  std::vector<int> unmeasured_frames_;
  int frames_ = 0, max_iterations_ = 0;
};

}  // namespace completion_test
}  // namespace fiv
