#include "fluid_in_video/synthetic/self_check.h"

#include "fluid_in_video/common/closest_point.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>

namespace fiv {
namespace synthetic {

namespace {

using Eigen::Vector3d;

// Point-to-mesh queries with per-triangle bounding spheres for culling.
class MeshIndex {
 public:
  explicit MeshIndex(const Mesh& mesh) : mesh_(mesh) {
    centres_.reserve(mesh.triangles.size());
    radii_.reserve(mesh.triangles.size());
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Vector3d a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
      const Vector3d m = (a + b + c) / 3.0;
      centres_.push_back(m);
      radii_.push_back(std::max({(a - m).norm(), (b - m).norm(), (c - m).norm()}));
    }
  }
  double query(const Vector3d& p, int* triangle, Vector3d* barycentric) const {
    double best = std::numeric_limits<double>::infinity();
    int best_t = -1;
    Vector3d best_b(1, 0, 0);
    for (std::size_t i = 0; i < centres_.size(); ++i) {
      if ((p - centres_[i]).norm() - radii_[i] >= best) continue;
      const Eigen::Vector3i& t = mesh_.triangles[i];
      Vector3d bary;
      const Vector3d q = closestPointOnTriangle(p, vertex(t[0]), vertex(t[1]), vertex(t[2]), &bary);
      const double d = (p - q).norm();
      if (d < best) { best = d; best_t = static_cast<int>(i); best_b = bary; }
    }
    if (triangle) *triangle = best_t;
    if (barycentric) *barycentric = best_b;
    return best;
  }
  // Calls fn(triangle, barycentric, distance) for every triangle within `radius` of p.
  template <typename Fn>
  void within(const Vector3d& p, double radius, Fn fn) const {
    for (std::size_t i = 0; i < centres_.size(); ++i) {
      if ((p - centres_[i]).norm() - radii_[i] > radius) continue;
      const Eigen::Vector3i& t = mesh_.triangles[i];
      Vector3d bary;
      const double d = (p - closestPointOnTriangle(p, vertex(t[0]), vertex(t[1]), vertex(t[2]), &bary)).norm();
      if (d <= radius) fn(static_cast<int>(i), bary, d);
    }
  }
  Vector3d vertex(int i) const { return mesh_.positions[static_cast<std::size_t>(i)].cast<double>(); }

