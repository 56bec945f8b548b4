#include "fluid_in_video/completion/surface_completion.h"

#include "poisson_multigrid.h"

#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace fiv {
namespace completion {

void OrientedPoints::append(const OrientedPoints& other) {
  const bool w = !weights.empty() || !other.weights.empty();
  if (w && weights.empty()) weights.assign(points.size(), 1.f);
  points.insert(points.end(), other.points.begin(), other.points.end());
  normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  if (w) {
    if (other.weights.empty()) weights.insert(weights.end(), other.points.size(), 1.f);
    else weights.insert(weights.end(), other.weights.begin(), other.weights.end());
  }
}

std::string ViewingLineParams::validate() const {
  std::ostringstream err;
  if (contour_step < 1) err << "contour_step must be >= 1 (got " << contour_step << ")";
  else if (!(depth_fraction >= 0)) err << "depth_fraction must be >= 0 (got " << depth_fraction << ")";
  else if (max_samples < 1) err << "max_samples must be >= 1 (got " << max_samples << ")";
  else if (!(spacing_scale > 0)) err << "spacing_scale must be > 0 (got " << spacing_scale << ")";
  else if (!(first_offset >= 0)) err << "first_offset must be >= 0 (got " << first_offset << ")";
  else if (depth_search_px < 0) err << "depth_search_px must be >= 0 (got " << depth_search_px << ")";
  else if (!(weight >= 0)) err << "weight must be >= 0 (got " << weight << ")";
  else if (!(crease_probe_fraction > 0 && crease_probe_fraction < 0.5)) err << "crease_probe_fraction must be in (0, 0.5)";
  else if (!(crease_max_bend_deg >= 0)) err << "crease_max_bend_deg must be >= 0";
  else if (!(crease_min_angle_deg >= 0 && crease_min_angle_deg < 90)) err << "crease_min_angle_deg must be in [0, 90)";
  else if (!(crease_length_factor > 0)) err << "crease_length_factor must be > 0";
  else if (!(symmetry_min_iou >= 0 && symmetry_min_iou <= 1)) err << "symmetry_min_iou must be in [0, 1]";
  else if (!(symmetry_weight >= 0)) err << "symmetry_weight must be >= 0";
  else if (!(symmetry_min_behind >= 0)) err << "symmetry_min_behind must be >= 0";
  return err.str();
}

std::string PoissonParams::validate() const {
  std::ostringstream err;
  if (resolution < 8 || resolution > 512) err << "resolution must be in [8, 512] (got " << resolution << ")";
  else if (!(padding > 0)) err << "padding must be > 0 (got " << padding << ")";
  else if (!(hidden_depth >= 0)) err << "hidden_depth must be >= 0 (got " << hidden_depth << ")";
  else if (!(screening >= 0)) err << "screening must be >= 0 (got " << screening << ")";
  else if (!(cg_tolerance > 0 && cg_tolerance < 1)) err << "cg_tolerance must be in (0, 1) (got " << cg_tolerance << ")";
  else if (cg_max_iterations < 1) err << "cg_max_iterations must be >= 1";
  else if (coarse_levels < 0 || (resolution >> coarse_levels) < 8) err << "coarse_levels leaves fewer than 8 cells (got " << coarse_levels << ")";
  else if (min_points < 4) err << "min_points must be >= 4 (got " << min_points << ")";
  else if (!(planarity_ratio >= 0)) err << "planarity_ratio must be >= 0";
  else if (threads < 0 || threads > 64) err << "threads must be in [0, 64] (got " << threads << ")";
  return err.str();
}

// ---------------------------------------------------------------------------------------------
namespace {

// One sampled contour pixel's viewing line (first pass of viewingLinePoints, shared with
// symmetryPoints): geometry, local half-width and the crease decision.
struct Line {
  Eigen::Vector3d dir, rhat, n3, pc;  // ray (z = 1), unit ray, outward normal perpendicular to it, contour point
  double zc = 0, length = 0, phi = 0, bend = 0;  // bend: signed, inner chord's angle minus outer chord's (probed only)
  double radius_m = 0;                  // local silhouette half-width, metres at the contour depth
  bool crease = false;
  bool probed = false;                  // p1, p2: visible points at 1 and 2 probe distances inward
  Eigen::Vector3d p1 = Eigen::Vector3d::Zero(), p2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre_cam = Eigen::Vector3d::Zero();  // camera centre of the line
  Eigen::Vector3d line_dir = Eigen::Vector3d::Zero(), line_normal = Eigen::Vector3d::Zero();  // the line actually sampled (crease: along the hidden face)
};
struct ContourLines {
  std::vector<cv::Point> contour;
  std::vector<Line> lines;
};
struct SilhouetteLines {
  std::vector<ContourLines> contours;
  cv::Mat1f depth;  // nearest visible depth per pixel (inf: none)
};

SilhouetteLines contourLines(const cv::Mat& mask, const StereoCamera& camera, bool right,
                             const std::vector<Eigen::Vector3f>& visible, const ViewingLineParams& params) {
  SilhouetteLines out;
  if (mask.empty() || mask.type() != CV_8UC1 || visible.empty() || !camera.valid() || !params.validate().empty()) return out;
  if (cv::countNonZero(mask) == 0) return out;
  const int w = mask.cols, h = mask.rows;
  const double cx = right ? camera.cx_right : camera.cx;
  const double ox = right ? camera.baseline : 0.0;  // camera centre x in the left frame
  // Nearest visible depth per pixel.
  cv::Mat1f depth(h, w, std::numeric_limits<float>::infinity());
  for (const Eigen::Vector3f& p : visible) {
    if (!p.allFinite() || p.z() <= 0.f) continue;
    const int u = static_cast<int>(std::lround(camera.fx * (p.x() - ox) / p.z() + cx));
    const int v = static_cast<int>(std::lround(camera.fy * p.y() / p.z() + camera.cy));
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    depth(v, u) = std::min(depth(v, u), p.z());
  }
  cv::Mat1b invalid(h, w);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) invalid(v, u) = std::isfinite(depth(v, u)) ? 0 : 255;
  out.depth = depth;
  if (cv::countNonZero(invalid) == w * h) return out;
  cv::Mat dist, labels;
  cv::distanceTransform(invalid, dist, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  std::unordered_map<int, float> label_depth;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (!invalid(v, u)) label_depth[labels.at<int>(v, u)] = depth(v, u);

  cv::Mat1f inside_dist;
  cv::distanceTransform(mask != 0, inside_dist, cv::DIST_L2, cv::DIST_MASK_5);
  std::vector<std::vector<cv::Point>> contours;
  cv::Mat work = mask.clone();
  cv::findContours(work, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  auto isFg = [&](double u, double v) {
    const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
    return iu >= 0 && iv >= 0 && iu < w && iv < h && mask.at<std::uint8_t>(iv, iu) != 0;
  };
  for (const std::vector<cv::Point>& c : contours) {
    const int n = static_cast<int>(c.size());
    if (n < 5) continue;
    // First pass: the geometry of every sampled contour pixel's line (and its crease figures).
    out.contours.emplace_back();
    out.contours.back().contour = c;
    std::vector<Line>& lines = out.contours.back().lines;
    for (int k = 0; k < n; k += params.contour_step) {
      const cv::Point& q = c[k];
      // The image border cuts the object there: not an occluding contour, no viewing line.
      if (q.x <= 0 || q.y <= 0 || q.x >= w - 1 || q.y >= h - 1) continue;
      if (dist.at<float>(q.y, q.x) > params.depth_search_px) continue;
      const auto it = label_depth.find(labels.at<int>(q.y, q.x));
      if (it == label_depth.end()) continue;
      Line L;
      L.zc = it->second;
      const cv::Point t = c[(k + 2) % n] - c[(k - 2 + n) % n];
      Eigen::Vector2d m(t.y, -t.x);
      if (m.norm() == 0) continue;
      m.normalize();
      const bool out_plus = !isFg(q.x + 2 * m.x(), q.y + 2 * m.y());
      const bool out_minus = !isFg(q.x - 2 * m.x(), q.y - 2 * m.y());
      if (out_plus == out_minus) continue;  // thin or ambiguous contour piece
      if (!out_plus) m = -m;
      L.dir = Eigen::Vector3d((q.x - cx) / camera.fx, (q.y - camera.cy) / camera.fy, 1.0);
      L.rhat = L.dir.normalized();
      L.n3 = Eigen::Vector3d(m.x() / camera.fx, m.y() / camera.fy, 0.0);
      L.n3 -= L.n3.dot(L.rhat) * L.rhat;
      if (L.n3.norm() == 0) continue;
      L.n3.normalize();
      // Local half-width: walk inward until the distance transform stops climbing.
      double radius_px = 1.0;
      for (int step = 1; step < std::max(w, h); ++step) {
        const int iu = static_cast<int>(std::lround(q.x - step * m.x())), iv = static_cast<int>(std::lround(q.y - step * m.y()));
        if (iu < 0 || iv < 0 || iu >= w || iv >= h) break;
        const double d = inside_dist(iv, iu);
        if (d < radius_px - 1.0) break;
        radius_px = std::max(radius_px, d);
      }
      L.radius_m = radius_px * L.zc / camera.fx;
      L.length = params.depth_fraction * L.radius_m;
      const Eigen::Vector3d centre(ox, 0, 0);
      L.pc = centre + L.zc * L.dir;
      L.centre_cam = centre;
      if (params.crease_prior) {
        const double probe = std::max(2.0, params.crease_probe_fraction * radius_px);
        auto visibleAt = [&](double d_px, Eigen::Vector3d* out_p) {
          const int iu = static_cast<int>(std::lround(q.x - d_px * m.x())), iv = static_cast<int>(std::lround(q.y - d_px * m.y()));
          if (iu < 0 || iv < 0 || iu >= w || iv >= h || !isFg(iu, iv) || dist.at<float>(iv, iu) > 1.5f) return false;
          const auto jt = label_depth.find(labels.at<int>(iv, iu));
          if (jt == label_depth.end()) return false;
          *out_p = centre + jt->second * Eigen::Vector3d((iu - cx) / camera.fx, (iv - camera.cy) / camera.fy, 1.0);
          return true;
        };
        Eigen::Vector3d p1, p2;
        if (2 * probe < radius_px && visibleAt(probe, &p1) && visibleAt(2 * probe, &p2)) {
          const Eigen::Vector3d u = -L.n3;  // inward, perpendicular to the ray
          // Angle of a chord (outer -> inner) from the ray towards the camera: 0 grazing, pi/2 face-on.
          auto angle = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
            const Eigen::Vector3d ch = b - a;
            return std::atan2(ch.dot(u), -ch.dot(L.rhat));
          };
          L.phi = angle(L.pc, p2);
          L.bend = angle(p1, p2) - angle(L.pc, p1);
          L.probed = true;
          L.p1 = p1;
          L.p2 = p2;
        }
      }
      lines.push_back(L);
    }
    // Second pass: a crease where the median bend of the neighbouring lines (+-3 samples along
    // the contour) is small: a single straight-looking chord pair on a round body is noise.
    const int nl = static_cast<int>(lines.size());
    for (int li = 0; li < nl; ++li) {
      Line& L = lines[li];
      Eigen::Vector3d line_dir = L.rhat, line_normal = L.n3;
      double length = L.length;
      bool crease = false;
      if (params.crease_prior && L.probed) {
        std::vector<double> bends, phis;
        for (int d = -3; d <= 3; ++d) {
          const Line& N = lines[(li + d + nl) % nl];
          if (N.probed) { bends.push_back(N.bend); phis.push_back(N.phi); }
        }
        std::nth_element(bends.begin(), bends.begin() + bends.size() / 2, bends.end());
        std::nth_element(phis.begin(), phis.begin() + phis.size() / 2, phis.end());
        // The median of the signed bends: depth noise adds to each |bend| but averages out of the sign.
        const double bend = std::abs(bends[bends.size() / 2]), phi = phis[phis.size() / 2];
        if (bends.size() >= 4 && phi >= params.crease_min_angle_deg * M_PI / 180.0 && phi <= M_PI / 2 + 0.2 &&
            bend <= params.crease_max_bend_deg * M_PI / 180.0) {
          const double ph = std::min(phi, M_PI / 2);
          const Eigen::Vector3d u = -L.n3;
          line_dir = (std::sin(ph) * L.rhat + std::cos(ph) * u).normalized();
          line_normal = (std::cos(ph) * L.rhat - std::sin(ph) * u).normalized();
          length *= params.crease_length_factor;
          crease = true;
        }
      }
      L.crease = crease;
      L.line_dir = line_dir;
      L.line_normal = line_normal;
      L.length = length;
    }
  }
  return out;
}

}  // namespace

OrientedPoints viewingLinePoints(const cv::Mat& mask, const StereoCamera& camera, bool right,
                                 const std::vector<Eigen::Vector3f>& visible, const ViewingLineParams& params) {
  OrientedPoints out;
  const SilhouetteLines sl = contourLines(mask, camera, right, visible, params);
  const double ox = right ? camera.baseline : 0.0;  // camera centre x in the left frame
  for (const ContourLines& cl : sl.contours) {
    for (const Line& L : cl.lines) {
      const bool crease = L.crease;
      const Eigen::Vector3d& line_dir = L.line_dir;
      const Eigen::Vector3d& line_normal = L.line_normal;
      const double length = L.length;
      double spacing = params.contour_step * L.zc / camera.fx * params.spacing_scale;
      int samples = static_cast<int>(std::floor(length / spacing - params.first_offset)) + 1;
      if (samples > params.max_samples) {
        samples = params.max_samples;
        spacing = length / (params.max_samples - 1 + params.first_offset);
      }
      for (int si = 0; si < samples; ++si) {
        const double t = (params.first_offset + si) * spacing;
        const Eigen::Vector3d p = crease ? Eigen::Vector3d(L.pc + t * line_dir) : Eigen::Vector3d(Eigen::Vector3d(ox, 0, 0) + (L.zc + t) * L.dir);
        out.points.push_back(p.cast<float>());
        out.normals.push_back(line_normal.cast<float>());
        out.weights.push_back(static_cast<float>(params.weight));
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
OrientedPoints symmetryPoints(const cv::Mat& mask, const StereoCamera& camera, const OrientedPoints& visible,
                              const ViewingLineParams& params, std::vector<SymmetryInfo>* info) {
  OrientedPoints out;
  if (info) info->clear();
  if (visible.normals.size() != visible.points.size()) return out;
  const SilhouetteLines sl = contourLines(mask, camera, false, visible.points, params);
  if (sl.contours.empty()) return out;
  const int w = mask.cols, h = mask.rows;
  auto pixel = [&](const Eigen::Vector3f& p, int* u, int* v) {
    if (!p.allFinite() || p.z() <= 0.f) return false;
    *u = static_cast<int>(std::lround(camera.fx * p.x() / p.z() + camera.cx));
    *v = static_cast<int>(std::lround(camera.fy * p.y() / p.z() + camera.cy));
    return *u >= 0 && *v >= 0 && *u < w && *v < h;
  };
  for (const ContourLines& cl : sl.contours) {
    if (cl.lines.size() < 8) continue;
    // The silhouette region of this contour (its filled polygon within the mask).
    cv::Mat1b region = cv::Mat1b::zeros(h, w);
    cv::drawContours(region, std::vector<std::vector<cv::Point>>{cl.contour}, 0, cv::Scalar(255), cv::FILLED);
    region &= mask;
    const cv::Moments mo = cv::moments(region, true);
    if (mo.m00 < 50) continue;
    const double uc = mo.m10 / mo.m00, vc = mo.m01 / mo.m00;
    // Point symmetry of the silhouette about its centroid: IoU with its 180-degree rotation.
    long area = 0, inter = 0;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (!region(v, u)) continue;
        ++area;
        const int ru = static_cast<int>(std::lround(2 * uc - u)), rv = static_cast<int>(std::lround(2 * vc - v));
        if (ru >= 0 && rv >= 0 && ru < w && rv < h && region(rv, ru)) ++inter;
      }
    SymmetryInfo si;
    si.iou = area > 0 ? static_cast<double>(inter) / (2.0 * area - inter) : 0.0;
    // Centre c = t * d on the ray d through the silhouette centroid. Its depth: the reflection of
    // the visible surface must lie behind it (a reflected point in front of the visible depth
    // at its pixel contradicts the view), which bounds t from below; for a box the bound is
    // exact (its silhouette-making edges reflect onto each other at the contour). The smallest t
    // with few contradicting points (kContradictShare within kContradictTol), searched in kStep
    // steps from the rim's mean depth. A smooth rim of local radius rho at depth z leaves a margin: the sphere
    // it grazes is centred rho^2 / z behind it, so the mean of that over the smooth rim lines is
    // added (0 for crease lines).
    Eigen::Vector3d rim = Eigen::Vector3d::Zero();
    double smooth_corr = 0;
    for (const Line& L : cl.lines) {
      rim += L.pc;
      si.crease_fraction += L.crease ? 1.0 / cl.lines.size() : 0.0;
      smooth_corr += (L.crease ? 0.0 : L.radius_m * L.radius_m / L.zc) / cl.lines.size();
    }
    rim /= static_cast<double>(cl.lines.size());
    si.rim_depth = rim.z();
    const Eigen::Vector3f d((uc - camera.cx) / camera.fx, (vc - camera.cy) / camera.fy, 1.f);
    std::vector<std::size_t> inside;
    for (std::size_t i = 0; i < visible.size(); ++i) {
      int u, v;
      if (pixel(visible.points[i], &u, &v) && region(v, u)) inside.push_back(i);
    }
    if (inside.size() < 20) continue;
    const std::size_t stride = std::max<std::size_t>(1, inside.size() / 1500);
    double max_radius = 0;
    for (const Line& L : cl.lines) max_radius = std::max(max_radius, L.radius_m);
    constexpr float kContradictTol = 0.01f;     // m
    constexpr double kContradictShare = 0.02;   // of the reflected points
    constexpr double kStep = 0.002;             // m
    double t = rim.z();
    for (; t < rim.z() + 3.0 * max_radius; t += kStep) {
      const Eigen::Vector3f c = static_cast<float>(t) * d;
      std::size_t n = 0, bad = 0;
      for (std::size_t k = 0; k < inside.size(); k += stride) {
        const Eigen::Vector3f q = 2.f * c - visible.points[inside[k]];
        int qu, qv;
        if (!pixel(q, &qu, &qv)) continue;
        ++n;
        const float front = sl.depth(qv, qu);
        if (std::isfinite(front) && q.z() < front - kContradictTol) ++bad;
      }
      if (n > 0 && bad <= kContradictShare * n) break;
    }
    si.bound_depth = t;
    // Smooth rim lines: the circle tangent to the contour ray through the two probed visible
    // points (in the plane of the ray and the inward contour normal) is the local osculating
    // circle; for a sphere its centre is the sphere's. Used on a smooth body (few crease lines:
    // on a box's faces seen at grazing angles the circles are meaningless, docs/completion.md)
    // or where the view does not bound the centre (below), when enough rim lines give a circle
    // no larger than twice the local half-width: the median of their centre depths, if deeper
    // than the bound.
    std::vector<double> fit_z;
    for (const Line& L : cl.lines) {
      if (L.crease || !L.probed) continue;
      const Eigen::Vector3d u = -L.n3;
      const double s1 = (L.p1 - L.centre_cam).dot(L.rhat), t1 = (L.p1 - L.centre_cam).dot(u);
      const double s2 = (L.p2 - L.centre_cam).dot(L.rhat), t2 = (L.p2 - L.centre_cam).dot(u);
      if (!(t1 > 1e-4 && t2 > t1)) continue;
      const double k = t2 / t1;
      const double qa = 1 - k, qb = -2 * (s2 - s1 * k), qc = s2 * s2 + t2 * t2 - k * (s1 * s1 + t1 * t1);
      double s0;
      if (std::abs(qa) < 1e-12) { if (std::abs(qb) < 1e-12) continue; s0 = -qc / qb; }
      else {
        const double disc = qb * qb - 4 * qa * qc;
        if (disc < 0) continue;
        const double r1 = (-qb + std::sqrt(disc)) / (2 * qa), r2 = (-qb - std::sqrt(disc)) / (2 * qa);
        s0 = std::max(r1, r2);  // the rim (tangent point) lies behind the probed front points
      }
      const double R = ((s1 - s0) * (s1 - s0) + t1 * t1) / (2 * t1);
      if (!(R > 0 && R < 2 * L.radius_m)) continue;
      fit_z.push_back((L.centre_cam + s0 * L.rhat + R * u).z());
    }
    si.smooth_fits = fit_z.size();
    double depth = t + smooth_corr;
    // The view bounds the centre only when reflecting about the rim itself contradicts it (a
    // box); a round body's reflection about its rim lies behind the view anyway (the bound stays
    // within the smooth rim's own margin, a step or two of stereo noise), so there the circles
    // are the only depth evidence, also when its rim looks creased on stereo depth.
    const bool view_bounds = t > rim.z() + smooth_corr;
    if ((si.crease_fraction < 0.25 || !view_bounds) && fit_z.size() >= 0.3 * cl.lines.size()) {
      std::nth_element(fit_z.begin(), fit_z.begin() + fit_z.size() / 2, fit_z.end());
      si.fit_depth = fit_z[fit_z.size() / 2];
      depth = std::max(t, si.fit_depth);
    }
    const Eigen::Vector3f centre = static_cast<float>(depth) * d;
    si.centre = centre;
    if (si.iou < params.symmetry_min_iou) {
      if (info) info->push_back(si);
      continue;
    }
    for (std::size_t i = 0; i < visible.size(); ++i) {
      int u, v;
      if (!pixel(visible.points[i], &u, &v) || !region(v, u)) continue;
      const Eigen::Vector3f q = 2.f * centre - visible.points[i];
      int qu, qv;
      if (!pixel(q, &qu, &qv) || !mask.at<std::uint8_t>(qv, qu)) continue;  // outside the silhouette: not this body
      const float front = sl.depth(qv, qu);
      if (std::isfinite(front) && q.z() < front + static_cast<float>(params.symmetry_min_behind)) continue;  // not hidden
      out.points.push_back(q);
      out.normals.push_back(-visible.normals[i]);
      out.weights.push_back(static_cast<float>(params.symmetry_weight * (visible.weights.empty() ? 1.0 : visible.weights[i])));
      ++si.points;
    }
    if (info) info->push_back(si);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
namespace {

struct Level {
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  float h = 0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(dims.x()) *
           (static_cast<std::size_t>(y) + static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(z));
  }
  std::size_t size() const { return static_cast<std::size_t>(dims.x()) * dims.y() * dims.z(); }
  bool border(int x, int y, int z) const {
    return x == 0 || y == 0 || z == 0 || x == dims.x() - 1 || y == dims.y() - 1 || z == dims.z() - 1;
  }
};

// Trilinear stencil of a point: 8 node indices and weights (all nodes inside the grid).
struct Stencil { std::size_t idx[8]; float w[8]; };

bool stencilOf(const Level& L, const Eigen::Vector3f& p, Stencil* s) {
  const Eigen::Vector3f g = (p - L.origin) / L.h;
  const int x = static_cast<int>(std::floor(g.x())), y = static_cast<int>(std::floor(g.y())),
            z = static_cast<int>(std::floor(g.z()));
  if (x < 0 || y < 0 || z < 0 || x + 1 >= L.dims.x() || y + 1 >= L.dims.y() || z + 1 >= L.dims.z()) return false;
  const float fx = g.x() - x, fy = g.y() - y, fz = g.z() - z;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    s->idx[c] = L.index(x + dx, y + dy, z + dz);
    s->w[c] = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
  }
  return true;
}

// One level of the screened Poisson problem, matrix-free.
struct Problem {
  Level L;
  std::vector<Stencil> st;
  std::vector<double> sw;   // screening weight per sample (0 when unscreened)
  std::vector<char> fixed;  // border nodes (chi = 0)
  std::vector<double> diag;

  void apply(const std::vector<double>& x, std::vector<double>* y) const {
    const int nx = L.dims.x(), ny = L.dims.y(), nz = L.dims.z();
    const std::size_t sx = 1, sy = nx, sz = static_cast<std::size_t>(nx) * ny;
    y->assign(x.size(), 0.0);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t p = L.index(i, j, k);
          if (fixed[p]) continue;
          // Graph Laplacian over grid edges; fixed neighbours hold 0 (they drop from the product).
          double acc = 0.0;
          int deg = 0;
          auto nb = [&](std::size_t q) { ++deg; if (!fixed[q]) acc -= x[q]; };
          nb(p - sx); nb(p + sx); nb(p - sy); nb(p + sy); nb(p - sz); nb(p + sz);
          (*y)[p] = deg * x[p] + acc;
        }
    for (std::size_t s = 0; s < st.size(); ++s) {
      if (sw[s] == 0.0) continue;
      double v = 0.0;
      for (int c = 0; c < 8; ++c) v += st[s].w[c] * x[st[s].idx[c]];
      v *= sw[s];
      for (int c = 0; c < 8; ++c) if (!fixed[st[s].idx[c]]) (*y)[st[s].idx[c]] += st[s].w[c] * v;
    }
  }
};

// Jacobi-preconditioned CG on the free nodes. Returns iterations; *rel gets |r|/|b|.
int solveCG(const Problem& P, const std::vector<double>& b, std::vector<double>* x, double tol, int max_it, double* rel) {
  const std::size_t n = b.size();
  std::vector<double> r(n), z(n), p(n), Ap(n);
  P.apply(*x, &Ap);
  double bnorm = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = P.fixed[i] ? 0.0 : b[i] - Ap[i];
    bnorm += b[i] * b[i];
  }
  bnorm = std::sqrt(bnorm);
  if (bnorm == 0.0) { *rel = 0.0; return 0; }
  double rz = 0.0, rr = 0.0;
  for (std::size_t i = 0; i < n; ++i) { z[i] = P.fixed[i] ? 0.0 : r[i] / P.diag[i]; p[i] = z[i]; rz += r[i] * z[i]; rr += r[i] * r[i]; }
  int it = 0;
  for (; it < max_it && std::sqrt(rr) > tol * bnorm; ++it) {
    P.apply(p, &Ap);
    double pAp = 0.0;
    for (std::size_t i = 0; i < n; ++i) if (!P.fixed[i]) pAp += p[i] * Ap[i];
    if (pAp <= 0.0) break;
    const double alpha = rz / pAp;
    double rz_new = 0.0;
    rr = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (P.fixed[i]) continue;
      (*x)[i] += alpha * p[i];
      r[i] -= alpha * Ap[i];
      z[i] = r[i] / P.diag[i];
      rz_new += r[i] * z[i];
      rr += r[i] * r[i];
    }
    const double beta = rz_new / rz;
    rz = rz_new;
    for (std::size_t i = 0; i < n; ++i) if (!P.fixed[i]) p[i] = z[i] + beta * p[i];
  }
  *rel = std::sqrt(rr) / bnorm;
  return it;
}

}  // namespace

namespace {

// Degenerate input (the reason, or empty); *mean gets the points' mean when usable.
std::string poissonInputError(const OrientedPoints& input, const PoissonParams& params, Eigen::Vector3d* mean) {
  std::ostringstream err;
  const std::size_t n = input.points.size();
  const std::string perr = params.validate();
  if (!perr.empty()) err << "bad parameters: " << perr;
  else if (input.normals.size() != n) err << input.normals.size() << " normals for " << n << " points";
  else if (!input.weights.empty() && input.weights.size() != n) err << input.weights.size() << " weights for " << n << " points";
  else if (n < params.min_points) err << "only " << n << " oriented points (need " << params.min_points << ")";
  if (!err.str().empty()) return err.str();
  for (std::size_t i = 0; i < n; ++i) {
    if (!input.points[i].allFinite()) { err << "point " << i << " is not finite"; break; }
    if (!input.normals[i].allFinite() || input.normals[i].norm() < 1e-6f) { err << "normal " << i << " is not finite or zero"; break; }
    if (!input.weights.empty() && !(input.weights[i] >= 0.f && std::isfinite(input.weights[i]))) { err << "weight " << i << " is negative or not finite"; break; }
  }
  if (!err.str().empty()) return err.str();
  *mean = Eigen::Vector3d::Zero();
  for (const auto& p : input.points) *mean += p.cast<double>();
  *mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : input.points) { const Eigen::Vector3d d = p.cast<double>() - *mean; cov += d * d.transpose(); }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov / static_cast<double>(n));
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
  if (ev(2) <= 0.0) err << "all points coincide";
  else if (std::sqrt(ev(0) / ev(2)) < params.planarity_ratio) err << "points are coplanar (extent ratio " << std::sqrt(ev(0) / ev(2)) << "): no volume to enclose";
  return err.str();
}

