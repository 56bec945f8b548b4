// Reference renderer of a liquid mesh in a synthetic scene: CPU ray tracing, the mesh in a CGAL
// AABB tree (its only use of CGAL), the scene through SceneRenderer::castRay.
#include "fluid_in_video/synthetic/reference_render.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace fiv {
namespace synthetic {

std::string ReferenceRenderParams::validate() const {
  std::ostringstream e;
  if (!(ior >= 1.0) || !std::isfinite(ior)) e << "ior must be >= 1";
  else if (!absorption.allFinite() || (absorption.array() < 0.0).any()) e << "absorption must be >= 0 (1/m)";
  else if (!(reflection_scale >= 0.0 && reflection_scale <= 1.0)) e << "reflection_scale must be in [0, 1]";
  else if (!(specular >= 0.0) || !(shininess > 0.0)) e << "specular must be >= 0 and shininess > 0";
  else if (!light_direction.allFinite() || light_direction.norm() < 1e-9) e << "light_direction must be non-zero";
  else if (!light_rgb.allFinite() || (light_rgb.array() < 0.0).any()) e << "light_rgb must be >= 0";
  else if (max_depth < 1) e << "max_depth must be >= 1";
  else if (supersample < 1 || supersample > 4) e << "supersample must be 1..4";
  return e.str();
}

namespace {

using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using TriIt = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, TriIt>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

using Eigen::Vector3d;

constexpr double kEps = 1e-6;  // m, offset of secondary ray origins from a surface

// Where a ray meets the liquid mesh first: distance, smooth normal (outward).
struct LiquidHit {
  bool hit = false;
  double distance = std::numeric_limits<double>::infinity();
  Vector3d normal = Vector3d::Zero();
};

class Tracer {
 public:
  Tracer(const SceneRenderer& scene, const Frame& frame, const Mesh& liquid, const ReferenceRenderParams& p)
      : scene_(scene), time_(frame.time), objects_(!frame.background_only), exposure_(frame.left_exposure),
        liquid_(liquid), p_(p), light_(p.light_direction.normalized()) {
    tris_.reserve(liquid.triangles.size());
    for (const auto& t : liquid.triangles) {
      const auto pt = [&](int i) {
        const Eigen::Vector3f& v = liquid.positions[i];
        return K::Point_3(v.x(), v.y(), v.z());
      };
      tris_.emplace_back(pt(t[0]), pt(t[1]), pt(t[2]));
    }
    if (!tris_.empty()) {
      tree_.insert(tris_.begin(), tris_.end());
      tree_.build();
    }
  }

  LiquidHit liquidHit(const Vector3d& o, const Vector3d& d) const {
    LiquidHit h;
    if (tris_.empty()) return h;
    const K::Ray_3 ray(K::Point_3(o.x(), o.y(), o.z()), K::Vector_3(d.x(), d.y(), d.z()));
    const auto hit = tree_.first_intersection(ray);
    if (!hit) return h;
    const K::Point_3* q = boost::get<K::Point_3>(&hit->first);
    if (!q) return h;  // a ray lying in a triangle's plane: treated as a miss
    const Vector3d x(q->x(), q->y(), q->z());
    const std::size_t ti = static_cast<std::size_t>(hit->second - tris_.begin());
    const Eigen::Vector3i& t = liquid_.triangles[ti];
    const Vector3d a = liquid_.positions[t[0]].cast<double>(), b = liquid_.positions[t[1]].cast<double>(),
                   c = liquid_.positions[t[2]].cast<double>();
    const Vector3d face = (b - a).cross(c - a);
    Vector3d n = face.normalized();
    if (liquid_.hasNormals()) {  // barycentric blend of the vertex normals (the level set's smooth gradient)
      const double area = face.squaredNorm();
      const double wa = (b - x).cross(c - x).dot(face) / area, wb = (c - x).cross(a - x).dot(face) / area;
      const Vector3d blend = wa * liquid_.normals[t[0]].cast<double>() + wb * liquid_.normals[t[1]].cast<double>() +
                             (1.0 - wa - wb) * liquid_.normals[t[2]].cast<double>();
      if (blend.norm() > 1e-9) n = blend.normalized();
    }
    h.hit = true;
    h.distance = (x - o).norm();
    h.normal = n;
    return h;
  }

