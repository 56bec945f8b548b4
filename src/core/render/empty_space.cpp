#include "fluid_in_video/render/empty_space.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace fiv {
namespace render {

EmptySpace emptySpace(const VoxelGrid& g, const std::array<bool, 6>& extend, int brick, int pad) {
  EmptySpace e;
  e.brick = std::max(1, brick);
  const int b = e.brick;
  pad = std::max(0, pad);
  Eigen::Vector3i pad_lo, inner;
  for (int a = 0; a < 3; ++a) {
    pad_lo[a] = extend[2 * a] ? pad : 0;
    inner[a] = (g.dims[a] + b - 1) / b;
    e.dims[a] = g.dims[a] > 0 ? pad_lo[a] + inner[a] + (extend[2 * a + 1] ? pad : 0) : 0;
    e.lo[a] = extend[2 * a] ? -float(pad * b) : 0.f;
    e.hi[a] = extend[2 * a + 1] ? float((inner[a] + pad) * b) - 0.5f : float(g.dims[a] - 1);
  }
  const int bx = e.dims.x(), by = e.dims.y(), bz = e.dims.z();
  const std::size_t n = static_cast<std::size_t>(bx) * by * bz;
  e.distance.assign(n, 0.f);
  if (n == 0 || g.background <= 0.f) return e;
  // Chebyshev distance in bricks to the nearest brick holding a liquid voxel centre: 0 there,
  // "far" elsewhere, then a forward and a backward raster sweep over the 26 neighbours (exact for
  // the L-infinity metric), on an array with a border of "far" so that no neighbour is out of range.
  constexpr std::uint16_t kFar = 0xFFFE;
  const int wx = bx + 2, wy = by + 2, wz = bz + 2;
  std::vector<std::uint16_t> k(static_cast<std::size_t>(wx) * wy * wz, kFar);
  const auto at = [&](int x, int y, int z) {  // brick (x, y, z), 0-based, inside the border
    return static_cast<std::size_t>(x + 1) + static_cast<std::size_t>(wx) * (y + 1 + static_cast<std::size_t>(wy) * (z + 1));
  };
  std::vector<int> brick_x(std::size_t(g.dims.x()));
  for (int x = 0; x < g.dims.x(); ++x) brick_x[std::size_t(x)] = pad_lo.x() + x / b;
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y) {
      const float* row = g.data.data() + g.index(0, y, z);
      const bool row_on_face = (extend[2] && y == 0) || (extend[3] && y == g.dims.y() - 1) || (extend[4] && z == 0) ||
                               (extend[5] && z == g.dims.z() - 1);
      const std::size_t row_brick = at(0, pad_lo.y() + y / b, pad_lo.z() + z / b);
      for (int x = 0; x < g.dims.x(); ++x) {
        if (row[x] > 0.f) continue;
        if (!row_on_face && !(extend[0] && x == 0) && !(extend[1] && x == g.dims.x() - 1)) {
          k[row_brick + std::size_t(brick_x[std::size_t(x)])] = 0;
          continue;
        }
        // On a continued face's edge layer: its brick and every padding brick beyond it.
        const Eigen::Vector3i c(x, y, z);
        Eigen::Vector3i r0, r1;
        for (int a = 0; a < 3; ++a) {
          r0[a] = r1[a] = pad_lo[a] + c[a] / b;
          if (extend[2 * a] && c[a] == 0) r0[a] = 0;
          if (extend[2 * a + 1] && c[a] == g.dims[a] - 1) r1[a] = e.dims[a] - 1;
        }
        for (int zz = r0.z(); zz <= r1.z(); ++zz)
          for (int yy = r0.y(); yy <= r1.y(); ++yy)
            for (int xx = r0.x(); xx <= r1.x(); ++xx) k[at(xx, yy, zz)] = 0;
      }
    }
  // The 13 neighbours a forward sweep has already passed (a backward sweep: their negatives).
  std::array<std::ptrdiff_t, 13> before;
  int nb = 0;
  for (int dz = -1; dz <= 0; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dz < 0 || dy < 0 || (dy == 0 && dx < 0)) before[nb++] = dx + std::ptrdiff_t(wx) * (dy + std::ptrdiff_t(wy) * dz);
  const auto relax = [&](std::size_t i, int s) {
    std::uint16_t best = k[i];
    if (best == 0) return;
    for (std::ptrdiff_t o : before) best = std::min<std::uint16_t>(best, std::uint16_t(k[i + s * o] + 1));
    k[i] = best;
  };
  for (int z = 0; z < bz; ++z)
    for (int y = 0; y < by; ++y)
      for (int x = 0; x < bx; ++x) relax(at(x, y, z), 1);
  for (int z = bz - 1; z >= 0; --z)
    for (int y = by - 1; y >= 0; --y)
      for (int x = bx - 1; x >= 0; --x) relax(at(x, y, z), -1);
  // (k - 1) bricks of clearance, less 2 voxels: the sqrt(3) of a cell's corners and a margin for
  // the texture unit's fixed-point texel selection. No liquid at all: far everywhere.
  const float far = float(b) * g.voxel_size * float(bx + by + bz);
  for (int z = 0; z < bz; ++z)
    for (int y = 0; y < by; ++y)
      for (int x = 0; x < bx; ++x) {
        const std::uint16_t v = k[at(x, y, z)];
        e.distance[static_cast<std::size_t>(x) + static_cast<std::size_t>(bx) * (y + static_cast<std::size_t>(by) * z)] =
            v >= kFar ? far : std::max(0.f, g.voxel_size * (float(b) * float(int(v) - 1) - 2.f));
      }
  return e;
}

float emptySpaceDistance(const EmptySpace& e, const VoxelGrid& g, const Eigen::Vector3f& p) {
  if (e.distance.empty()) return 0.f;
  const Eigen::Vector3f q = ((p - g.origin) / g.voxel_size).cwiseMax(e.lo).cwiseMin(e.hi);
  const Eigen::Vector3i c =
      ((q - e.lo) / float(e.brick)).array().floor().cast<int>().matrix().cwiseMax(Eigen::Vector3i::Zero()).cwiseMin(
          e.dims - Eigen::Vector3i::Ones());
  return e.distance[static_cast<std::size_t>(c.x()) +
                    static_cast<std::size_t>(e.dims.x()) * (c.y() + static_cast<std::size_t>(e.dims.y()) * c.z())];
}

}  // namespace render
}  // namespace fiv
