// Internal to fiv_core_completion: mesh clean-up shared by shape prediction and the implicit
// input.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <cstddef>
#include <utility>
#include <vector>

namespace fiv {
namespace completion {

// Keeps the connected components with at least min_vertices vertices (compacting the arrays).
inline void dropSmallComponents(std::size_t min_vertices, Mesh* mesh) {
  std::vector<int> label;
  const int nc = vertexComponents(*mesh, &label);
  std::vector<std::size_t> count(nc, 0);
  for (int l : label) ++count[l];
  std::vector<int> remap(mesh->positions.size(), -1);
  Mesh out;
  for (std::size_t i = 0; i < mesh->positions.size(); ++i) {
    if (count[label[i]] < min_vertices) continue;
    remap[i] = static_cast<int>(out.positions.size());
    out.positions.push_back(mesh->positions[i]);
    if (mesh->hasNormals()) out.normals.push_back(mesh->normals[i]);
  }
  if (out.positions.size() == mesh->positions.size()) return;
  for (const Eigen::Vector3i& t : mesh->triangles) {
    if (remap[t[0]] < 0) continue;
    out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  }
  *mesh = std::move(out);
}

}  // namespace completion
}  // namespace fiv
