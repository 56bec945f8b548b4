// emptySpace: the field (continued across the faces named, as the compositor samples it) has no
// zero within the bound of any point, the brick distances are the exact Chebyshev ones, and above
// a pool the bound is most of the true clearance.
#include "fluid_in_video/render/empty_space.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

using fiv::VoxelGrid;
using fiv::render::EmptySpace;
using fiv::render::emptySpace;
using fiv::render::emptySpaceDistance;

namespace {

using Extend = std::array<bool, 6>;
const Extend kNone{{false, false, false, false, false, false}};
const Extend kSides{{true, true, true, true, false, false}};

// The compositor's field: trilinear with the background outside, the grid coordinate clamped to
// the edge cells' centres along a continued axis.
float continuedField(const VoxelGrid& g, const Extend& extend, const Eigen::Vector3f& p) {
  Eigen::Vector3f q = (p - g.origin) / g.voxel_size;
  for (int a = 0; a < 3; ++a) {
    if (extend[2 * a]) q[a] = std::max(q[a], 0.f);
    if (extend[2 * a + 1]) q[a] = std::min(q[a], float(g.dims[a] - 1));
  }
  return g.sample(g.origin + g.voxel_size * q);
}

// 24 x 18 x 20 cells of 5 cm: a pool below z = 0.15 m, a ball and a thin jet (one cell wide)
// above it, the distances clamped to a band of 3 cells.
VoxelGrid poolBallJet() {
  VoxelGrid g;
  g.quantity = "level_set";
  g.voxel_size = 0.05f;
  g.dims = Eigen::Vector3i(24, 18, 20);
  g.origin = Eigen::Vector3f(-0.3f, 0.2f, 0.f);
  g.background = 3 * g.voxel_size;
  g.data.assign(std::size_t(g.dims.prod()), g.background);
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const Eigen::Vector3f p = g.centre(x, y, z);
        const float pool = p.z() - 0.15f;
        const float ball = (p - Eigen::Vector3f(0.3f, 0.6f, 0.7f)).norm() - 0.12f;
        const float jet = Eigen::Vector2f(p.x() - 0.1f, p.y() - 0.45f).norm() - 0.02f;
        g.data[g.index(x, y, z)] = std::clamp(std::min({pool, ball, jet}), -g.background, g.background);
      }
  return g;
}

}  // namespace

TEST(EmptySpace, NoZeroWithinTheBound) {
  const VoxelGrid g = poolBallJet();
  std::mt19937 rng(7);
  const Eigen::Vector3f size = g.voxel_size * g.dims.cast<float>();
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (const Extend& extend : {kNone, kSides}) {
    for (int brick : {2, 4}) {
      const EmptySpace e = emptySpace(g, extend, brick, 5);
      int positive = 0, samples = 0;
      for (int i = 0; i < 3000; ++i) {
        // Points within the grid and up to its size beyond each face.
        const Eigen::Vector3f p = g.origin - size + 3.f * size.cwiseProduct(Eigen::Vector3f(u(rng), u(rng), u(rng)));
        const float s = emptySpaceDistance(e, g, p);
        ASSERT_GE(s, 0.f);
        if (s <= 0.f) continue;
        ++positive;
        for (int k = 0; k < 40; ++k) {
          Eigen::Vector3f dir(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f);
          if (dir.norm() < 1e-3f) continue;
          const Eigen::Vector3f y = p + dir.normalized() * (s * std::cbrt(u(rng)));
          ++samples;
          ASSERT_GT(continuedField(g, extend, y), 0.f)
              << "brick " << brick << " extend " << extend[0] << ": a zero " << (y - p).norm() << " m from a point whose "
              << "bound is " << s << " m";
        }
      }
      EXPECT_GT(positive, 1000) << "brick " << brick;  // the test would pass on a bound of 0 everywhere
      EXPECT_GT(samples, 40000);
    }
  }
}

TEST(EmptySpace, BrickDistancesAreTheChebyshevOnes) {
  const VoxelGrid g = poolBallJet();
  for (const Extend& extend : {kNone, kSides}) {
    const int b = 3, pad = 4;
    const EmptySpace e = emptySpace(g, extend, b, pad);
    // Which bricks hold a (continued) liquid centre, by brute force over the centres and their
    // continuation into the padding.
    std::vector<Eigen::Vector3i> liquid;
    for (int z = 0; z < e.dims.z(); ++z)
      for (int y = 0; y < e.dims.y(); ++y)
        for (int x = 0; x < e.dims.x(); ++x) {
          const Eigen::Vector3i c(x, y, z);
          bool any = false;
          for (int vz = 0; vz < b && !any; ++vz)
            for (int vy = 0; vy < b && !any; ++vy)
              for (int vx = 0; vx < b && !any; ++vx) {
                Eigen::Vector3i q = Eigen::Vector3i(vx, vy, vz) + b * c;
                for (int a = 0; a < 3; ++a) q[a] += int(std::lround(e.lo[a]));
                bool outside = false;
                for (int a = 0; a < 3; ++a) {
                  if (q[a] < 0 && extend[2 * a]) q[a] = 0;
                  if (q[a] >= g.dims[a] && extend[2 * a + 1]) q[a] = g.dims[a] - 1;
                  outside |= q[a] < 0 || q[a] >= g.dims[a];
                }
                any = !outside && g.at(q.x(), q.y(), q.z()) <= 0.f;
              }
          if (any) liquid.push_back(c);
        }
    ASSERT_FALSE(liquid.empty());
    int checked = 0;
    for (int z = 0; z < e.dims.z(); ++z)
      for (int y = 0; y < e.dims.y(); ++y)
        for (int x = 0; x < e.dims.x(); ++x) {
          int k = 1 << 20;
          for (const Eigen::Vector3i& l : liquid) k = std::min(k, (l - Eigen::Vector3i(x, y, z)).cwiseAbs().maxCoeff());
          const float want = std::max(0.f, g.voxel_size * (float(b) * float(k - 1) - 2.f));
          const std::size_t i = std::size_t(x) + std::size_t(e.dims.x()) * (y + std::size_t(e.dims.y()) * z);
          ASSERT_FLOAT_EQ(e.distance[i], want) << x << " " << y << " " << z;
          ++checked;
        }
    EXPECT_EQ(checked, e.dims.prod());
  }
}

TEST(EmptySpace, StepsFarAboveAPoolAndPastAContinuedFace) {
  VoxelGrid g = poolBallJet();
  for (int z = 0; z < g.dims.z(); ++z)  // only the pool
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x)
        g.at(x, y, z) = std::clamp(g.centre(x, y, z).z() - 0.15f, -g.background, g.background);
  const EmptySpace e = emptySpace(g, kSides, 4, 8);
  // 0.75 m above the pool's surface (0.15 m), inside the grid and 0.5 m past its y- face: at
  // least half of that clearance.
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(0.3f, 0.6f, 0.9f), Eigen::Vector3f(0.3f, g.origin.y() - 0.5f, 0.9f)})
    EXPECT_GT(emptySpaceDistance(e, g, p), 0.375f) << p.transpose();
  // Just above the surface: no step beyond the field's own.
  EXPECT_EQ(emptySpaceDistance(e, g, Eigen::Vector3f(0.3f, 0.6f, 0.2f)), 0.f);
}

TEST(EmptySpace, LiquidBackgroundGivesNoBound) {
  VoxelGrid g = poolBallJet();
  g.background = -g.voxel_size;
  const EmptySpace e = emptySpace(g, kSides);
  ASSERT_FALSE(e.distance.empty());
  for (float d : e.distance) ASSERT_EQ(d, 0.f);
}