  // Radiance (grey levels) seen along o + s d; in_liquid: o is inside the liquid. *first_liquid
  // (optional): the distance to the liquid if the liquid is met first.
  Vector3d trace(const Vector3d& o, const Vector3d& d, bool in_liquid, int depth, bool primary,
                 double* first_liquid = nullptr, bool* object_first = nullptr) const {
    const RayHit s = scene_.castRay(time_, objects_, o, d);
    const LiquidHit l = liquidHit(o, d);
    const bool liquid_first = l.hit && (!s.hit || l.distance < s.distance);
    if (first_liquid) *first_liquid = liquid_first ? l.distance : std::numeric_limits<double>::quiet_NaN();
    if (object_first) *object_first = s.hit && s.object && l.hit && s.distance <= l.distance;
    if (!liquid_first || depth >= p_.max_depth) {
      const Vector3d c = s.hit ? Vector3d(exposure_ * s.radiance) : Vector3d::Zero();
      return in_liquid ? attenuate(c, s.hit ? s.distance : 0.0) : c;
    }
    const Vector3d x = o + l.distance * d;
    Vector3d n = l.normal;
    if (n.dot(d) > 0.0) n = -n;                 // facing the ray
    const double n1 = in_liquid ? p_.ior : 1.0, n2 = in_liquid ? 1.0 : p_.ior;
    const double cosi = std::clamp(-d.dot(n), 0.0, 1.0), eta = n1 / n2;
    const double sint2 = eta * eta * (1.0 - cosi * cosi);
    double F = 1.0;
    Vector3d refracted = Vector3d::Zero();
    if (sint2 < 1.0) {
      const double cost = std::sqrt(1.0 - sint2);
      const double rs = (n1 * cosi - n2 * cost) / (n1 * cosi + n2 * cost);
      const double rp = (n2 * cosi - n1 * cost) / (n2 * cosi + n1 * cost);
      F = 0.5 * (rs * rs + rp * rp);
      refracted = (eta * d + (eta * cosi - cost) * n).normalized();
    }
    if (!in_liquid) F = std::clamp(F * p_.reflection_scale, 0.0, 1.0);  // the compositor's knob, air side
    const Vector3d reflected = (d + 2.0 * cosi * n).normalized();
    Vector3d c = Vector3d::Zero();
    if (F > 0.0) c += F * trace(x + kEps * n, reflected, in_liquid, depth + 1, false);
    if (F < 1.0) c += (1.0 - F) * trace(x - kEps * n, refracted, !in_liquid, depth + 1, false);
    if (primary && p_.specular > 0.0)
      c += 255.0 * p_.specular * std::pow(std::max(reflected.dot(light_), 0.0), p_.shininess) * p_.light_rgb;
    return in_liquid ? attenuate(c, l.distance) : c;
  }

 private:
  Vector3d attenuate(const Vector3d& c, double length) const {
    return c.cwiseProduct((-p_.absorption * length).array().exp().matrix());
  }

  const SceneRenderer& scene_;
  double time_;
  bool objects_;
  double exposure_;
  const Mesh& liquid_;
  const ReferenceRenderParams& p_;
  Vector3d light_;
  std::vector<Triangle> tris_;
  Tree tree_;
};

}  // namespace

bool renderReference(const SceneRenderer& scene, const Frame& frame, const Mesh& liquid,
                     const ReferenceRenderParams& params, ReferenceRender* out, std::string* error) {
  const std::string perr = params.validate();
  if (!perr.empty()) {
    if (error) *error = "reference params: " + perr;
    return false;
  }
  if (!liquid.empty() && !analyzeTopology(liquid).closed()) {
    if (error) *error = "the liquid mesh is not closed";
    return false;
  }
  const StereoCamera cam = scene.camera();
  const int w = cam.width, h = cam.height, ss = params.supersample;
  out->rgb.create(h, w, CV_8UC3);
  out->fluid_mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
  out->occluded_mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
  out->fluid_depth = cv::Mat(h, w, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const Tracer tracer(scene, frame, liquid, params);
  const auto ray = [&](double u, double v) { return Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized(); };
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y)
      for (int x = 0; x < w; ++x) {
        // Masks from the pixel centre.
        double first = 0.0;
        bool object_first = false;
        const Vector3d dc = ray(x, y);
        Vector3d c = ss == 1 ? tracer.trace(Vector3d::Zero(), dc, false, 0, true, &first, &object_first) : Vector3d::Zero();
        if (ss > 1) {
          tracer.trace(Vector3d::Zero(), dc, false, params.max_depth, true, &first, &object_first);  // masks only
          for (int sy = 0; sy < ss; ++sy)
            for (int sx = 0; sx < ss; ++sx)
              c += tracer.trace(Vector3d::Zero(), ray(x + (sx + 0.5) / ss - 0.5, y + (sy + 0.5) / ss - 0.5), false, 0, true);
          c /= ss * ss;
        }
        if (std::isfinite(first)) {
          out->fluid_mask.at<std::uint8_t>(y, x) = 255;
          out->fluid_depth.at<float>(y, x) = float(first * dc.z());
        }
        if (object_first) out->occluded_mask.at<std::uint8_t>(y, x) = 255;
        cv::Vec3b& px = out->rgb.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(std::clamp(std::round(c[k]), 0.0, 255.0));
      }
  });
  return true;
}

}  // namespace synthetic
}  // namespace fiv