 private:
  const Mesh& mesh_;
  std::vector<Vector3d> centres_;
  std::vector<double> radii_;
};

cv::Vec3d bilinear(const cv::Mat& rgb, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double a = u - x0, b = v - y0;
  cv::Vec3d out(0, 0, 0);
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const cv::Vec3b& px = rgb.at<cv::Vec3b>(y0 + dy, x0 + dx);
      const double wgt = (dx ? a : 1 - a) * (dy ? b : 1 - b);
      for (int k = 0; k < 3; ++k) out[k] += wgt * px[k];
    }
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

// Largest |d^2 x / dt^2| over the mesh vertices, by central differences at time t.
double maxAcceleration(const SceneRenderer& r, double t) {
  const double h = 1e-3;
  const Mesh a = r.objectMeshAt(t - h), b = r.objectMeshAt(t), c = r.objectMeshAt(t + h);
  double best = 0;
  for (std::size_t i = 0; i < b.positions.size(); ++i) {
    const Vector3d acc = (a.positions[i].cast<double>() - 2.0 * b.positions[i].cast<double>() + c.positions[i].cast<double>()) / (h * h);
    best = std::max(best, acc.norm());
  }
  return best;
}

double vertexAdvectError(const Mesh& now, const Mesh& later, double dt) {
  double e = 0;
  for (std::size_t i = 0; i < now.positions.size(); ++i) {
    const Vector3d pred = now.positions[i].cast<double>() + dt * now.velocities[i].cast<double>();
    e = std::max(e, (later.positions[i].cast<double>() - pred).norm());
  }
  return e;
}

void fail(SelfCheckReport* r, const std::string& what) {
  if (std::find(r->failures.begin(), r->failures.end(), what) == r->failures.end()) r->failures.push_back(what);
}

}  // namespace

double pointToMeshDistance(const Mesh& mesh, const Eigen::Vector3d& p, int* triangle, Eigen::Vector3d* barycentric) {
  return MeshIndex(mesh).query(p, triangle, barycentric);
}

namespace {

// What the checks accumulate over the frames besides the report's own maxima.
struct Totals {
  double obj_depth_sum = 0, advect_sum = 0, flow_sum = 0;
  long obj_depth_n = 0, advect_n = 0, flow_n = 0, nan_flow = 0, object_frame_pixels = 0;
  std::vector<double> colour_err, colour_shift, flow_mag;
  int rejected_velocity = 0, rejected_left_flow = 0, rejected_right_flow = 0;
};

// 1. disparity = fx * B / z, every pixel, both cameras.
void checkDisparity(const StereoCamera& cam, const Frame& f, SelfCheckReport* rep) {
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const double z = f.left_depth.at<float>(y, x), zr = f.right_depth.at<float>(y, x);
      const double e = std::abs(f.left_disparity.at<float>(y, x) - cam.fx * cam.baseline / z);
      const double er = std::abs(f.right_disparity.at<float>(y, x) - cam.fx * cam.baseline / zr);
      rep->disparity_max_error = std::max({rep->disparity_max_error, std::isfinite(e) ? e : 1e9, std::isfinite(er) ? er : 1e9});
    }
}

// 2. background depth lies on the background mesh, which is closed and outward.
void checkBackground(const StereoCamera& cam, const Frame& f, int bg_stride, SelfCheckReport* rep) {
  const MeshIndex bg(f.background_mesh);
  for (int y = bg_stride / 2; y < cam.height; y += bg_stride)
    for (int x = bg_stride / 2; x < cam.width; x += bg_stride) {
      if (f.left_mask.at<std::uint8_t>(y, x)) continue;
      const Vector3d p = cam.unproject(x, y, f.left_depth.at<float>(y, x));
      rep->background_depth_to_mesh_max = std::max(rep->background_depth_to_mesh_max, bg.query(p, nullptr, nullptr));
    }
  if (analyzeTopology(f.background_mesh).watertight() == false || signedVolume(f.background_mesh) <= 0) ++rep->non_watertight_meshes;
}

// 3. stereo colour consistency (noise-free, exposures undone), every pixel whose right neighbourhood sees
//    the same surface (right depth within 1 % of the left depth on both bilinear taps).
void checkStereoColour(const StereoCamera& cam, const SceneParams& sp, const Frame& f, int stride, Totals* tot) {
  const int w = cam.width, h = cam.height;
  cv::Mat inner;
  cv::erode(f.left_mask, inner, cv::Mat(), cv::Point(-1, -1), 2);
  cv::Mat outer;
  cv::dilate(f.left_mask, outer, cv::Mat(), cv::Point(-1, -1), 2);
  for (int y = 1; y < h - 1; y += stride)
    for (int x = 1; x < w - 1; x += stride) {
      // Away from silhouettes (their colours mix object and background over the 2x2 samples).
      if (outer.at<std::uint8_t>(y, x) && !inner.at<std::uint8_t>(y, x)) continue;
      const double z = f.left_depth.at<float>(y, x);
      const double d = f.left_disparity.at<float>(y, x);
      auto sample = [&](double shift, double* err) {
        const double ur = x - d + shift;
        if (ur < 1 || ur > w - 2) return false;
        const int x0 = static_cast<int>(std::floor(ur));
        for (int dx = -1; dx <= 2; ++dx) {
          const double zr = f.right_depth.at<float>(y, x0 + dx);
          if (!(std::abs(zr - z) < 0.01 * z)) return false;
        }
        const cv::Vec3d right = bilinear(f.right_rgb, ur, y);
        const cv::Vec3b& left = f.left_rgb.at<cv::Vec3b>(y, x);
        double e = 0;
        for (int k = 0; k < 3; ++k)
          e += std::abs(left[k] / f.left_exposure - (right[k] - sp.right_offset) / (sp.right_gain * f.right_exposure));
        *err = e / 3.0;
        return true;
      };
      double e0 = 0, e1 = 0;
      if (sample(0.0, &e0) && sample(2.0, &e1)) {
        tot->colour_err.push_back(e0);
        tot->colour_shift.push_back(e1);
      }
    }
}

// 4. static background flow is exactly zero where finite; occluded (NaN) flow on object frames.
void checkBackgroundFlow(const StereoCamera& cam, const Frame& f, SelfCheckReport* rep, Totals* tot) {
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const cv::Vec2f fl = f.left_flow.at<cv::Vec2f>(y, x);
      if (!f.left_mask.at<std::uint8_t>(y, x) && std::isfinite(fl[0]))
        rep->background_flow_max = std::max(rep->background_flow_max, static_cast<double>(std::hypot(fl[0], fl[1])));
      if (!f.background_only) {
        ++tot->object_frame_pixels;
        if (!std::isfinite(fl[0])) ++tot->nan_flow;
      }
    }
}