// Domain: bounding box, extended away from the camera for the hidden side, then padded.
void poissonDomain(const OrientedPoints& input, const Eigen::Vector3d& mean, const Eigen::Vector3f& camera_centre,
                   const PoissonParams& params, Eigen::Vector3f* lo_out, Eigen::Vector3f* hi_out) {
  Eigen::Vector3f lo = input.points[0], hi = input.points[0];
  for (const auto& p : input.points) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  const float size = (hi - lo).maxCoeff();
  Eigen::Vector3f view = (mean.cast<float>() - camera_centre);
  if (view.norm() > 0) view.normalize();
  const Eigen::Vector3f hidden = static_cast<float>(params.hidden_depth) * size * view;
  for (int k = 0; k < 3; ++k) { if (hidden[k] > 0) hi[k] += hidden[k]; else lo[k] += hidden[k]; }
  const float pad = static_cast<float>(params.padding) * size;
  *lo_out = lo.array() - pad;
  *hi_out = hi.array() + pad;
}

// Buffers of one solve, kept per thread between solves (fresh ones cost their page faults on
// every frame: a 72-cell grid has ~230k nodes).
struct PoissonWorkspace {
  std::vector<double> sample_w, b, x, chi_prev;
  std::vector<int> cell_count;
  std::vector<std::size_t> cell;
  std::vector<Eigen::Vector3d> V;
  internal::ScreenedPoissonSolver multigrid;
};

