// Variational pressure projection (Batty, Bertails, Bridson 2007): face fractions and
// discrete incompressibility with static and moving solids.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/pressure.h"
#include "fluid_in_video/fluid/vdb_bridge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace fiv;
using namespace fiv::fluid;

TEST(FluidPressure, FractionInsideIsExactForHalfPlanes) {
  EXPECT_NEAR(fractionInside(-0.3f, 0.7f), 0.3f, 1e-6);
  EXPECT_NEAR(fractionInside(0.7f, -0.3f), 0.3f, 1e-6);
  // phi = x - 0.3 on the unit square (corners bl, br, tr, tl): 30 % inside.
  EXPECT_NEAR(fractionInside(-0.3f, 0.7f, 0.7f, -0.3f), 0.3f, 1e-6);
  // diagonal plane phi = x + y - 1: half the square.
  EXPECT_NEAR(fractionInside(-1.f, 0.f + 1e-7f, 1.f, 0.f + 1e-7f), 0.5f, 1e-5);
  EXPECT_NEAR(fractionInside(-1.f, -1.f, -1.f, -1.f), 1.f, 1e-6);
  EXPECT_NEAR(fractionInside(1.f, 1.f, 1.f, 1.f), 0.f, 1e-6);
  // corner triangle phi = x + y - 0.5: area 1/8.
  EXPECT_NEAR(fractionInside(-0.5f, 0.5f, 1.5f, 0.5f), 0.125f, 1e-5);
}

namespace {
GridSpec makeGrid(int n, double dx) {
  GridSpec g;
  g.n = Eigen::Vector3i(n, n, n);
  g.dx = dx;
  g.origin = Eigen::Vector3d(-0.5 * n * dx, -0.5 * n * dx, 0.0);
  return g;
}
void randomVelocity(const GridSpec& g, unsigned seed, Array3f* u, Array3f* v, Array3f* w) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(-1.f, 1.f);
  u->resize(g.n.x() + 1, g.n.y(), g.n.z());
  v->resize(g.n.x(), g.n.y() + 1, g.n.z());
  w->resize(g.n.x(), g.n.y(), g.n.z() + 1);
  for (Array3f* a : {u, v, w})
    for (float& x : a->a) x = U(rng);
}
double maxAbs(const Array3f& u, const Array3f& v, const Array3f& w) {
  double m = 0;
  for (const Array3f* a : {&u, &v, &w})
    for (float x : a->a) m = std::max(m, double(std::abs(x)));
  return m;
}
}  // namespace

TEST(FluidPressure, SmokeWithStaticSphereIsDivergenceFree) {
  const GridSpec g = makeGrid(24, 0.05);
  SolidField solid;
  ASSERT_EQ(rasterizeSolid(makeEllipsoid({0.f, 0.f, 0.6f}, {0.23f, 0.23f, 0.23f}), g, &solid), "");
  FaceWeights fw;
  computeFaceWeights(g, solid, true, &fw);
  // some faces are partially covered: the sphere is resolved at sub-cell precision
  int partial = 0;
  for (float x : fw.u.a) partial += x > 0.f && x < 1.f;
  EXPECT_GT(partial, 50);
  Array3f u, v, w;
  randomVelocity(g, 3, &u, &v, &w);
  PressureParams pp;
  pp.tolerance = 1e-8;
  const PressureStats st = projectPressure(g, fw, solid, nullptr, true, pp, &u, &v, &w);
  EXPECT_TRUE(st.converged);
  EXPECT_GT(st.unknowns, 10000);
  const double rel = maxDivergence(g, fw, solid, nullptr, u, v, w) / maxAbs(u, v, w);
  EXPECT_LE(rel, 1e-5) << "iterations " << st.iterations;
  EXPECT_GT(st.max_divergence_before / maxAbs(u, v, w), 0.1);  // the input was far from it
}

TEST(FluidPressure, LiquidWithMovingSolidIsDivergenceFreeInFluidCells) {
  const GridSpec g = makeGrid(24, 0.05);
  // Moving sphere (solid velocity +x) half immersed in a pool of depth 0.6 m.
  Mesh sphere = makeEllipsoid({0.f, 0.f, 0.55f}, {0.2f, 0.2f, 0.2f});
  sphere.velocities.assign(sphere.numVertices(), Eigen::Vector3f(1.f, 0.f, 0.f));
  SolidField solid;
  ASSERT_EQ(rasterizeSolid(sphere, g, &solid), "");
  FaceWeights fw;
  computeFaceWeights(g, solid, false, &fw);
  Array3f phi(24, 24, 24);
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        phi(i, j, k) = float((k + 0.5) * g.dx - 0.6);
        float c = 0;
        for (int q = 0; q < 8; ++q) c += solid.phi(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2));
        if (c < 0) phi(i, j, k) = std::min(phi(i, j, k), float(-0.5 * g.dx));
      }
  Array3f u(25, 24, 24, 0.f), v(24, 25, 24, 0.f), w(24, 24, 25, 0.f);
  for (float& x : w.a) x = -0.3f;  // gravity-like downward impulse
  PressureParams pp;
  const PressureStats st = projectPressure(g, fw, solid, &phi, false, pp, &u, &v, &w);
  EXPECT_TRUE(st.converged);
  const double rel = maxDivergence(g, fw, solid, &phi, u, v, w) / maxAbs(u, v, w);
  EXPECT_LE(rel, 1e-5) << "iterations " << st.iterations;
  // The moving solid pushes the liquid: liquid ahead of it (x > sphere) moves in +x.
  const int jc = 12, kc = int(0.5 / g.dx);
  const int ic = 12 + int(0.25 / g.dx);
  EXPECT_GT(u(ic, jc, kc), 0.05f);
}