// 5. object mesh: watertight, velocities second-order consistent with its motion. Returns the
// bound on a point's miss after one frame's advection (m); *next: the mesh one frame later.
double checkObjectMesh(const SceneRenderer& renderer, const SelfCheckParams& params, const Frame& f, double dt,
                       Mesh* next, SelfCheckReport* rep) {
  const Mesh& mesh = f.object_mesh;
  const MeshTopology topo = analyzeTopology(mesh);
  if (!topo.watertight() || signedVolume(mesh) <= 0 || !mesh.hasVelocities()) ++rep->non_watertight_meshes;
  rep->object_components = static_cast<int>(topo.components);
  *next = renderer.objectMeshAt(f.time + dt);
  const Mesh half = renderer.objectMeshAt(f.time + 0.5 * dt);
  const double e_full = vertexAdvectError(mesh, *next, dt), e_half = vertexAdvectError(mesh, half, 0.5 * dt);
  rep->vertex_advect_error = std::max(rep->vertex_advect_error, e_full);
  rep->vertex_advect_error_half = std::max(rep->vertex_advect_error_half, e_half);
  const double ratio = e_half > 1e-12 ? e_full / e_half : 4.0;
  rep->vertex_order_ratio = rep->object_frames_checked == 1 ? ratio : std::min(rep->vertex_order_ratio, ratio);
  // |x(t+dt) - x - v dt| <= 1/2 max|a| dt^2 over [t, t+dt]; a sampled at both ends and the middle, 25 % margin.
  const double a_max = std::max({maxAcceleration(renderer, f.time), maxAcceleration(renderer, f.time + 0.5 * dt),
                                 maxAcceleration(renderer, f.time + dt)});
  const double motion_bound = 1.25 * 0.5 * a_max * dt * dt + 1e-6;
  if (e_full > motion_bound) fail(rep, "mesh vertices moved by velocity*dt miss their next position by more than 1/2 a dt^2");
  rep->advect_bound = std::max(rep->advect_bound, params.tessellation_bound + motion_bound);
  return motion_bound;
}

