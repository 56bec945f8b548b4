// Variational pressure projection (Batty, Bertails, Bridson 2007): face fractions and
// discrete incompressibility with static and moving solids.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/multigrid.h"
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

// ---------------------------------------------------------------------------------------------
// MGPCG (multigrid.h): a symmetric preconditioner, the same answer as the IC-PCG baseline, and
// iteration counts that stay nearly flat as the grid is refined.
namespace {
// Pool of depth `depth` (fraction of the height) with a moving sphere half immersed; random
// velocity; n^3 cells over a unit-ish box.
struct PoolScene {
  GridSpec g;
  SolidField solid;
  FaceWeights fw;
  Array3f phi, u, v, w;
};
PoolScene poolScene(int n, bool with_sphere, bool free_surface) {
  PoolScene s;
  s.g = makeGrid(n, 1.2 / n);
  Mesh sphere = makeEllipsoid({0.05f, 0.f, 0.55f}, {0.21f, 0.21f, 0.21f});
  sphere.velocities.assign(sphere.numVertices(), Eigen::Vector3f(1.f, 0.f, 0.f));
  if (with_sphere) rasterizeSolid(sphere, s.g, &s.solid);
  else s.solid.clear(s.g, 1.f);
  computeFaceWeights(s.g, s.solid, false, &s.fw);
  s.phi.resize(n, n, n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        s.phi(i, j, k) = free_surface ? float((k + 0.5) * s.g.dx - 0.6) : -1.f;
        float c = 0;
        for (int q = 0; q < 8; ++q) c += s.solid.phi(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2));
        if (c < 0) s.phi(i, j, k) = std::min(s.phi(i, j, k), float(-0.5 * s.g.dx));
      }
  randomVelocity(s.g, 7, &s.u, &s.v, &s.w);
  return s;
}
PressureStats solvePool(PoolScene s, PressureSolver solver, double tol, Array3f* q = nullptr) {
  PressureParams pp;
  pp.tolerance = tol;
  pp.solver = solver;
  pp.max_iterations = 5000;
  return projectPressure(s.g, s.fw, s.solid, &s.phi, false, pp, &s.u, &s.v, &s.w, nullptr, nullptr, nullptr, q);
}
}  // namespace

TEST(FluidPressure, MultigridVCycleIsSymmetricPositiveDefinite) {
  // A 20 x 12 x 16 grid (odd coarse sizes on the way down) with air, solid and fluid cells.
  const Eigen::Vector3i n(20, 12, 16);
  const int nc = n.prod();
  std::vector<unsigned char> label(nc, kMgFluid);
  std::vector<float> wu((n.x() + 1) * n.y() * n.z(), 1.f), wv(n.x() * (n.y() + 1) * n.z(), 1.f),
      ww(n.x() * n.y() * (n.z() + 1), 1.f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  for (float& x : wu) x = U(rng) < 0.2f ? U(rng) : 1.f;  // fractional faces
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const int c = i + n.x() * (j + n.y() * k);
        if (k >= 12) label[c] = kMgAir;
        else if (i >= 8 && i < 11 && j >= 4 && j < 7 && k < 6) label[c] = kMgSolid;
      }
  // Operator of the labels and weights (walls closed).
  std::vector<int> id(nc, -1), cell_of;
  for (int c = 0; c < nc; ++c)
    if (label[c] == kMgFluid) {
      id[c] = int(cell_of.size());
      cell_of.push_back(c);
    }
  std::vector<Eigen::Triplet<double>> t;
  for (int r = 0; r < int(cell_of.size()); ++r) {
    const int c = cell_of[r], i = c % n.x(), j = (c / n.x()) % n.y(), k = c / (n.x() * n.y());
    double d = 0;
    const auto face = [&](float wf, int a, int b, int e) {
      if (a < 0 || b < 0 || e < 0 || a >= n.x() || b >= n.y() || e >= n.z()) return;
      const int o = a + n.x() * (b + n.y() * e);
      if (label[o] == kMgSolid) return;
      d += wf;
      if (label[o] == kMgFluid) t.emplace_back(r, id[o], -wf);
    };
    const auto U3 = [&](const std::vector<float>& w, int sx, int sy, int a, int b, int e) { return w[a + sx * (b + sy * e)]; };
    face(U3(wu, n.x() + 1, n.y(), i, j, k), i - 1, j, k);
    face(U3(wu, n.x() + 1, n.y(), i + 1, j, k), i + 1, j, k);
    face(U3(wv, n.x(), n.y() + 1, i, j, k), i, j - 1, k);
    face(U3(wv, n.x(), n.y() + 1, i, j + 1, k), i, j + 1, k);
    face(U3(ww, n.x(), n.y(), i, j, k), i, j, k - 1);
    face(U3(ww, n.x(), n.y(), i, j, k + 1), i, j, k + 1);
    t.emplace_back(r, r, d);
  }
  Eigen::SparseMatrix<double> A(int(cell_of.size()), int(cell_of.size()));
  A.setFromTriplets(t.begin(), t.end());
  MultigridPreconditioner mg;
  mg.build(n, cell_of, label, wu, wv, ww, false, A);
  EXPECT_GE(mg.levels(), 3);
  std::normal_distribution<double> N(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd x(A.rows()), y(A.rows()), Mx, My;
    for (int q = 0; q < x.size(); ++q) {
      x[q] = N(rng);
      y[q] = N(rng);
    }
    mg.apply(x, &Mx);
    mg.apply(y, &My);
    const double a = y.dot(Mx), b = x.dot(My);
    // Symmetric up to rounding: the V-cycle runs in float (measured 4.5e-9 relative; an
    // unsymmetric cycle, e.g. post-smoothing in the pre-smoothing order, is off by ~1e-2).
    EXPECT_NEAR(a, b, 1e-6 * (std::abs(a) + std::abs(b)) + 1e-12);
    EXPECT_GT(x.dot(Mx), 0.0);                                      // positive
    EXPECT_GT(y.dot(My), 0.0);
  }
}

