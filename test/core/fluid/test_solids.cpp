// Solids: OpenVDB signed distance + FastSweeping velocity extension, bad meshes, and liquid
// that must not leak into moving solids.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/surface_shell.h"
#include "fluid_in_video/fluid/vdb_bridge.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

using namespace fiv;
using namespace fiv::fluid;

namespace {
// A 5 cm grid of n^3 cells from origin.
GridSpec grid(int n, const Eigen::Vector3d& origin) {
  GridSpec g;
  g.n = Eigen::Vector3i(n, n, n);
  g.dx = 0.05;
  g.origin = origin;
  return g;
}
GridSpec grid32() {
  GridSpec g;
  g.n = Eigen::Vector3i(32, 32, 32);
  g.dx = 0.05;
  g.origin = Eigen::Vector3d(-0.8, -0.8, 0.0);
  return g;
}
Mesh sphereWithVelocity(const Eigen::Vector3f& c, float r, const Eigen::Vector3f& v, const Eigen::Vector3f& omega) {
  Mesh m = makeEllipsoid(c, {r, r, r}, 32, 64);
  m.velocities.resize(m.numVertices());
  for (std::size_t i = 0; i < m.numVertices(); ++i) m.velocities[i] = v + omega.cross(m.positions[i] - c);
  return m;
}
}  // namespace

TEST(FluidSolids, SphereSignedDistanceAndRigidVelocityExtension) {
  const GridSpec g = grid32();
  const Eigen::Vector3f c(0.05f, -0.02f, 0.8f);
  const float r = 0.35f;
  const Eigen::Vector3f vel(0.4f, -0.2f, 0.1f), omega(0.f, 0.f, 2.f);
  SolidField s;
  ASSERT_EQ(rasterizeSolid(sphereWithVelocity(c, r, vel, omega), g, &s), "");
  double max_err = 0;
  for (int k = 0; k <= 32; ++k)
    for (int j = 0; j <= 32; ++j)
      for (int i = 0; i <= 32; ++i) {
        const Eigen::Vector3d p = g.origin + g.dx * Eigen::Vector3d(i, j, k);
        const double d = (p - c.cast<double>()).norm() - r;
        if (std::abs(d) < 2 * g.dx) max_err = std::max(max_err, std::abs(s.phi(i, j, k) - d));
        if (d < -3 * g.dx) {
          EXPECT_LT(s.phi(i, j, k), 0.f) << "interior must be filled";
        }
      }
  // polygonal sphere (32x64) deviates from the true sphere by < 0.2 % of r; OpenVDB is exact to ~0.1 dx
  EXPECT_LT(max_err, 0.15 * g.dx);
  // Extended velocity on faces within one cell of the surface: rigid motion evaluated at the
  // closest surface point, within 5 % of the surface speed.
  double max_verr = 0, vmax = 0;
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i <= 32; ++i) {
        const Eigen::Vector3d p = g.origin + g.dx * Eigen::Vector3d(i, j + 0.5, k + 0.5);
        const Eigen::Vector3d q = p - c.cast<double>();
        if (std::abs(q.norm() - r) > g.dx) continue;
        const Eigen::Vector3d surf = q.normalized() * r;
        const double expect = vel.x() + (omega.cast<double>().cross(surf)).x();
        max_verr = std::max(max_verr, std::abs(s.u(i, j, k) - expect));
        vmax = std::max(vmax, std::abs(expect));
      }
  EXPECT_GT(vmax, 0.5);
  EXPECT_LT(max_verr, 0.05 * (vel.norm() + omega.norm() * r));
}

