// continuedFaceEdges: across a continued side face the pool goes on, a sheet above it does not.
#include "fluid_in_video/render/continued_faces.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using fiv::VoxelGrid;
using fiv::render::continuedFaceEdges;

namespace {

// 20 x 30 x 24 cells of 5 cm, z up: a pool below z = 0.2 m everywhere, and a sheet 10 cm thick at
// z 0.6-0.7 m over x 0.4-0.6 m that runs from y = 0 (the y- face) 0.5 m into the grid.
VoxelGrid poolAndSheet(bool sheet) {
  VoxelGrid g;
  g.quantity = "level_set";
  g.voxel_size = 0.05f;
  g.dims = Eigen::Vector3i(20, 30, 24);
  g.origin = Eigen::Vector3f::Zero();
  g.background = 3 * g.voxel_size;
  g.data.assign(std::size_t(g.dims.prod()), g.background);
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const Eigen::Vector3f p = g.origin + g.voxel_size * Eigen::Vector3f(x + 0.5f, y + 0.5f, z + 0.5f);
        float phi = p.z() - 0.2f;
        if (sheet) {
          const float s = std::max({std::abs(p.z() - 0.65f) - 0.05f, std::abs(p.x() - 0.5f) - 0.1f, p.y() - 0.5f});
          phi = std::min(phi, s);
        }
        g.data[g.index(x, y, z)] = std::clamp(phi, -g.background, g.background);
      }
  return g;
}

}  // namespace

TEST(ContinuedFaces, PoolGoesOnSheetEndsAtTheFace) {
  const VoxelGrid g = poolAndSheet(true), pool = poolAndSheet(false);
  VoxelGrid out;
  ASSERT_TRUE(continuedFaceEdges(g, {{true, true, true, true, false, false}}, &out));
  ASSERT_EQ(out.data.size(), g.data.size());
  int sheet_cells = 0;
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const std::size_t i = g.index(x, y, z);
        const bool edge = x == 0 || y == 0 || x == g.dims.x() - 1 || y == g.dims.y() - 1;
        if (!edge) {
          EXPECT_EQ(out.data[i], g.data[i]) << x << " " << y << " " << z;  // inside: untouched
          continue;
        }
        // On the edge layers: the pool as it was, the sheet (only on the y- face) air.
        EXPECT_EQ(out.data[i] <= 0.f, pool.data[i] <= 0.f) << x << " " << y << " " << z;
        if (y == 0 && g.data[i] <= 0.f && pool.data[i] > 0.f) {
          ++sheet_cells;
          EXPECT_GT(out.data[i], 0.f);
        }
      }
  EXPECT_EQ(sheet_cells, 4 * 2);  // x 0.4-0.6 (4 cells) by z 0.6-0.7 (2 cells)
  // Nothing continued: the grid is left alone.
  EXPECT_FALSE(continuedFaceEdges(g, {{false, false, false, false, true, true}}, &out));
}

// Past a continued face the edge columns go over to a flat pool at their median top: a wave on the
// x+ edge and a column with no pool (an object standing across the face) end flat at the pool's
// level after the fade; the grid inside is the one without the fade.
TEST(ContinuedFaces, FadeEndsInAFlatPool) {
  VoxelGrid g = poolAndSheet(false);
  const int nx = g.dims.x(), ny = g.dims.y(), nz = g.dims.z();
  for (int y = 0; y < ny; ++y)
    for (int z = 0; z < nz; ++z) {
      const float zc = g.origin.z() + g.voxel_size * z;
      float& c = g.data[g.index(nx - 1, y, z)];
      if (y >= 10 && y < 14) c = std::clamp(zc - 0.3f, -g.background, g.background);  // a wave 10 cm up
      if (y == 20) c = g.background;                                                     // no pool
    }
  const std::array<bool, 6> xp{{false, true, false, false, false, false}}, xm{{true, false, false, false, false, false}};
  VoxelGrid plain, faded;
  ASSERT_TRUE(continuedFaceEdges(g, xp, &plain));
  ASSERT_TRUE(continuedFaceEdges(g, xp, &faded, 0.25f));
  ASSERT_EQ(faded.dims, Eigen::Vector3i(nx + 5, ny, nz));  // 0.25 m = 5 cells
  EXPECT_EQ(faded.origin, g.origin);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) ASSERT_EQ(faded.at(x, y, z), plain.at(x, y, z)) << x << " " << y << " " << z;
      // The last layer: the flat pool whose top is the edge columns' median, the pool's (0.2 m on
      // poolAndSheet's cells, half a cell lower on the grid's centres).
      const float zc = g.origin.z() + g.voxel_size * z, level = 0.2f - 0.5f * g.voxel_size;
      EXPECT_NEAR(faded.at(nx + 4, y, z), std::clamp(zc - level, -g.background, g.background), 1e-5f) << y << " " << z;
    }
  // Halfway, the wave is half down and the dry column half up: both between the edge and the pool.
  const auto liquid = [&](int x, int y, float zc) {
    return faded.at(x, y, int(std::lround((zc - g.origin.z()) / g.voxel_size))) <= 0.f;
  };
  EXPECT_TRUE(liquid(nx + 1, 11, 0.2f) && !liquid(nx + 1, 11, 0.3f));
  EXPECT_FALSE(liquid(nx - 1, 20, 0.f));
  EXPECT_TRUE(liquid(nx + 4, 20, 0.f) && liquid(nx + 4, 20, 0.15f));
  // A low face: the grid grows below its origin.
  ASSERT_TRUE(continuedFaceEdges(g, xm, &faded, 0.25f));
  EXPECT_EQ(faded.dims.x(), nx + 5);
  EXPECT_FLOAT_EQ(faded.origin.x(), g.origin.x() - 0.25f);
}
