#include "fluid_in_video/completion/hull_velocity.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace fiv {
namespace completion {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

cv::Mat rvecOf(const CalibratedCamera& c) {
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(c.R), rvec);
  return rvec;
}

// Triangle z-buffer of the mesh in one camera (depth = camera z, distorted pixel coordinates,
// linear inside a triangle).
cv::Mat1f depthBuffer(const Mesh& mesh, const std::vector<cv::Point2f>& px, const std::vector<float>& depth, int w, int h) {
  cv::Mat1f zb(h, w, std::numeric_limits<float>::infinity());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const cv::Point2f a = px[t[0]], b = px[t[1]], c = px[t[2]];
    if (!(depth[t[0]] > 0 && depth[t[1]] > 0 && depth[t[2]] > 0)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
    const float den = (b.y - c.y) * (a.x - c.x) + (c.x - b.x) * (a.y - c.y);
    if (std::abs(den) < 1e-9f || x1 - x0 > 200 || y1 - y0 > 200) continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const float l0 = ((b.y - c.y) * (x - c.x) + (c.x - b.x) * (y - c.y)) / den;
        const float l1 = ((c.y - a.y) * (x - c.x) + (a.x - c.x) * (y - c.y)) / den;
        const float l2 = 1.f - l0 - l1;
        if (l0 < -1e-3f || l1 < -1e-3f || l2 < -1e-3f) continue;
        const float z = l0 * depth[t[0]] + l1 * depth[t[1]] + l2 * depth[t[2]];
        if (z < zb(y, x)) zb(y, x) = z;
      }
  }
  return zb;
}
}  // namespace

std::string HullVelocityParams::validate() const {
  std::ostringstream err;
  std::string e;
  if (!(e = flow.validate()).empty()) err << "flow: " << e;
  else if (!(e = velocity.validate()).empty()) err << "velocity: " << e;
  else if (!(min_confidence >= 0 && min_confidence <= 1)) err << "min_confidence must be in [0, 1]";
  else if (!(min_facing >= -1 && min_facing < 1)) err << "min_facing must be in [-1, 1)";
  else if (!(depth_tolerance > 0)) err << "depth_tolerance must be > 0";
  else if (!(max_speed > 0)) err << "max_speed must be > 0";
  else if (!(march_step > 0 && march_step <= 1)) err << "march_step must be in (0, 1]";
  return err.str();
}