TEST(FluidSolids, BadMeshesAreRejectedAndTheLastSolidIsKept) {
  FluidParams p = waterPreset();
  p.domain_min = {-0.5, -0.5, 0};
  p.domain_max = {0.5, 0.5, 1};
  p.voxel_size = 0.05;
  FluidSolver s(p);
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s.addMovingSolidKeyframe(sphereWithVelocity({0, 0, 0.5f}, 0.2f, {0, 0, 0}, {0, 0, 0}), 0.0), "");
  s.step(0.01);
  const Array3f before = s.solid().phi;

  Mesh open = makeBox({-0.2f, -0.2f, 0.2f}, {0.2f, 0.2f, 0.6f});
  open.triangles.pop_back();
  const std::string e1 = s.addMovingSolidKeyframe(open, 0.1);
  EXPECT_NE(e1.find("not closed"), std::string::npos) << e1;
  EXPECT_NE(s.addMovingSolidKeyframe(Mesh(), 0.1).find("empty"), std::string::npos);
  Mesh nan = sphereWithVelocity({0, 0, 0.5f}, 0.2f, {0, 0, 0}, {0, 0, 0});
  nan.velocities[3].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(s.addMovingSolidKeyframe(nan, 0.1).find("NaN"), std::string::npos);
  const Mesh far = sphereWithVelocity({5, 5, 5}, 0.2f, {0, 0, 0}, {0, 0, 0});
  EXPECT_NE(s.addMovingSolidKeyframe(far, 0.1).find("outside"), std::string::npos);
  s.step(0.01);
  ASSERT_EQ(before.a.size(), s.solid().phi.a.size());
  for (std::size_t q = 0; q < before.a.size(); ++q) ASSERT_EQ(before.a[q], s.solid().phi.a[q]);

  FluidParams zero = p;
  zero.domain_max.z() = zero.domain_min.z();
  FluidSolver bad(zero);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("zero"), std::string::npos) << bad.error();
  EXPECT_EQ(bad.step(0.01).substeps, 0);  // no crash, nothing done
}

// A sphere driven through a tank at 1 and 3 cells per step: the liquid is pushed aside and
// never ends up inside the solid (<= 0.5 % of the liquid volume at any step).
class MovingSphere : public ::testing::TestWithParam<double> {};

TEST_P(MovingSphere, PushesLiquidWithoutLeakingInside) {
  const double cells_per_step = GetParam();
  FluidParams p = waterPreset();
  p.domain_min = {-0.6, -0.3, 0};
  p.domain_max = {0.6, 0.3, 0.6};
  p.voxel_size = 0.03;
  FluidSolver s(p);
  InitialVolume pool;
  pool.shape.min_corner = {-0.6, -0.3, 0};
  pool.shape.max_corner = {0.6, 0.3, 0.36};
  ASSERT_EQ(s.addVolume(pool), "");
  const double dt = 0.01, speed = cells_per_step * p.voxel_size / dt;
  const float r = 0.12f;
  double x = -0.35;
  const double v0 = s.liquidVolume();
  double worst = 0;
  double front_push = 0;
  const int steps = std::min(16, int(0.6 / (speed * dt)));
  for (int n = 0; n < steps; ++n) {
    x += speed * dt;
    const Mesh m = sphereWithVelocity({float(x), 0.f, 0.2f}, r, {float(speed), 0, 0}, {0, 0, 0});
    ASSERT_EQ(s.addMovingSolidKeyframe(m, s.time() + dt), "");
    const StepReport rep = s.step(dt);
    EXPECT_LE(rep.max_relative_divergence, 1e-5);
    worst = std::max(worst, s.liquidVolumeInsideSolid(0.5 * p.voxel_size) / v0);
    front_push = s.velocityAt({x + r + 0.03, 0, 0.2}).x();
  }
  std::printf("%.0f cells/step: worst liquid fraction inside the sphere %.5f, speed ahead %.2f of %.2f m/s\n",
              cells_per_step, worst, front_push, speed);
  EXPECT_LE(worst, 0.005);
  EXPECT_GT(front_push, 0.3 * speed);  // liquid just ahead of the sphere moves with it
}
INSTANTIATE_TEST_SUITE_P(CellsPerStep, MovingSphere, ::testing::Values(1.0, 3.0));

