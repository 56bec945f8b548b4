#include "fluid_in_video/render/continued_faces.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace fiv {
namespace render {

namespace {

// z (m, grid frame) where column (x, y) of g first goes from liquid to air above its bottom run; NaN
// when its bottom cell is air.
float poolTop(const VoxelGrid& g, int x, int y) {
  if (g.at(x, y, 0) > 0.f) return std::numeric_limits<float>::quiet_NaN();
  for (int z = 0; z + 1 < g.dims.z(); ++z) {
    const float a = g.at(x, y, z), b = g.at(x, y, z + 1);
    if (b > 0.f) return g.origin.z() + g.voxel_size * (float(z) + a / (a - b));
  }
  return g.origin.z() + g.voxel_size * float(g.dims.z() - 1);
}

// The grid with fade_cells more cells past every continued side face, over which each edge
// column's field goes over to a flat pool at the median of the edge columns' pool tops: what
// goes on to infinity past them is that flat pool.
void fadeToFlatPool(const VoxelGrid& g, const std::array<bool, 6>& extend, int fade_cells, VoxelGrid* out) {
  std::vector<float> tops;
  for (int face = 0; face < 4; ++face) {
    if (!extend[face]) continue;
    const int a = face / 2, edge = face % 2 ? g.dims[a] - 1 : 0;
    for (int j = 0; j < g.dims[1 - a]; ++j) {
      const float t = a == 0 ? poolTop(g, edge, j) : poolTop(g, j, edge);
      if (std::isfinite(t)) tops.push_back(t);
    }
  }
  if (tops.empty()) {
    *out = g;
    return;
  }
  std::nth_element(tops.begin(), tops.begin() + tops.size() / 2, tops.end());
  const float level = tops[tops.size() / 2], band = g.background;
  const Eigen::Vector3i lo_pad(extend[0] ? fade_cells : 0, extend[2] ? fade_cells : 0, 0);
  const Eigen::Vector3i hi_pad(extend[1] ? fade_cells : 0, extend[3] ? fade_cells : 0, 0);
  VoxelGrid f;
  f.quantity = g.quantity;
  f.voxel_size = g.voxel_size;
  f.background = g.background;
  f.origin = g.origin - g.voxel_size * lo_pad.cast<float>();
  f.resize(g.dims + lo_pad + hi_pad, g.background);
  for (int z = 0; z < f.dims.z(); ++z) {
    const float flat = std::clamp(g.origin.z() + g.voxel_size * float(z) - level, -band, band);
    for (int y = 0; y < f.dims.y(); ++y)
      for (int x = 0; x < f.dims.x(); ++x) {
        const int gx = x - lo_pad.x(), gy = y - lo_pad.y();
        const int cx = std::clamp(gx, 0, g.dims.x() - 1), cy = std::clamp(gy, 0, g.dims.y() - 1);
        const float w = float(std::max(std::abs(gx - cx), std::abs(gy - cy))) / float(fade_cells);
        f.at(x, y, z) = (1.f - w) * g.at(cx, cy, z) + w * flat;
      }
  }
  *out = std::move(f);
}

}  // namespace

bool continuedFaceEdges(const VoxelGrid& g, const std::array<bool, 6>& extend, VoxelGrid* out, float fade) {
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
  const int fade_cells = int(std::ceil(fade / g.voxel_size - 1e-6f));
  if (fade_cells > 0) {
    const VoxelGrid edges = std::move(*out);
    fadeToFlatPool(edges, extend, fade_cells, out);
  }
  return true;
}

}  // namespace render
}  // namespace fiv
