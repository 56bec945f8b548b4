// Closest-point queries against a fixed triangle mesh (a ground-truth or reconstructed surface),
// by CGAL's AABB tree: the distance to the surface, and the true velocity there, interpolated
// barycentrically from the closest triangle's vertex velocities (exact for rigid parts, whose
// velocity is affine in space). The CGAL headers stay in closest_surface_point_cgal.cpp.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <memory>
#include <vector>

namespace fiv {
namespace eval_pipeline {

class ClosestSurfacePoint {
 public:
  // Degenerate triangles are left out; without velocities every velocity is zero.
  explicit ClosestSurfacePoint(const Mesh& mesh);
  ~ClosestSurfacePoint();
  bool empty() const;  // no (non-degenerate) triangle
  // Distance (m) to the surface; +inf for an empty one.
  double distance(const Eigen::Vector3f& p) const;
  // Velocity (m/s) of the closest surface point, *distance (m) to it when given; an empty
  // surface gives zero and an infinite distance.
  Eigen::Vector3f velocity(const Eigen::Vector3f& p, double* distance = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Velocity error (m/s) of every vertex of `result` against the truth's surface velocity,
// split by result.visible (measured this frame = 1; no visibility array: every vertex hidden).
// A result without velocities gives no errors.
struct VelocityErrors {
  std::vector<double> visible, hidden;
};
VelocityErrors velocityErrors(const Mesh& result, const ClosestSurfacePoint& truth);

}  // namespace eval_pipeline
}  // namespace fiv
