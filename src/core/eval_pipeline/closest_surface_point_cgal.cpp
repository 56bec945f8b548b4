#include "fluid_in_video/eval_pipeline/closest_surface_point.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fiv {
namespace eval_pipeline {

namespace {
using K = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

K::Point_3 point(const Eigen::Vector3f& p) { return K::Point_3(p.x(), p.y(), p.z()); }
Eigen::Vector3d vec(const K::Point_3& p) { return Eigen::Vector3d(p.x(), p.y(), p.z()); }
}  // namespace

struct ClosestSurfacePoint::Impl {
  Triangles triangles;
  std::vector<Eigen::Vector3i> corners;  // mesh vertex indices of each kept triangle
  std::vector<Eigen::Vector3f> velocities;
  Tree tree;
};

ClosestSurfacePoint::ClosestSurfacePoint(const Mesh& mesh) : impl_(new Impl) {
  Impl& m = *impl_;
  m.velocities = mesh.hasVelocities() ? mesh.velocities : std::vector<Eigen::Vector3f>(mesh.positions.size(),
                                                                                          Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const K::Triangle_3 tri(point(mesh.positions[t[0]]), point(mesh.positions[t[1]]), point(mesh.positions[t[2]]));
    if (tri.is_degenerate()) continue;  // CGAL's projection onto it is undefined
    m.triangles.push_back(tri);
    m.corners.push_back(t);
  }
  m.tree.insert(m.triangles.begin(), m.triangles.end());
  if (!m.triangles.empty()) m.tree.accelerate_distance_queries();
}

ClosestSurfacePoint::~ClosestSurfacePoint() = default;

bool ClosestSurfacePoint::empty() const { return impl_->triangles.empty(); }

double ClosestSurfacePoint::distance(const Eigen::Vector3f& p) const {
  if (impl_->triangles.empty()) return std::numeric_limits<double>::infinity();
  return std::sqrt(impl_->tree.squared_distance(point(p)));
}

Eigen::Vector3f ClosestSurfacePoint::velocity(const Eigen::Vector3f& p, double* distance) const {
  const Impl& m = *impl_;
  if (m.triangles.empty()) {
    if (distance) *distance = std::numeric_limits<double>::infinity();
    return Eigen::Vector3f::Zero();
  }
  const auto hit = m.tree.closest_point_and_primitive(point(p));
  const std::size_t t = static_cast<std::size_t>(hit.second - m.triangles.begin());
  const K::Triangle_3& tri = m.triangles[t];
  const Eigen::Vector3d q = vec(hit.first), a = vec(tri[0]), b = vec(tri[1]), c = vec(tri[2]);
  if (distance) *distance = (q - p.cast<double>()).norm();
  // Barycentric coordinates of q (on the triangle) by the normal equations of q - a = v*ab + w*ac.
  const Eigen::Vector3d ab = b - a, ac = c - a, aq = q - a;
  const double d00 = ab.dot(ab), d01 = ab.dot(ac), d11 = ac.dot(ac), d20 = aq.dot(ab), d21 = aq.dot(ac);
  const double den = d00 * d11 - d01 * d01;
  double v = std::clamp((d11 * d20 - d01 * d21) / den, 0.0, 1.0);
  double w = std::clamp((d00 * d21 - d01 * d20) / den, 0.0, 1.0);
  if (v + w > 1) { const double s = v + w; v /= s; w /= s; }
  const Eigen::Vector3i& k = m.corners[t];
  return ((1 - v - w) * m.velocities[k[0]].cast<double>() + v * m.velocities[k[1]].cast<double>() +
          w * m.velocities[k[2]].cast<double>()).cast<float>();
}

VelocityErrors velocityErrors(const Mesh& result, const ClosestSurfacePoint& truth) {
  VelocityErrors e;
  if (!result.hasVelocities()) return e;
  for (std::size_t i = 0; i < result.positions.size(); ++i) {
    const double err = (result.velocities[i] - truth.velocity(result.positions[i])).norm();
    (result.hasVisibility() && result.visible[i] ? e.visible : e.hidden).push_back(err);
  }
  return e;
}

}  // namespace eval_pipeline
}  // namespace fiv