// Right-hand side of one level: the splatted normal field V = -sum n_i a_i delta / h^3 (chi = 1
// inside), integrated along the grid edges; *sample_w gets each sample's area / h^2 (its weight
// over the number of samples in its cell).
void poissonRhs(const OrientedPoints& input, const Problem& P, PoissonWorkspace* ws) {
  const Level& L = P.L;
  const std::size_t n = input.points.size(), N = L.size();
  ws->cell_count.assign(N, 0);
  ws->cell.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    ws->cell[i] = P.st[i].idx[0];
    ++ws->cell_count[ws->cell[i]];
  }
  ws->sample_w.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double wgt = input.weights.empty() ? 1.0 : input.weights[i];
    ws->sample_w[i] = wgt / ws->cell_count[ws->cell[i]];
  }
  std::vector<Eigen::Vector3d>& V = ws->V;
  V.assign(N, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d nrm = -input.normals[i].cast<double>().normalized() * ws->sample_w[i] / L.h;  // a_i/h^3 = sample_w/h
    for (int c = 0; c < 8; ++c) V[P.st[i].idx[c]] += P.st[i].w[c] * nrm;
  }
  std::vector<double>& b = ws->b;
  b.assign(N, 0.0);
  const std::size_t strides[3] = {1, static_cast<std::size_t>(L.dims.x()), static_cast<std::size_t>(L.dims.x()) * L.dims.y()};
  for (int k = 0; k < L.dims.z(); ++k)
    for (int j = 0; j < L.dims.y(); ++j)
      for (int i = 0; i < L.dims.x(); ++i) {
        const std::size_t p = L.index(i, j, k);
        const int c3[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          if (c3[a] + 1 >= L.dims[a]) continue;
          const std::size_t q = p + strides[a];
          const double ve = 0.5 * (V[p][a] + V[q][a]) * L.h;  // (chi_q - chi_p) ~ h V
          b[q] += ve;
          b[p] -= ve;
        }
      }
}