// 6. per-pixel geometry, velocity, advection and flow, left camera.
void checkLeftPixels(const StereoCamera& cam, const SelfCheckParams& params, const Frame& f, const Mesh& next,
                     double dt, double omega_max, double motion_bound, SelfCheckReport* rep, Totals* tot) {
  const int stride = std::max(1, params.pixel_stride);
  const Mesh& mesh = f.object_mesh;
  const MeshIndex now_index(mesh), next_index(next);
  for (int y = 0; y < cam.height; y += stride)
    for (int x = 0; x < cam.width; x += stride) {
      if (!f.left_mask.at<std::uint8_t>(y, x)) continue;
      const Vector3d p = cam.unproject(x, y, f.left_depth.at<float>(y, x));
      int tri = -1;
      Vector3d bary;
      const double dist = now_index.query(p, &tri, &bary);
      tot->obj_depth_sum += dist;
      ++tot->obj_depth_n;
      rep->object_depth_to_mesh_max = std::max(rep->object_depth_to_mesh_max, dist);
      const cv::Vec3f vp = f.left_velocity.at<cv::Vec3f>(y, x);
      const Vector3d v(vp[0], vp[1], vp[2]);
      const Eigen::Vector3i& t = mesh.triangles[static_cast<std::size_t>(tri)];
      const Vector3d v_mesh = bary[0] * mesh.velocities[t[0]].cast<double>() + bary[1] * mesh.velocities[t[1]].cast<double>() +
                              bary[2] * mesh.velocities[t[2]].cast<double>();
      // Rigid motion: velocity is affine in space, so the mesh interpolant differs from the
      // surface point's velocity by at most omega * (distance to the triangle).
      double verr = (v - v_mesh).norm();
      if (verr > omega_max * dist + 1e-4) {
        // Where parts overlap at a joint the nearest triangle can be the other part's: the
        // pixel's velocity must then match a triangle (of its own part) within the tessellation bound.
        bool matched = false;
        now_index.within(p, params.tessellation_bound, [&](int k, const Vector3d& b, double dk) {
          const Eigen::Vector3i& tk = mesh.triangles[static_cast<std::size_t>(k)];
          const Vector3d vk = b[0] * mesh.velocities[tk[0]].cast<double>() + b[1] * mesh.velocities[tk[1]].cast<double>() +
                              b[2] * mesh.velocities[tk[2]].cast<double>();
          if ((v - vk).norm() <= omega_max * dk + 1e-4) {
            matched = true;
            verr = std::min(verr, (v - vk).norm());
          }
        });
        if (!matched) ++tot->rejected_velocity;
      }
      rep->velocity_vs_mesh_max = std::max(rep->velocity_vs_mesh_max, verr);
      const Vector3d pa = p + dt * v;
      const double da = next_index.query(pa, nullptr, nullptr);
      tot->advect_sum += da;
      ++tot->advect_n;
      rep->advect_to_mesh_max = std::max(rep->advect_to_mesh_max, da);
      const cv::Vec2f fl = f.left_flow.at<cv::Vec2f>(y, x);
      if (std::isfinite(fl[0])) {
        const Eigen::Vector2d target = cam.project(pa);
        const double e = (Eigen::Vector2d(x + fl[0], y + fl[1]) - target).norm();
        // |d project / d p| <= fx/z * sqrt(1 + (x/z)^2 + (y/z)^2)
        const double jac = cam.fx / pa.z() * std::sqrt(1.0 + (pa.x() * pa.x() + pa.y() * pa.y()) / (pa.z() * pa.z()));
        const double bound = jac * motion_bound + 1e-3;
        tot->flow_sum += e;
        ++tot->flow_n;
        rep->left_flow_max_error = std::max(rep->left_flow_max_error, e);
        rep->left_flow_bound = std::max(rep->left_flow_bound, bound);
        if (e > bound) ++tot->rejected_left_flow;
        tot->flow_mag.push_back(std::hypot(fl[0], fl[1]));
      }
    }
}

// Right camera: right depth + right velocity + right flow, the flow test of the left camera.
void checkRightFlow(const StereoCamera& cam, int stride, const Frame& f, double dt, double motion_bound,
                    SelfCheckReport* rep, Totals* tot) {
  for (int y = 0; y < cam.height; y += stride)
    for (int x = 0; x < cam.width; x += stride) {
      if (!f.right_mask.at<std::uint8_t>(y, x)) continue;
      const cv::Vec2f fl = f.right_flow.at<cv::Vec2f>(y, x);
      if (!std::isfinite(fl[0])) continue;
      const double z = f.right_depth.at<float>(y, x);
      const Vector3d p((x - cam.cx_right) * z / cam.fx + cam.baseline, (y - cam.cy) * z / cam.fy, z);
      const cv::Vec3f vp = f.right_velocity.at<cv::Vec3f>(y, x);
      const Vector3d pa = p + dt * Vector3d(vp[0], vp[1], vp[2]);
      const double e = (Eigen::Vector2d(x + fl[0], y + fl[1]) - cam.projectRight(pa)).norm();
      const double xr = pa.x() - cam.baseline;
      const double jac = cam.fx / pa.z() * std::sqrt(1.0 + (xr * xr + pa.y() * pa.y()) / (pa.z() * pa.z()));
      const double bound = jac * motion_bound + 1e-3;
      rep->right_flow_max_error = std::max(rep->right_flow_max_error, e);
      rep->right_flow_bound = std::max(rep->right_flow_bound, bound);
      if (e > bound) ++tot->rejected_right_flow;
    }
}

