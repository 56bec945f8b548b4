#include "fluid_in_video/fluid/surface_shell.h"

#include <map>
#include <numeric>
#include <utility>
#include <vector>

namespace fiv {
namespace fluid {

namespace {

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
    const Eigen::Vector3f p = s.positions[i];
    const float len = p.norm();
    m.positions.push_back(len > 1e-9f ? Eigen::Vector3f(p * (1.f + float(thickness) / len)) : p);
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

}  // namespace fluid
}  // namespace fiv