// x = the coarser level's solution, trilinearly (0 on the border).
void prolongSolution(const Level& prev, const std::vector<double>& chi_prev, const Level& L, std::vector<double>* x) {
  x->assign(L.size(), 0.0);
  for (int k = 1; k + 1 < L.dims.z(); ++k)
    for (int j = 1; j + 1 < L.dims.y(); ++j)
      for (int i = 1; i + 1 < L.dims.x(); ++i) {
        Stencil s;
        if (!stencilOf(prev, L.origin + L.h * Eigen::Vector3f(i, j, k), &s)) continue;
        double v = 0.0;
        for (int c = 0; c < 8; ++c) v += s.w[c] * chi_prev[s.idx[c]];
        (*x)[L.index(i, j, k)] = v;
      }
}

}  // namespace

PoissonResult solvePoissonIndicator(const OrientedPoints& input, const Eigen::Vector3f& camera_centre,
                                    const PoissonParams& params) {
  PoissonResult res;
  Eigen::Vector3d mean;
  res.error = poissonInputError(input, params, &mean);
  if (!res.error.empty()) return res;
  Eigen::Vector3f lo, hi;
  poissonDomain(input, mean, camera_centre, params, &lo, &hi);
  const float side = (hi - lo).maxCoeff();
  const std::size_t n = input.points.size();
  thread_local PoissonWorkspace ws;
  Level prev;
  float target = 0.5f;
  bool have_prev = false;
  // Coarse to fine: each level starts from the coarser solution and is screened towards the
  // coarser level's iso-value (the coarsest is unscreened).
  for (int level = params.coarse_levels; level >= 0; --level) {
    Problem P;
    Level& L = P.L;
    L.h = side / (params.resolution >> level);
    L.dims = (((hi - lo) / L.h).array().ceil().cast<int>() + 1).matrix().cwiseMax(4);
    L.origin = lo;
    const std::size_t N = L.size();
    P.st.resize(n);
    for (std::size_t i = 0; i < n; ++i) stencilOf(L, input.points[i], &P.st[i]);  // always inside: the domain is padded
    poissonRhs(input, P, &ws);
    std::vector<double>& b = ws.b;
    P.sw.assign(n, 0.0);
    if (have_prev && params.screening > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        P.sw[i] = params.screening * ws.sample_w[i];
        for (int c = 0; c < 8; ++c) b[P.st[i].idx[c]] += P.st[i].w[c] * P.sw[i] * target;
      }
    }
    for (int k = 0; k < L.dims.z(); ++k)
      for (int j = 0; j < L.dims.y(); ++j)
        for (int i = 0; i < L.dims.x(); ++i)
          if (L.border(i, j, k)) b[L.index(i, j, k)] = 0.0;
    if (have_prev) prolongSolution(prev, ws.chi_prev, L, &ws.x);
    else ws.x.assign(N, 0.0);
    double rel = 0.0;
    if (params.multigrid) {
      internal::PoissonGrid grid;
      grid.dims = L.dims;
      grid.h = L.h;
      grid.origin = L.origin;
      ws.multigrid.setup(grid, input.points, P.sw, params.threads == 0 ? cv::getNumThreads() : params.threads);
      res.iterations += ws.multigrid.solve(b, &ws.x, params.cg_tolerance, params.cg_max_iterations, &rel);
    } else {
      P.fixed.assign(N, 0);
      for (int k = 0; k < L.dims.z(); ++k)
        for (int j = 0; j < L.dims.y(); ++j)
          for (int i = 0; i < L.dims.x(); ++i) P.fixed[L.index(i, j, k)] = L.border(i, j, k);
      P.diag.assign(N, 6.0);
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 8; ++c) P.diag[P.st[i].idx[c]] += P.sw[i] * P.st[i].w[c] * P.st[i].w[c];
      res.iterations += solveCG(P, b, &ws.x, params.cg_tolerance, params.cg_max_iterations, &rel);
    }
    res.residual = rel;
    // Iso-value: weighted mean chi at the samples.
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      double v = 0.0;
      for (int c = 0; c < 8; ++c) v += P.st[i].w[c] * ws.x[P.st[i].idx[c]];
      num += ws.sample_w[i] * v;
      den += ws.sample_w[i];
    }
    target = den > 0 ? static_cast<float>(num / den) : 0.5f;
    ws.chi_prev.swap(ws.x);
    prev = L;
    have_prev = true;
  }
  res.iso = target;
  if (!(res.iso > 0.f)) { res.error = "Poisson solve gave a non-positive iso-value (normals inconsistent?)"; return res; }
  VoxelGrid& g = res.indicator;
  g.origin = prev.origin;
  g.voxel_size = prev.h;
  g.quantity = "indicator";
  g.background = 0.f;
  g.resize(prev.dims, 0.f);
  for (std::size_t p = 0; p < g.data.size(); ++p) g.data[p] = static_cast<float>(ws.chi_prev[p]);
  return res;
}