TEST(FluidPressure, MultigridMatchesIncompleteCholesky) {
  for (bool free_surface : {true, false}) {  // with a free surface, and a closed full tank (null space)
    const PoolScene s = poolScene(24, true, free_surface);
    Array3f qm, qi;
    const PressureStats m = solvePool(s, PressureSolver::kMultigrid, 1e-9, &qm);
    const PressureStats ic = solvePool(s, PressureSolver::kIncompleteCholesky, 1e-9, &qi);
    ASSERT_TRUE(m.converged) << "free surface " << free_surface;
    EXPECT_TRUE(m.multigrid);
    EXPECT_FALSE(m.fallback);
    ASSERT_TRUE(ic.converged);
    EXPECT_LT(m.iterations, ic.iterations);
    // Same pressure (up to the constant of a closed tank).
    double mean = 0, scale = 0;
    int cnt = 0;
    for (std::size_t c = 0; c < qm.a.size(); ++c)
      if (qi.a[c] != 0.f || qm.a[c] != 0.f) {
        mean += double(qm.a[c]) - qi.a[c];
        scale = std::max(scale, double(std::abs(qi.a[c])));
        ++cnt;
      }
    mean = free_surface ? 0.0 : mean / std::max(cnt, 1);
    double err = 0;
    for (std::size_t c = 0; c < qm.a.size(); ++c)
      if (qi.a[c] != 0.f || qm.a[c] != 0.f) err = std::max(err, std::abs(double(qm.a[c]) - qi.a[c] - mean));
    EXPECT_LE(err, 1e-4 * scale) << "free surface " << free_surface;
    std::printf("pool 24^3 %s: MGPCG %d iterations (%d levels), IC-PCG %d; max |dq| %.2e of %.2e\n",
                free_surface ? "free surface" : "closed", m.iterations, m.levels, ic.iterations, err, scale);
  }
}

TEST(FluidPressure, MultigridIterationsNearlyFlatUnderRefinement) {
  // Iterations to 1e-6 at 16^3, 32^3, 64^3 with a free surface and a moving sphere. IC-PCG
  // doubles with each doubling of n (measured 23 / 44); MGPCG measured 4 / 5 / 5 here.
  int it[3], ic[3];
  for (int l = 0; l < 3; ++l) {
    const PoolScene s = poolScene(16 << l, true, true);
    const PressureStats m = solvePool(s, PressureSolver::kMultigrid, 1e-6);
    ASSERT_TRUE(m.converged);
    it[l] = m.iterations;
    ic[l] = l < 2 ? solvePool(s, PressureSolver::kIncompleteCholesky, 1e-6).iterations : 0;
    std::printf("n = %d: MGPCG %d iterations, IC-PCG %d\n", 16 << l, it[l], ic[l]);
  }
  EXPECT_LE(it[2], 20);
  EXPECT_LE(double(it[2]), 1.6 * it[0]);  // nearly flat: x4 in n, at most x1.6 in iterations
  EXPECT_GE(double(ic[1]), 1.6 * ic[0]);  // the baseline is not (it roughly doubles)
}
