// Area-uniform points on a triangle mesh, for surface-to-surface distances that do not depend
// on how the vertices are spread (a 12-triangle box has 8 vertices; a Poisson mesh thousands).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <vector>

namespace fiv {
namespace eval_pipeline {

struct SurfaceSample {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // metres
  float area = 0;                                       // m^2 this sample stands for
  int triangle = -1;                                    // index into mesh.triangles
};

// Each triangle is split into n x n congruent sub-triangles, n = ceil(longest edge / spacing)
// (at most max_split), and gives one sample at each sub-triangle's centroid, weighted by its
// area: the weights sum to the mesh's area. Degenerate triangles give nothing; an empty mesh or
// spacing <= 0 gives an empty vector.
std::vector<SurfaceSample> sampleSurface(const Mesh& mesh, double spacing, int max_split = 256);

// Area-weighted quantile (q in [0, 1]) of per-sample values: the smallest value whose
// cumulative weight reaches q of the total. NaN for no samples.
double weightedQuantile(std::vector<std::pair<double, double>> value_weight, double q);

}  // namespace eval_pipeline
}  // namespace fiv
