#include "fluid_in_video/common/primitives.h"

#include <cmath>

namespace fiv {

Mesh makeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  }
  // Each face as two triangles, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  computeVertexNormals(&m);
  return m;
}

Mesh makeEllipsoid(const Eigen::Vector3f& centre, const Eigen::Vector3f& radii, int stacks, int slices) {
  Mesh m;
  const float pi = 3.14159265358979f;
  m.positions.push_back(centre + Eigen::Vector3f(0, 0, radii.z()));  // north pole, index 0
  for (int i = 1; i < stacks; ++i) {
    const float theta = pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const float phi = 2 * pi * j / slices;
      m.positions.push_back(centre + Eigen::Vector3f(radii.x() * std::sin(theta) * std::cos(phi),
                                                     radii.y() * std::sin(theta) * std::sin(phi),
                                                     radii.z() * std::cos(theta)));
    }
  }
  const int south = static_cast<int>(m.positions.size());
  m.positions.push_back(centre - Eigen::Vector3f(0, 0, radii.z()));
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) m.triangles.emplace_back(0, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      m.triangles.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      m.triangles.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  for (int j = 0; j < slices; ++j) m.triangles.emplace_back(south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
  computeVertexNormals(&m);
  return m;
}

}  // namespace fiv