// A thin wall (1.2 cells thick) sweeps through the tank at 2 cells per step: the liquid in front
// must not pass through it (flux through the wall <= 0.5 % of the liquid).
TEST(FluidSolids, ThinFastWallDoesNotLeak) {
  FluidParams p = waterPreset();
  p.domain_min = {0, -0.15, 0};
  p.domain_max = {0.9, 0.15, 0.6};
  p.voxel_size = 0.03;
  FluidSolver s(p);
  InitialVolume pool;
  pool.shape.min_corner = {0.25, -0.15, 0};
  pool.shape.max_corner = {0.9, 0.15, 0.3};
  ASSERT_EQ(s.addVolume(pool), "");
  const std::size_t n0 = s.particlePositions().size();
  const double dt = 0.01, speed = 2 * p.voxel_size / dt, half = 0.6 * p.voxel_size;
  double x = 0.15;
  std::size_t worst_behind = 0;
  for (int n = 0; n < 5; ++n) {
    x += speed * dt;
    Mesh wall = makeBox({float(x - half), -0.3f, -0.1f}, {float(x + half), 0.3f, 0.9f});
    wall.velocities.assign(wall.numVertices(), Eigen::Vector3f(float(speed), 0, 0));
    ASSERT_EQ(s.addMovingSolidKeyframe(wall, s.time() + dt), "");
    s.step(dt);
    std::size_t behind = 0;
    for (const auto& q : s.particlePositions()) behind += q.x() < x - half;
    worst_behind = std::max(worst_behind, behind);
  }
  std::printf("thin wall: %zu of %zu particles behind it at worst\n", worst_behind, n0);
  EXPECT_LE(double(worst_behind) / double(n0), 0.005) << worst_behind << " of " << n0;
  // the wall compressed the liquid into a smaller width: it rose
  double zmax = 0;
  for (const auto& q : s.particlePositions()) zmax = std::max(zmax, q.z());
  EXPECT_GT(zmax, 0.33);
}

// The stereo stage's background mesh is an open 2.5-D surface: extruded away from the camera it
// becomes a closed solid that the solver accepts (a floor patch 2 m below the camera).
TEST(FluidSolids, OpenBackgroundSurfaceIsClosedByExtrusion) {
  Mesh patch;
  const int n = 10;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) patch.positions.emplace_back(-0.5f + i * 0.1f, 2.0f, 3.0f + j * 0.1f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      patch.triangles.emplace_back(a, a + 1, a + n + 2);
      patch.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  ASSERT_FALSE(analyzeTopology(patch).closed());
  const Mesh solid = extrudeAwayFromCamera(patch, 0.2);
  const MeshTopology topo = analyzeTopology(solid);
  EXPECT_TRUE(topo.closed());
  EXPECT_EQ(topo.inconsistent_edges, 0u);
  // 1 m^2 pushed 0.2 m along viewing rays that meet the floor at ~30 degrees: ~0.1 m^3.
  const double vol = std::abs(signedVolume(solid));
  EXPECT_GT(vol, 0.05);
  EXPECT_LT(vol, 0.2);
  const GridSpec g = grid(24, Eigen::Vector3d(-0.6, 1.5, 2.8));
  SolidField f;
  EXPECT_EQ(rasterizeSolid(solid, g, &f), "");
  EXPECT_NE(rasterizeSolid(patch, g, &f).find("not closed"), std::string::npos);
}

