#include "fluid_in_video/eval_pipeline/surface_samples.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fiv {
namespace eval_pipeline {

std::vector<SurfaceSample> sampleSurface(const Mesh& mesh, double spacing, int max_split) {
  std::vector<SurfaceSample> out;
  if (!(spacing > 0) || max_split < 1) return out;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
    const Eigen::Vector3f ab = b - a, ac = c - a;
    const float area = 0.5f * ab.cross(ac).norm();
    if (!(area > 0)) continue;
    const double longest = std::max({ab.norm(), ac.norm(), (c - b).norm()});
    const int n = std::min(max_split, std::max(1, static_cast<int>(std::ceil(longest / spacing))));
    const float w = area / float(n * n);
    const float inv = 1.0f / n;
    // Upward sub-triangles (i, j), (i+1, j), (i, j+1): centroid (i + 1/3, j + 1/3); downward
    // (i+1, j), (i, j+1), (i+1, j+1): centroid (i + 2/3, j + 2/3), in units of ab/n and ac/n.
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        out.push_back({a + ((i + 1.f / 3) * inv) * ab + ((j + 1.f / 3) * inv) * ac, w, static_cast<int>(t)});
        if (i + j < n - 1)
          out.push_back({a + ((i + 2.f / 3) * inv) * ab + ((j + 2.f / 3) * inv) * ac, w, static_cast<int>(t)});
      }
  }
  return out;
}

double weightedQuantile(std::vector<std::pair<double, double>> value_weight, double q) {
  if (value_weight.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(value_weight.begin(), value_weight.end());
  double total = 0;
  for (const auto& vw : value_weight) total += vw.second;
  const double target = std::clamp(q, 0.0, 1.0) * total;
  double acc = 0;
  for (const auto& vw : value_weight) {
    acc += vw.second;
    if (acc >= target) return vw.first;
  }
  return value_weight.back().first;
}

}  // namespace eval_pipeline
}  // namespace fiv
