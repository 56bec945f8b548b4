#include "fluid_in_video/common/voxel_grid.h"

#include <cmath>
#include <sstream>

namespace fiv {

float VoxelGrid::sample(const Eigen::Vector3f& p) const {
  if (voxel_size <= 0.f || data.empty()) return background;
  const Eigen::Vector3f g = (p - origin) / voxel_size;
  const int x0 = static_cast<int>(std::floor(g.x()));
  const int y0 = static_cast<int>(std::floor(g.y()));
  const int z0 = static_cast<int>(std::floor(g.z()));
  const float fx = g.x() - x0, fy = g.y() - y0, fz = g.z() - z0;
  auto value = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= dims.x() || y >= dims.y() || z >= dims.z()) return background;
    return at(x, y, z);
  };
  float result = 0.f;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
        if (w != 0.f) result += w * value(x0 + dx, y0 + dy, z0 + dz);
      }
  return result;
}

std::string VoxelGrid::validate() const {
  std::ostringstream err;
  if (voxel_size <= 0.f || !std::isfinite(voxel_size)) err << "voxel_size must be positive, is " << voxel_size;
  else if ((dims.array() < 0).any()) err << "negative dimensions";
  else if (data.size() != size()) err << "data has " << data.size() << " values for " << dims.transpose() << " voxels";
  return err.str();
}

}  // namespace fiv
