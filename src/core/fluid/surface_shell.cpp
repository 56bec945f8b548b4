#include "fluid_in_video/fluid/surface_shell.h"

#include <map>
#include <utility>

namespace fiv {
namespace fluid {

Mesh extrudeAwayFromCamera(const Mesh& s, double thickness) {
  Mesh m;
  const std::size_t n = s.numVertices();
  if (s.empty()) return m;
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