// The means and the failures once every frame is in.
void finishReport(const SelfCheckParams& params, const SceneParams& sp, Totals* tot, SelfCheckReport* report) {
  SelfCheckReport& rep = *report;
  rep.object_depth_to_mesh_mean = tot->obj_depth_n ? tot->obj_depth_sum / tot->obj_depth_n : 0;
  rep.advect_to_mesh_mean = tot->advect_n ? tot->advect_sum / tot->advect_n : 0;
  rep.left_flow_mean_error = tot->flow_n ? tot->flow_sum / tot->flow_n : 0;
  rep.occluded_flow_fraction =
      tot->object_frame_pixels ? static_cast<double>(tot->nan_flow) / tot->object_frame_pixels : 0;
  rep.object_flow_median = percentile(tot->flow_mag, 0.5);
  const std::vector<double>& colour_err = tot->colour_err;
  rep.colour_samples = static_cast<long>(colour_err.size());
  if (!colour_err.empty()) {
    double s0 = 0, s1 = 0;
    for (std::size_t i = 0; i < colour_err.size(); ++i) { s0 += colour_err[i]; s1 += tot->colour_shift[i]; }
    rep.colour_mean_error = s0 / colour_err.size();
    rep.colour_shifted_mean_error = s1 / colour_err.size();
    rep.colour_p95_error = percentile(colour_err, 0.95);
  }
  if (rep.object_frames_checked == 0) { rep.mask_fraction_min = 0; }

  if (rep.disparity_max_error > 1e-3) fail(&rep, "disparity differs from fx*B/z by more than 1e-3 px");
  if (rep.background_depth_to_mesh_max > 1e-4) fail(&rep, "background depth is off the background mesh by more than 0.1 mm");
  if (rep.object_depth_to_mesh_max > params.tessellation_bound) fail(&rep, "object depth is off the object mesh by more than the tessellation bound");
  if (tot->rejected_velocity) fail(&rep, std::to_string(tot->rejected_velocity) + " pixel velocities disagree with the mesh velocities beyond omega*distance");
  if (rep.colour_samples == 0) fail(&rep, "no pixel was usable for the stereo colour check");
  if (rep.colour_mean_error > params.colour_mean_bound) fail(&rep, "stereo colour mean error above the bound");
  if (rep.colour_samples && rep.colour_shifted_mean_error < 2.0 * rep.colour_mean_error)
    fail(&rep, "stereo colour check does not discriminate a 2 px disparity error");
  if (rep.advect_to_mesh_max > rep.advect_bound && rep.object_frames_checked) fail(&rep, "advected points miss the next mesh by more than the bound");
  if (rep.object_frames_checked && rep.vertex_advect_error > 1e-9 && rep.vertex_order_ratio < 3.0)
    fail(&rep, "vertex velocities are not the time derivative of the motion (advection error not 2nd order)");
  if (tot->rejected_left_flow) fail(&rep, std::to_string(tot->rejected_left_flow) + " left flow vectors disagree with the advected points");
  if (tot->rejected_right_flow) fail(&rep, std::to_string(tot->rejected_right_flow) + " right flow vectors disagree with the advected points");
  if (rep.background_flow_max > 1e-6) fail(&rep, "static background has a non-zero flow");
  if (rep.non_watertight_meshes) fail(&rep, std::to_string(rep.non_watertight_meshes) + " meshes are not watertight/outward/with velocities");
  if (rep.object_frames_checked && sp.speed > 0 && tot->nan_flow == 0) fail(&rep, "no pixel is occluded at t+1 although the objects move");
}

// The checks over a stream of frames: next(&frame) fills the next one, false at the end.
SelfCheckReport runChecks(const SceneRenderer& renderer, const SelfCheckParams& params,
                          const std::function<bool(Frame*)>& next_frame) {
  SelfCheckReport rep;
  const SceneParams& sp = renderer.params();
  const StereoCamera cam = renderer.camera();
  const double dt = 1.0 / sp.fps;
  const double omega_max = params.max_angular_speed * sp.speed;
  const int stride = std::max(1, params.pixel_stride), bg_stride = std::max(1, params.background_pixel_stride);
  Totals tot;
  Frame f;
  while (next_frame(&f)) {
    ++rep.frames_checked;
    checkDisparity(cam, f, &rep);
    const double frac = cv::countNonZero(f.left_mask) / static_cast<double>(cam.width * cam.height);
    checkBackground(cam, f, bg_stride, &rep);
    checkStereoColour(cam, sp, f, stride, &tot);
    checkBackgroundFlow(cam, f, &rep, &tot);
    if (f.background_only) {
      if (!f.object_mesh.empty()) fail(&rep, "a background frame has an object mesh");
      if (cv::countNonZero(f.left_mask) || cv::countNonZero(f.right_mask)) fail(&rep, "a background frame has a non-empty mask");
      continue;
    }
    ++rep.object_frames_checked;
    rep.mask_fraction_min = std::min(rep.mask_fraction_min, frac);
    rep.mask_fraction_max = std::max(rep.mask_fraction_max, frac);
    Mesh next;
    const double motion_bound = checkObjectMesh(renderer, params, f, dt, &next, &rep);
    checkLeftPixels(cam, params, f, next, dt, omega_max, motion_bound, &rep, &tot);
    checkRightFlow(cam, stride, f, dt, motion_bound, &rep, &tot);
  }
  finishReport(params, sp, &tot, &rep);
  return rep;
}

}  // namespace

