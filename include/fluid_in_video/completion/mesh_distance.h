// Point-to-mesh distances for scoring completed meshes against ground truth (tests, tools).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <memory>
#include <vector>

namespace fiv {
namespace completion {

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

// Scores of a completed mesh against a ground-truth mesh, per object. Objects are groups of
// the truth's connected components whose bounding boxes (grown by `margin` metres) touch, so
// a walker's overlapping limbs are one object and a crate and a ball are two. Each result
// vertex belongs to the object whose truth is nearest; its distance is to that object's truth.
struct ObjectScore {
  Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Zero();  // truth bounding box
  double size = 0;                   // metres: largest extent of the truth's bounding box
  std::size_t vertices = 0, visible_vertices = 0;
  double visible_median = 0;         // metres: median distance of the visible result vertices
  double hidden_max = 0;             // metres: largest distance of a hidden result vertex (mesh -> truth)
  double hidden_median = 0;          // metres
  double truth_to_mesh_max = 0;      // metres: largest distance of a truth vertex to the result (missing parts)
};
std::vector<ObjectScore> scoreObjects(const Mesh& result, const Mesh& truth, double margin = 0.01);

}  // namespace completion
}  // namespace fiv
