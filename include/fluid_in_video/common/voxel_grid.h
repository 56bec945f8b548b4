// Dense scalar voxel grid: the core's counterpart of fluid_in_video/VoxelGrid.msg.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace fiv {

struct VoxelGrid {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  // centre of voxel (0,0,0), metres
  float voxel_size = 0.f;                            // metres
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // nx, ny, nz
  std::string quantity;                              // "level_set", "density", ...
  float background = 0.f;                            // value outside the grid
  std::vector<float> data;                           // x fastest

  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(dims.x()) *
           (static_cast<std::size_t>(y) + static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(z));
  }
  std::size_t size() const {
    return static_cast<std::size_t>(dims.x()) * dims.y() * dims.z();
  }
  void resize(const Eigen::Vector3i& d, float fill) { dims = d; data.assign(size(), fill); }
  float at(int x, int y, int z) const { return data[index(x, y, z)]; }
  float& at(int x, int y, int z) { return data[index(x, y, z)]; }
  Eigen::Vector3f centre(int x, int y, int z) const {
    return origin + voxel_size * Eigen::Vector3f(float(x), float(y), float(z));
  }
  // Trilinear sample at a world position; background outside.
  float sample(const Eigen::Vector3f& p) const;
  // Empty when consistent, else the reason.
  std::string validate() const;
};

}  // namespace fiv