// ---------------------------------------------------------------------------------------------
long carveBySilhouette(const cv::Mat& mask, const StereoCamera& camera, bool right, float outside_value,
                       VoxelGrid* indicator) {
  if (mask.empty() || mask.type() != CV_8UC1 || !camera.valid() || cv::countNonZero(mask) == 0) return -1;
  const double cx = right ? camera.cx_right : camera.cx;
  const double ox = right ? camera.baseline : 0.0;
  long carved = 0;
  for (int k = 0; k < indicator->dims.z(); ++k)
    for (int j = 0; j < indicator->dims.y(); ++j)
      for (int i = 0; i < indicator->dims.x(); ++i) {
        float& val = indicator->at(i, j, k);
        if (!(val > outside_value)) continue;  // carving would not change it: no projection
        const Eigen::Vector3f p = indicator->centre(i, j, k);
        if (p.z() <= 0.f) continue;
        const int u = static_cast<int>(std::lround(camera.fx * (p.x() - ox) / p.z() + cx));
        const int v = static_cast<int>(std::lround(camera.fy * p.y() / p.z() + camera.cy));
        if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows) continue;
        if (mask.at<std::uint8_t>(v, u) != 0) continue;
        val = outside_value;
        ++carved;
      }
  return carved;
}

// ---------------------------------------------------------------------------------------------
Mesh extractIsoSurface(const VoxelGrid& g, float iso) {
  Mesh mesh;
  const int nx = g.dims.x(), ny = g.dims.y(), nz = g.dims.z();
  if (nx < 2 || ny < 2 || nz < 2 || g.data.size() != g.size()) return mesh;
  const float border_value = iso - 1e-3f * std::max(1.f, std::abs(iso));
  auto value = [&](int i, int j, int k) {
    const float v = g.at(i, j, k);
    const bool border = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
    return border ? std::min(v, border_value) : v;
  };
  std::unordered_map<std::uint64_t, int> edge_vertex;
  edge_vertex.reserve(1 << 16);
  // Kuhn triangulation: 6 tetrahedra 0 - e_a - e_a+e_b - 7 for the permutations (a, b, c).
  static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  float f[8];
  Eigen::Vector3f pos[8];
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        bool any_in = false, any_out = false;
        for (int c = 0; c < 8; ++c) {
          f[c] = value(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          (f[c] > iso ? any_in : any_out) = true;
        }
        if (!any_in || !any_out) continue;
        for (int c = 0; c < 8; ++c) pos[c] = g.centre(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
        auto vertexOn = [&](int a, int b) {  // a inside, b outside; corners ordered by inclusion
          const int lo_c = (a & b) == a ? a : b, hi_c = lo_c == a ? b : a;
          const std::uint64_t node = g.index(i + (lo_c & 1), j + ((lo_c >> 1) & 1), k + ((lo_c >> 2) & 1));
          const std::uint64_t key = node * 8 + static_cast<std::uint64_t>(hi_c & ~lo_c);
          const auto it = edge_vertex.find(key);
          if (it != edge_vertex.end()) return it->second;
          float t = (iso - f[a]) / (f[b] - f[a]);
          t = std::min(std::max(t, 1e-3f), 1.f - 1e-3f);
          mesh.positions.push_back(pos[a] + t * (pos[b] - pos[a]));
          const int id = static_cast<int>(mesh.positions.size()) - 1;
          edge_vertex.emplace(key, id);
          return id;
        };
        for (const auto& perm : kPerm) {
          const int c0 = 0, c1 = 1 << perm[0], c2 = c1 | (1 << perm[1]), c3 = 7;
          const int tet[4] = {c0, c1, c2, c3};
          int in[4], out[4], ni = 0, no = 0;
          for (int t : tet) (f[t] > iso ? in[ni++] : out[no++]) = t;
          if (ni == 0 || no == 0) continue;
          Eigen::Vector3f cin = Eigen::Vector3f::Zero(), cout = Eigen::Vector3f::Zero();
          for (int q = 0; q < ni; ++q) cin += pos[in[q]];
          for (int q = 0; q < no; ++q) cout += pos[out[q]];
          const Eigen::Vector3f outward = cout / no - cin / ni;
          auto emit = [&](int a, int b, int c) {
            const Eigen::Vector3f nrm = (mesh.positions[b] - mesh.positions[a]).cross(mesh.positions[c] - mesh.positions[a]);
            if (nrm.dot(outward) >= 0.f) mesh.triangles.emplace_back(a, b, c);
            else mesh.triangles.emplace_back(a, c, b);
          };
          if (ni == 1) {
            emit(vertexOn(in[0], out[0]), vertexOn(in[0], out[1]), vertexOn(in[0], out[2]));
          } else if (no == 1) {
            emit(vertexOn(in[0], out[0]), vertexOn(in[1], out[0]), vertexOn(in[2], out[0]));
          } else {
            const int ac = vertexOn(in[0], out[0]), ad = vertexOn(in[0], out[1]);
            const int bd = vertexOn(in[1], out[1]), bc = vertexOn(in[1], out[0]);
            emit(ac, ad, bd);
            emit(ac, bd, bc);
          }
        }
      }
  computeVertexNormals(&mesh);
  return mesh;
}

float isoForVolume(const VoxelGrid& indicator, double target_volume, float lo, float hi, int iterations,
                   double* achieved) {
  float mid = 0.5f * (lo + hi);
  double vol = signedVolume(extractIsoSurface(indicator, mid));
  for (int it = 0; it < iterations; ++it) {
    if (vol > target_volume) lo = mid;  // too big: raise the iso-value
    else hi = mid;
    mid = 0.5f * (lo + hi);
    vol = signedVolume(extractIsoSurface(indicator, mid));
  }
  if (achieved) *achieved = vol;
  return mid;
}

SurfaceCompletionResult completeSurface(const OrientedPoints& input, const Eigen::Vector3f& camera_centre,
                                        const PoissonParams& params) {
  SurfaceCompletionResult res;
  res.poisson = solvePoissonIndicator(input, camera_centre, params);
  if (!res.poisson.error.empty()) { res.error = res.poisson.error; return res; }
  res.mesh = extractIsoSurface(res.poisson.indicator, res.poisson.iso);
  if (res.mesh.empty()) res.error = "the iso-surface is empty";
  return res;
}

}  // namespace completion
}  // namespace fiv
