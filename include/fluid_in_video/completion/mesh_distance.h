// Point-to-mesh distances for scoring completed meshes against ground truth (tests, tools).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <memory>
#include <vector>

namespace fiv {
namespace completion {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

// Unsigned distance queries against a fixed triangle mesh, with a uniform-grid index.
class MeshDistance {
 public:
  explicit MeshDistance(const Mesh& mesh);
  ~MeshDistance();
  double distance(const Eigen::Vector3f& p) const;  // metres; +inf for a mesh without triangles

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct DistanceStats {
  double mean = 0, median = 0, max = 0;  // metres
  std::size_t count = 0;
};
DistanceStats distanceStats(std::vector<double> d);

// Symmetric Hausdorff distance between two meshes, over their vertices (metres).
double hausdorffVertices(const Mesh& a, const Mesh& b);

}  // namespace completion
}  // namespace fiv