// The stereo background reaches far past the fluid domain: extrudeNearGrid keeps only the
// triangles near the grid, and the grid's signed distances are those of the whole surface's
// extrusion (bit-identical here; bound 1e-6 m) from a third of the triangles. A wavy floor with a
// hole seen from a camera 1.5 m above it (optical frame: y down, z forward), in a world frame
// with z up, the grid 0.8 m wide in its middle, its floor cells inside the solid.
TEST(FluidSolids, BackgroundNearTheGridGivesTheSameSolid) {
  Mesh floor;
  const int n = 120;  // 4 m x 4 m in 3.3 cm cells
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float x = -2.f + 4.f * i / n, z = 1.f + 4.f * j / n;
      floor.positions.emplace_back(x, 1.5f - 0.05f * std::sin(3.f * x) * std::cos(2.f * z), z);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (std::abs(i - 90) < 4 && std::abs(j - 60) < 4) continue;  // a hole (no depth)
      const int a = j * (n + 1) + i;
      floor.triangles.emplace_back(a, a + 1, a + n + 2);
      floor.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear() = Eigen::AngleAxisd(-0.5 * M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  world_from_camera.translation() = Eigen::Vector3d(0.0, 0.0, 1.5);  // the floor at world z = 0
  const GridSpec g = grid(16, Eigen::Vector3d(-0.4, 2.6, -0.2));
  Mesh whole = extrudeAwayFromCamera(floor, 0.3);
  transformMesh(world_from_camera.rotation().cast<float>(), world_from_camera.translation().cast<float>(), &whole);
  const Mesh near = extrudeNearGrid(floor, 0.3, world_from_camera, g);
  EXPECT_TRUE(analyzeTopology(near).closed());
  EXPECT_LT(near.numTriangles() * 3, whole.numTriangles());
  SolidField a, b;
  ASSERT_EQ(rasterizeSolid(whole, g, &a), "");
  ASSERT_EQ(rasterizeSolid(near, g, &b), "");
  double max_diff = 0.0;
  int inside = 0;
  for (std::size_t q = 0; q < a.phi.a.size(); ++q) {
    max_diff = std::max(max_diff, double(std::abs(a.phi.a[q] - b.phi.a[q])));
    inside += a.phi.a[q] < 0.f;
  }
  std::printf("background near the grid: %zu of %zu triangles, max |phi difference| %g m, %d nodes inside\n",
              near.numTriangles(), whole.numTriangles(), max_diff, inside);
  EXPECT_LE(max_diff, 1e-6);
  EXPECT_GT(inside, 17 * 17 * 2);  // the floor's nodes (z <= 0): the solid is there
  EXPECT_TRUE(extrudeNearGrid(floor, 0.3, world_from_camera, grid(8, Eigen::Vector3d(10.0, 10.0, 10.0))).empty());
}

// A 2.5-D surface whose triangles meet at a vertex only (a bow-tie: two cells of the disparity
// grid touching at a corner, as the walker's background has one) still extrudes to a closed
// solid: each fan gets its own copy of the vertex (the walls shared one edge four times).
TEST(FluidSolids, BowTieVertexOfTheBackgroundIsSplitBeforeExtrusion) {
  Mesh patch;
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) patch.positions.emplace_back(-0.1f + i * 0.1f, 2.0f, 3.0f + j * 0.1f);
  patch.velocities.assign(patch.numVertices(), Eigen::Vector3f(0.f, 0.f, 1.f));
  for (int cell : {0, 4}) {  // cells (0, 0) and (1, 1) of the 2 x 2 grid: they share vertex 4 only
    const int a = cell;
    patch.triangles.emplace_back(a, a + 1, a + 4);
    patch.triangles.emplace_back(a, a + 4, a + 3);
  }
  const Mesh solid = extrudeAwayFromCamera(patch, 0.2);
  const MeshTopology topo = analyzeTopology(solid);
  EXPECT_TRUE(topo.closed()) << topo.boundary_edges << " boundary, " << topo.non_manifold_edges << " non-manifold edges";
  EXPECT_EQ(topo.inconsistent_edges, 0u);
  EXPECT_EQ(topo.components, 2u);
  EXPECT_EQ(solid.numVertices(), 2u * (patch.numVertices() + 1));
  ASSERT_TRUE(solid.hasVelocities());
  for (const Eigen::Vector3f& v : solid.velocities) EXPECT_EQ(v, Eigen::Vector3f(0.f, 0.f, 1.f));
  // two 0.01 m^2 cells pushed 0.2 m along rays at ~30 degrees to the floor: ~2 x 0.001 m^3
  const double vol = std::abs(signedVolume(solid));
  EXPECT_GT(vol, 0.001);
  EXPECT_LT(vol, 0.004);
  SolidField f;
  EXPECT_EQ(rasterizeSolid(solid, grid(16, Eigen::Vector3d(-0.4, 1.6, 2.6)), &f), "");
}
