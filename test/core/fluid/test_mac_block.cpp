// The particle passes' block kernels: the sampling of the MAC grid (src/core/fluid/mac_block.h)
// gives the per-particle sampling's values bit for bit (inside, near and beyond the walls,
// non-finite); the P2G weights (splat_block.h) are the trilinear ones of each face and cell.
#include "mac_block.h"
#include "solver_util.h"
#include "splat_block.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace fiv::fluid;

TEST(MacBlock, SameValuesAsThePerParticleSampling) {
  GridSpec grid;
  grid.n = Eigen::Vector3i(9, 6, 5);
  grid.dx = 0.1;
  grid.origin = Eigen::Vector3d(-0.4, 0.2, -0.3);
  const detail::GridMap gm(grid);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(-2.f, 2.f);
  Array3f f[2][3] = {{Array3f(10, 6, 5), Array3f(9, 7, 5), Array3f(9, 6, 6)},
                     {Array3f(10, 6, 5), Array3f(9, 7, 5), Array3f(9, 6, 6)}};
  for (auto& set : f)
    for (Array3f& a : set)
      for (float& x : a.a) x = value(rng);
  const Array3f* const fields[2][3] = {{&f[0][0], &f[0][1], &f[0][2]}, {&f[1][0], &f[1][1], &f[1][2]}};
  // Positions from 1.5 cells outside the box to 1.5 cells beyond it, some on faces and corners exactly.
  std::uniform_real_distribution<double> t(-0.15, 1.15);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  int checked = 0, zero = 0;
  for (int round = 0; round < 200; ++round) {
    const int n = 1 + round % detail::kMacBlock;
    double pos[3][detail::kMacBlock] = {};
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < 3; ++a) {
        const double ext = grid.dx * grid.n[a];
        double x = grid.origin[a] + t(rng) * ext;
        if (round % 7 == 0) x = grid.origin[a] + grid.dx * std::round((x - grid.origin[a]) / grid.dx);  // on a face
        if (round % 11 == 0 && b == 3 % n) x = a == 1 ? (round % 2 ? inf : nan) : x;
        pos[a][b] = x;
      }
    float out[2][3][detail::kMacBlock];
    detail::macVelocityBlock(gm, pos, n, fields, 2, out);
    for (int b = 0; b < n; ++b) {
      const Eigen::Vector3d p(pos[0][b], pos[1][b], pos[2][b]);
      const detail::MacSample m = detail::macSample(gm, p);
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d v = detail::macVelocity(f[k][0], f[k][1], f[k][2], m);
        for (int a = 0; a < 3; ++a) {
          ASSERT_EQ(double(out[k][a][b]), v[a]) << "field " << k << " component " << a << " at " << p.transpose();
          ++checked;
          zero += !p.allFinite() && out[k][a][b] == 0.f;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000);
  EXPECT_GT(zero, 0);  // non-finite positions were among them (and gave 0)
}

TEST(SplatBlock, TrilinearWeightsOfTheFacesAndCells) {
  GridSpec grid;
  grid.n = Eigen::Vector3i(7, 5, 6);
  grid.dx = 0.2;
  grid.origin = Eigen::Vector3d(0.3, -0.5, 0.1);
  const detail::GridMap gm(grid);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> t(0.0, 1.0), v(-3.0, 3.0);
  const float dval = 0.125f;
  int inside = 0, at_wall = 0;
  for (int round = 0; round < 100; ++round) {
    double pos[3][detail::kMacBlock], vel[3][detail::kMacBlock];
    for (int b = 0; b < detail::kMacBlock; ++b)
      for (int a = 0; a < 3; ++a) {
        pos[a][b] = grid.origin[a] + t(rng) * grid.dx * grid.n[a];
        vel[a][b] = v(rng);
      }
    detail::SplatBlock blk;
    detail::splatBlock(gm, pos, vel, dval, &blk);
    for (int b = 0; b < detail::kMacBlock; ++b) {
      const Eigen::Vector3d g = (Eigen::Vector3d(pos[0][b], pos[1][b], pos[2][b]) - grid.origin) / grid.dx;
      // Inside exactly when every cell-centred sample has both neighbours: half a cell off each wall.
      bool expect = true;
      for (int a = 0; a < 3; ++a) expect = expect && g[a] >= 0.5 && g[a] < grid.n[a] - 0.5;
      ASSERT_EQ(blk.inside[b] != 0, expect) << g.transpose();
      const Eigen::Vector3i c = g.cast<int>();
      EXPECT_EQ(blk.cell[b], c.x() + grid.n.x() * (c.y() + grid.n.y() * c.z()));
      if (!expect) {
        ++at_wall;
        continue;
      }
      ++inside;
      for (int k = 0; k < 3; ++k) {
        // The weights sum to 1 and reproduce the position (linear precision); each pair is (w v, w).
        Eigen::Vector3i dims = grid.n;
        dims[k] += 1;
        const int q = blk.base[k][b];
        const Eigen::Vector3i corner(q % dims.x(), (q / dims.x()) % dims.y(), q / (dims.x() * dims.y()));
        double wsum = 0;
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (int r = 0; r < 4; ++r)
          for (int di = 0; di < 2; ++di) {
            const float w = blk.pair[k][r][b][2 * di + 1];
            EXPECT_EQ(blk.pair[k][r][b][2 * di], w * float(vel[k][b]));
            Eigen::Vector3d at = (corner + Eigen::Vector3i(di, r & 1, r >> 1)).cast<double>() + Eigen::Vector3d::Constant(0.5);
            at[k] -= 0.5;  // faces of component k sit at integer index along k
            wsum += w;
            centroid += w * at;
          }
        EXPECT_NEAR(wsum, 1.0, 1e-6);
        EXPECT_LT((centroid - g).norm(), 1e-5);
      }
      double dsum = 0;
      for (int r = 0; r < 4; ++r) dsum += blk.density[r][0][b] + blk.density[r][1][b];
      EXPECT_NEAR(dsum, dval, 1e-7);
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(at_wall, 100);
}
