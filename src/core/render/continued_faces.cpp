#include "fluid_in_video/render/continued_faces.h"

#include <Eigen/Core>

#include <algorithm>

namespace fiv {
namespace render {

bool continuedFaceEdges(const VoxelGrid& g, const std::array<bool, 6>& extend, VoxelGrid* out) {
  if (g.background <= 0.f || !(extend[0] || extend[1] || extend[2] || extend[3])) return false;
  *out = g;
  const int nz = g.dims.z();
  const float air = 0.5f * g.voxel_size;
  for (int face = 0; face < 4; ++face) {
    if (!extend[face]) continue;
    const int a = face / 2, b = 1 - a;  // normal axis, the other horizontal axis
    const int edge = face % 2 ? g.dims[a] - 1 : 0;
    auto cell = [&](int j, int z) -> float& {
      Eigen::Vector3i c;
      c[a] = edge, c[b] = j, c[2] = z;
      return out->data[g.index(c.x(), c.y(), c.z())];
    };
    int lowest = nz;
    for (int j = 0; j < g.dims[b]; ++j)
      for (int z = 0; z < lowest; ++z)
        if (cell(j, z) <= 0.f) lowest = z;
    for (int j = 0; j < g.dims[b]; ++j) {
      int z = 0;
      while (z < nz && cell(j, z) > 0.f) ++z;
      if (z <= lowest + 1)
        while (z < nz && cell(j, z) <= 0.f) ++z;
      // Only liquid cells become air: an air cell's distance stays, or the pool's top at the face
      // would drop below the one inside (a step the normals see).
      for (; z < nz; ++z)
        if (cell(j, z) <= 0.f) cell(j, z) = air;
    }
  }
  return true;
}

}  // namespace render
}  // namespace fiv
