#include "fluid_in_video/fluid/surface_shell.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <utility>
#include <vector>

namespace fiv {
namespace fluid {

namespace {

Eigen::Vector3f awayFromCamera(const Eigen::Vector3f& p, double thickness) {
  const float len = p.norm();
  return len > 1e-9f ? Eigen::Vector3f(p * (1.f + float(thickness) / len)) : p;
}

// Gives every fan of triangles around a vertex but the first its own copy of the vertex (a
// bow-tie vertex of a 2.5-D surface: triangles that meet there only at the vertex). The
// extrusion's side walls at such a vertex would otherwise share one edge four times.
Mesh splitBowTieVertices(const Mesh& s) {
  Mesh m = s;
  const int n = int(s.numVertices());
  std::vector<std::vector<int>> around(n);  // triangles of each vertex
  for (int t = 0; t < int(s.triangles.size()); ++t)
    for (int k = 0; k < 3; ++k) around[s.triangles[t][k]].push_back(t);
  std::vector<int> parent;
  std::map<int, int> by_neighbour;  // other vertex of an edge at v -> a triangle with that edge
  for (int v = 0; v < n; ++v) {
    const std::vector<int>& tris = around[v];
    if (tris.size() < 2) continue;
    parent.resize(tris.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    by_neighbour.clear();
    for (int i = 0; i < int(tris.size()); ++i)
      for (int k = 0; k < 3; ++k) {
        const int w = s.triangles[tris[i]][k];
        if (w == v) continue;
        auto [it, fresh] = by_neighbour.emplace(w, i);
        if (!fresh) parent[find(i)] = find(it->second);
      }
    std::map<int, int> copy_of_fan;  // fan root -> vertex index used by its triangles
    for (int i = 0; i < int(tris.size()); ++i) {
      const int root = find(i);
      auto [it, fresh] = copy_of_fan.emplace(root, v);
      if (fresh && copy_of_fan.size() > 1) {
        it->second = int(m.positions.size());
        m.positions.push_back(s.positions[v]);
        if (s.hasNormals()) m.normals.push_back(s.normals[v]);
        if (s.hasVelocities()) m.velocities.push_back(s.velocities[v]);
        if (s.hasVisibility()) m.visible.push_back(s.visible[v]);
      }
      if (it->second == v) continue;
      Eigen::Vector3i& t = m.triangles[tris[i]];
      for (int k = 0; k < 3; ++k)
        if (t[k] == v) t[k] = it->second;
    }
  }
  return m;
}

}  // namespace

Mesh extrudeAwayFromCamera(const Mesh& surface, double thickness) {
  Mesh m;
  if (surface.empty()) return m;
  const Mesh s = splitBowTieVertices(surface);
  const std::size_t n = s.numVertices();
  m.positions = s.positions;
  m.positions.reserve(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    m.positions.push_back(awayFromCamera(s.positions[i], thickness));
  }
  if (s.hasVelocities()) {
    m.velocities = s.velocities;
    m.velocities.insert(m.velocities.end(), s.velocities.begin(), s.velocities.end());
  }
  const int off = int(n);
  // directed edge -> uses; a boundary edge is used once in one direction and never in the other
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : s.triangles) {
    m.triangles.push_back(t);
    m.triangles.emplace_back(t[0] + off, t[2] + off, t[1] + off);  // back copy, reversed
    for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    const int a = edge.first, b = edge.second;
    if (count != 1 || directed.count({b, a})) continue;
    // front triangle runs a -> b; the wall runs b -> a
    m.triangles.emplace_back(b, a, a + off);
    m.triangles.emplace_back(b, a + off, b + off);
  }
  computeVertexNormals(&m);
  return m;
}

Mesh extrudeNearGrid(const Mesh& surface, double thickness, const Eigen::Isometry3d& world_from_surface,
                     const GridSpec& grid, int band_voxels) {
  const double margin = grid.dx * std::max(band_voxels + 2.0, 0.5 * thickness / grid.dx + 2.0);
  const Eigen::Vector3d lo = grid.origin - Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d hi = grid.maxCorner() + Eigen::Vector3d::Constant(margin);
  const std::size_t n = surface.numVertices();
  std::vector<Eigen::Vector3d> front(n), back(n);
  for (std::size_t i = 0; i < n; ++i) {
    front[i] = world_from_surface * surface.positions[i].cast<double>();
    back[i] = world_from_surface * awayFromCamera(surface.positions[i], thickness).cast<double>();
  }
  std::vector<int> index(n, -1);
  Mesh m;
  for (const Eigen::Vector3i& t : surface.triangles) {
    Eigen::Vector3d a = front[t[0]], b = a;
    for (int k = 0; k < 3; ++k)
      for (const Eigen::Vector3d& p : {front[t[k]], back[t[k]]}) a = a.cwiseMin(p), b = b.cwiseMax(p);
    if ((b.array() < lo.array()).any() || (a.array() > hi.array()).any()) continue;
    Eigen::Vector3i u;
    for (int k = 0; k < 3; ++k) {
      int& v = index[t[k]];
      if (v < 0) {
        v = int(m.positions.size());
        m.positions.push_back(surface.positions[t[k]]);
        if (surface.hasNormals()) m.normals.push_back(surface.normals[t[k]]);
        if (surface.hasVelocities()) m.velocities.push_back(surface.velocities[t[k]]);
        if (surface.hasVisibility()) m.visible.push_back(surface.visible[t[k]]);
      }
      u[k] = v;
    }
    m.triangles.push_back(u);
  }
  if (m.triangles.empty()) return Mesh();
  m = extrudeAwayFromCamera(m, thickness);
  transformMesh(world_from_surface.rotation().cast<float>(), world_from_surface.translation().cast<float>(), &m);
  return m;
}

}  // namespace fluid
}  // namespace fiv