SelfCheckReport selfCheck(const SceneRenderer& renderer, const SelfCheckParams& params) {
  std::vector<int> frames = params.frames;
  if (frames.empty())
    for (int i = 0; i < renderer.numFrames(); ++i) frames.push_back(i);
  frames.erase(std::remove_if(frames.begin(), frames.end(), [&](int i) { return i < 0 || i >= renderer.numFrames(); }),
               frames.end());
  std::size_t k = 0;
  return runChecks(renderer, params, [&](Frame* f) {
    if (k >= frames.size()) return false;
    *f = renderer.render(frames[k++], false);
    return true;
  });
}

SelfCheckReport selfCheckFrames(const SceneRenderer& renderer, const std::vector<Frame>& frames, const SelfCheckParams& params) {
  std::size_t k = 0;
  return runChecks(renderer, params, [&](Frame* f) {
    if (k >= frames.size()) return false;
    *f = frames[k++];
    return true;
  });
}

std::string SelfCheckReport::summary() const {
  std::ostringstream s;
  s << std::setprecision(4);
  s << "frames checked                      " << frames_checked << " (" << object_frames_checked << " with objects)\n";
  s << "object pixels share (left)          " << mask_fraction_min << " .. " << mask_fraction_max << "\n";
  s << "disparity - fx*B/z, max             " << disparity_max_error << " px\n";
  s << "object depth to object mesh         max " << object_depth_to_mesh_max * 1e3 << " mm, mean " << object_depth_to_mesh_mean * 1e3 << " mm\n";
  s << "background depth to background mesh max " << background_depth_to_mesh_max * 1e3 << " mm\n";
  s << "pixel velocity vs mesh velocity     max " << velocity_vs_mesh_max * 1e3 << " mm/s\n";
  s << "stereo colour |L-(R-o)/g| (noise-free) mean " << colour_mean_error << ", p95 " << colour_p95_error
    << " grey levels over " << colour_samples << " px; 2 px off: mean " << colour_shifted_mean_error << "\n";
  s << "advected points to next mesh        max " << advect_to_mesh_max * 1e3 << " mm, mean " << advect_to_mesh_mean * 1e3
    << " mm (bound " << advect_bound * 1e3 << " mm)\n";
  s << "vertex |x(t+dt)-x-v dt|             " << vertex_advect_error * 1e3 << " mm, at dt/2 " << vertex_advect_error_half * 1e3
    << " mm, ratio " << vertex_order_ratio << " (2nd order: 4)\n";
  s << "left flow vs projected advection    max " << left_flow_max_error << " px, mean " << left_flow_mean_error
    << " px (bound " << left_flow_bound << " px)\n";
  s << "right flow vs projected advection   max " << right_flow_max_error << " px (bound " << right_flow_bound << " px)\n";
  s << "object flow median |flow|           " << object_flow_median << " px/frame\n";
  s << "occluded (NaN) flow share           " << occluded_flow_fraction << "\n";
  s << "background flow where finite, max   " << background_flow_max << " px\n";
  s << "meshes not watertight               " << non_watertight_meshes << " (object components " << object_components << ")\n";
  s << (failures.empty() ? "SELF-CHECK PASSED\n" : "SELF-CHECK FAILED\n");
  for (const std::string& f : failures) s << "  FAIL: " << f << "\n";
  return s.str();
}

}  // namespace synthetic
}  // namespace fiv
