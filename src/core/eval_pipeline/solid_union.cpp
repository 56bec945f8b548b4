#include "fluid_in_video/eval_pipeline/solid_union.h"

#include "fluid_in_video/render/mesh_level_set.h"

#include <cmath>
#include <limits>

namespace fiv {
namespace eval_pipeline {

SolidUnion::SolidUnion(const Mesh& mesh, float voxel_size) : voxel_size_(voxel_size) {
  const int nc = vertexComponents(mesh, &vertex_component_);
  parts_.resize(nc);
  std::vector<int> remap(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    Mesh& part = parts_[vertex_component_[i]];
    remap[i] = static_cast<int>(part.positions.size());
    part.positions.push_back(mesh.positions[i]);
  }
  for (const Eigen::Vector3i& t : mesh.triangles)
    parts_[vertex_component_[t[0]]].triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  sets_.resize(nc);
  lo_.assign(nc, Eigen::Vector3f::Constant(std::numeric_limits<float>::max()));
  hi_.assign(nc, Eigen::Vector3f::Constant(-std::numeric_limits<float>::max()));
  for (int c = 0; c < nc; ++c) {
    if (parts_[c].triangles.empty()) continue;  // an isolated vertex bounds nothing: empty bounds
    // One voxel of band: only the sign near the surface matters (trilinear zero crossing).
    const std::string err = render::meshToLevelSet(parts_[c], voxel_size, 1, &sets_[c], std::size_t(64) << 20);
    if (!err.empty()) {
      error_ = "component " + std::to_string(c) + ": " + err;
      sets_.clear();
      lo_.clear();
      hi_.clear();
      return;
    }
    lo_[c] = sets_[c].origin;
    hi_[c] = sets_[c].origin + voxel_size * (sets_[c].dims - Eigen::Vector3i::Ones()).cast<float>();
  }
}

int SolidUnion::componentAt(const Eigen::Vector3f& p, int except) const {
  for (int c = 0; c < components(); ++c) {
    if (c == except) continue;
    if ((p.array() < lo_[c].array()).any() || (p.array() > hi_[c].array()).any()) continue;
    if (sets_[c].sample(p) < 0.f) return c;
  }
  return -1;
}

double SolidUnion::volume() const {
  return double(insidePoints(voxel_size_).size()) * std::pow(double(voxel_size_), 3);
}

std::vector<Eigen::Vector3f> SolidUnion::insidePoints(float spacing) const {
  std::vector<Eigen::Vector3f> out;
  if (sets_.empty() || !(spacing > 0)) return out;
  Eigen::Vector3f lo = lo_[0], hi = hi_[0];
  for (int c = 1; c < components(); ++c) {
    lo = lo.cwiseMin(lo_[c]);
    hi = hi.cwiseMax(hi_[c]);
  }
  if ((hi.array() < lo.array()).any()) return out;
  const Eigen::Vector3i n = ((hi - lo) / spacing).array().ceil().cast<int>();
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3f p = lo + spacing * Eigen::Vector3f(x + 0.5f, y + 0.5f, z + 0.5f);
        if (inside(p)) out.push_back(p);
      }
  return out;
}

}  // namespace eval_pipeline
}  // namespace fiv