HullVelocityResult hullVelocities(const Mesh& mesh, const VoxelGrid& other, const std::vector<CalibratedCamera>& cameras,
                                  const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& other_images,
                                  const std::vector<cv::Mat>& silhouettes, const std::vector<cv::Mat>& other_silhouettes,
                                  double dt, const HullVelocityParams& params) {
  const Clock::time_point t0 = Clock::now();
  HullVelocityResult res;
  const std::size_t n = mesh.positions.size();
  res.velocities.assign(n, Eigen::Vector3f::Zero());
  res.measured.assign(n, 0);
  std::ostringstream err, note;
  const std::string pe = params.validate();
  const std::size_t nc = cameras.size();
  if (!pe.empty()) err << "bad parameters: " << pe;
  else if (n == 0 || mesh.triangles.empty()) err << "empty hull mesh";
  else if (!(std::abs(dt) > 0) || !std::isfinite(dt)) err << "dt must be finite and non-zero (got " << dt << ")";
  else if (other.data.size() != other.size() || other.size() == 0 || !(other.voxel_size > 0)) err << "the other frame's occupancy grid is empty";
  else if (nc == 0 || images.size() != nc || other_images.size() != nc || silhouettes.size() != nc || other_silhouettes.size() != nc)
    err << nc << " cameras but " << images.size() << "/" << other_images.size() << " images and " << silhouettes.size() << "/"
        << other_silhouettes.size() << " silhouettes";
  if (!err.str().empty()) { res.error = err.str(); return res; }
  Mesh m = mesh;
  if (!m.hasNormals()) computeVertexNormals(&m);

  std::vector<std::vector<Eigen::Vector3f>> estimates(n);
  res.seen_per_camera.assign(nc, 0);
  const float h = other.voxel_size;
  for (std::size_t c = 0; c < nc; ++c) {
    const CalibratedCamera& cam = cameras[c];
    const cv::Mat &I0 = images[c], &I1 = other_images[c];
    if (I0.empty() || I1.empty() || I0.size() != I1.size() || I0.type() != I1.type() || I0.cols != cam.width ||
        I0.rows != cam.height) {
      note << "camera " << c << ": images missing or not " << cam.width << "x" << cam.height << ", skipped; ";
      continue;
    }
    const cv::Mat& S0 = silhouettes[c];
    const cv::Mat& S1 = other_silhouettes[c];
    const bool masks_ok = !S0.empty() && !S1.empty() && S0.size() == I0.size() && S1.size() == I0.size() &&
                          S0.type() == CV_8UC1 && S1.type() == CV_8UC1;
    if (!masks_ok) note << "camera " << c << ": silhouettes missing, flow unmasked; ";
    const Clock::time_point tf = Clock::now();
    flow::FlowResult fr;
    try {
      fr = flow::computeFlow(I0, I1, masks_ok ? S0 : cv::Mat(), masks_ok ? S1 : cv::Mat(), params.flow);
    } catch (const std::exception& e) {
      note << "camera " << c << ": flow failed (" << e.what() << "); ";
      continue;
    }
    res.ms_flow += msSince(tf);
    // Project the vertices (distortion included) and build the z-buffer.
    std::vector<cv::Point3f> pts(n);
    std::vector<float> depth(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f& p = m.positions[i];
      pts[i] = cv::Point3f(p.x(), p.y(), p.z());
      const cv::Vec3d pc = cam.R * cv::Vec3d(p.x(), p.y(), p.z()) + cam.t;
      depth[i] = static_cast<float>(pc[2]);
    }
    std::vector<cv::Point2f> px;
    const cv::Mat rvec = rvecOf(cam);
    cv::projectPoints(pts, rvec, cv::Mat(cam.t), cv::Mat(cam.K), cam.distortion, px);
    const cv::Mat1f zb = depthBuffer(m, px, depth, cam.width, cam.height);
    const Eigen::Vector3d centre = cam.centre();
    // Visible vertices: their pixel, p' = p + flow, undistorted to rays at once.
    std::vector<std::size_t> ids;
    std::vector<cv::Point2f> moved;
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2f q = px[i];
      const int u = static_cast<int>(std::lround(q.x)), v = static_cast<int>(std::lround(q.y));
      if (u < 0 || v < 0 || u >= cam.width || v >= cam.height || !(depth[i] > 0)) continue;
      const Eigen::Vector3d to_cam = (centre - m.positions[i].cast<double>()).normalized();
      if (m.normals[i].cast<double>().dot(to_cam) < params.min_facing) continue;
      float zmin = zb(v, u);
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu >= 0 && vv >= 0 && uu < cam.width && vv < cam.height) zmin = std::min(zmin, zb(vv, uu));
        }
      if (depth[i] > zmin + params.depth_tolerance * h) continue;
      ++res.seen_per_camera[c];
      float f[2], conf = 1.f;
      if (!flow::sampleBilinear(fr.flow, q.x, q.y, f)) continue;
      if (!fr.confidence.empty() && (!flow::sampleBilinear(fr.confidence, q.x, q.y, &conf) || conf < params.min_confidence)) continue;
      ids.push_back(i);
      moved.emplace_back(q.x + f[0], q.y + f[1]);
    }
    if (ids.empty()) continue;
    std::vector<cv::Point2f> norm;
    cv::undistortPoints(moved, norm, cv::Mat(cam.K), cam.distortion);
    const double span = std::abs(dt) * params.max_speed;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::size_t i = ids[k];
      const cv::Vec3d dw = cam.R.t() * cv::Vec3d(norm[k].x, norm[k].y, 1.0);
      const Eigen::Vector3d dir = Eigen::Vector3d(dw[0], dw[1], dw[2]).normalized();
      // The vertex's distance along its own ray; march the moved ray around it into the other hull.
      const double r0 = (m.positions[i].cast<double>() - centre).norm();
      const double step = params.march_step * h;
      double prev_r = std::max(1e-3, r0 - span);
      float prev_v = other.sample((centre + prev_r * dir).cast<float>());
      if (prev_v >= 0.5f) continue;  // already inside at the start: ambiguous
      bool found = false;
      Eigen::Vector3d hit;
      for (double r = prev_r + step; r <= r0 + span; r += step) {
        const float val = other.sample((centre + r * dir).cast<float>());
        if (val >= 0.5f) {
          const double a = (0.5 - prev_v) / std::max(1e-6, static_cast<double>(val - prev_v));
          hit = centre + (prev_r + a * (r - prev_r)) * dir;
          found = true;
          break;
        }
        prev_r = r;
        prev_v = val;
      }
      if (!found) continue;
      const Eigen::Vector3f vel = ((hit - m.positions[i].cast<double>()) / dt).cast<float>();
      if (vel.allFinite() && vel.norm() <= params.max_speed) estimates[i].push_back(vel);
    }
  }
  std::vector<Eigen::Vector3f> measured_v(n, Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<Eigen::Vector3f>& e = estimates[i];
    if (e.empty()) continue;
    for (int a = 0; a < 3; ++a) {
      std::vector<float> comp;
      for (const auto& v : e) comp.push_back(v[a]);
      std::nth_element(comp.begin(), comp.begin() + comp.size() / 2, comp.end());
      measured_v[i][a] = comp[comp.size() / 2];
    }
    res.measured[i] = 1;
    ++res.measured_vertices;
  }
  if (res.measured_vertices == 0) {
    res.error = "no hull vertex got a velocity from the flow (" + note.str() + ")";
    res.ms_total = msSince(t0);
    return res;
  }
  res.completion = completeVelocities(m, res.measured, measured_v, std::vector<Eigen::Vector3f>(), params.velocity);
  if (!res.completion.error.empty()) {
    note << "velocity completion failed (" << res.completion.error << "): measured vertices only; ";
    res.velocities = measured_v;
  } else {
    res.velocities = std::move(res.completion.velocities);
    res.completion.velocities.clear();
  }
  res.note = note.str();
  res.ms_total = msSince(t0);
  return res;
}

}  // namespace completion
}  // namespace fiv
