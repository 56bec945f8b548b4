// The particle surface (anisotropic kernels): a still pool is flat (normals, height) and meets the
// domain walls square; a thin sheet and a jet beside a pool keep their volume and stay whole, and
// a jet in single file reads as a continuous stream of drops. Particles: the solver's (a still
// pool) or a jittered lattice of its spacing (2 per 4 cm cell).
#include "fluid_in_video/fluid/particle_surface.h"

#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/free_jet.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace {

using fiv::Mesh;
using fiv::VoxelGrid;
using fiv::fluid::ParticleSurfaceParams;
using fiv::fluid::levelSetSurface;
using fiv::fluid::particleLevelSet;

constexpr double kSpacing = 0.02;  // m: 4 cm cells, 2 particles per axis
constexpr double kPi = 3.14159265358979323846;

// Lattice points of spacing kSpacing inside `inside`, each moved by up to `jitter` spacings.
template <class F>
void addLattice(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double jitter, unsigned seed, F inside,
                std::vector<Eigen::Vector3d>* out) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * kSpacing, jitter * kSpacing);
  for (double z = lo.z() + kSpacing / 2; z < hi.z(); z += kSpacing)
    for (double y = lo.y() + kSpacing / 2; y < hi.y(); y += kSpacing)
      for (double x = lo.x() + kSpacing / 2; x < hi.x(); x += kSpacing) {
        const Eigen::Vector3d p(x, y, z);
        if (inside(p)) out->push_back(p + Eigen::Vector3d(u(rng), u(rng), u(rng)));
      }
}

// Liquid volume (m^3) of the level set's cells whose centre lies in [lo, hi] (cells smeared over
// one voxel, as the solver counts).
double volumeIn(const VoxelGrid& g, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  double v = 0;
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const Eigen::Vector3f c = g.centre(x, y, z);
        if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all())
          v += std::clamp(0.5 - g.at(x, y, z) / g.voxel_size, 0.0, 1.0);
      }
  return v * std::pow(g.voxel_size, 3);
}

// Height of the zero crossing of the column at (x, y), linear between cell centres.
double surfaceHeight(const VoxelGrid& g, float x, float y) {
  const int i = int(std::lround((x - g.origin.x()) / g.voxel_size)), j = int(std::lround((y - g.origin.y()) / g.voxel_size));
  for (int k = g.dims.z() - 2; k >= 0; --k) {
    const float a = g.at(i, j, k), b = g.at(i, j, k + 1);
    if (a <= 0.f && b > 0.f) return g.origin.z() + g.voxel_size * (k + a / (a - b));
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// Area-weighted RMS angle (degrees) of the mesh's triangles from +z, over those above z_min and
// more than `margin` inside [lo, hi] in x and y.
double normalSpreadDeg(const Mesh& m, float z_min, const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, float margin) {
  double wsum = 0, w2 = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const Eigen::Vector3f ctr = (a + b + c) / 3.f;
    if (ctr.z() < z_min || ctr.x() < lo.x() + margin || ctr.x() > hi.x() - margin || ctr.y() < lo.y() + margin ||
        ctr.y() > hi.y() - margin)
      continue;
    const Eigen::Vector3f n = (b - a).cross(c - a);
    const double area = 0.5 * n.norm();
    const double angle = std::acos(std::clamp(double(n.normalized().z()), -1.0, 1.0));
    wsum += area;
    w2 += area * angle * angle;
  }
  return wsum > 0 ? std::sqrt(w2 / wsum) * 180.0 / kPi : std::numeric_limits<double>::quiet_NaN();
}

double insideShare(const VoxelGrid& g, const std::vector<Eigen::Vector3d>& pts) {
  int n = 0;
  for (const auto& p : pts) n += g.sample(p.cast<float>()) < 0.f;
  return double(n) / pts.size();
}

// A pool z in [0, 0.16] filling a 1.0 x 0.8 domain (walls on every side, floor below), from the
// solver after 1 s at rest, and as a lattice jittered by up to 0.15 spacings.
TEST(ParticleSurface, StillPoolIsFlatAndMeetsTheWallsSquare) {
  const Eigen::Vector3d lo(-0.5, -0.4, 0.0), hi(0.5, 0.4, 0.6);
  fiv::fluid::FluidParams fp = fiv::fluid::waterPreset();
  fp.domain_min = lo;
  fp.domain_max = hi;
  fiv::fluid::FluidSolver solver(fp);
  fiv::fluid::InitialVolume pool;
  pool.shape.min_corner = lo;
  pool.shape.max_corner = Eigen::Vector3d(hi.x(), hi.y(), 0.16);
  ASSERT_EQ(solver.addVolume(pool), "");
  solver.advanceTo(1.0);
  std::vector<Eigen::Vector3d> jittered;
  addLattice(lo, Eigen::Vector3d(hi.x(), hi.y(), 0.16), 0.15, 7, [](const Eigen::Vector3d&) { return true; }, &jittered);
  const std::vector<Eigen::Vector3d> simulated = solver.particlePositions();
  for (const std::vector<Eigen::Vector3d>* pts : {&simulated, static_cast<const std::vector<Eigen::Vector3d>*>(&jittered)}) {
    std::string err;
    const VoxelGrid g = particleLevelSet(*pts, kSpacing, lo, hi, ParticleSurfaceParams(), &err);
    ASSERT_TRUE(err.empty()) << err;
    const Mesh m = levelSetSurface(g);
    const double spread = normalSpreadDeg(m, 0.08f, {-0.5f, -0.4f}, {0.5f, 0.4f}, 0.04f);
    EXPECT_LE(spread, 2.0);
    // Height in the middle and against the walls: the 0.16 m of the pool.
    const double mid = surfaceHeight(g, 0.01f, 0.01f);
    EXPECT_NEAR(mid, 0.16, 0.003);
    for (const Eigen::Vector2f& w : {Eigen::Vector2f(-0.49f, 0.01f), Eigen::Vector2f(0.49f, 0.01f),
                                     Eigen::Vector2f(0.01f, -0.39f), Eigen::Vector2f(0.01f, 0.39f)})
      EXPECT_NEAR(surfaceHeight(g, w.x(), w.y()), mid, 0.003) << "at the wall " << w.transpose();
    // A signed distance: the band's depth below the surface and on the floor, the distance above it.
    EXPECT_FLOAT_EQ(g.sample({0.01f, 0.01f, 0.01f}), -g.background);
    EXPECT_FLOAT_EQ(g.sample({0.01f, 0.01f, 0.09f}), -g.background);
    EXPECT_NEAR(g.sample({0.01f, 0.01f, 0.19f}), 0.19 - mid, 0.003);
    std::printf("%s pool: normal spread %.3f deg, height %.4f m, %zu particles\n", pts == &jittered ? "jittered" : "solver's",
                spread, mid, pts->size());
  }
}

// A shallow pool plus, above it and apart from each other, a sheet two particles thick (tilted 30
// degrees), a jet three particles across and a jet in single file.
TEST(ParticleSurface, ThinSheetAndJetKeepTheirVolume) {
  const Eigen::Vector3d lo(-0.8, -0.4, 0.0), hi(0.8, 0.4, 0.8);
  std::vector<Eigen::Vector3d> pool, sheet, jet, line;
  addLattice(lo, Eigen::Vector3d(hi.x(), hi.y(), 0.08), 0.3, 11, [](const Eigen::Vector3d&) { return true; }, &pool);
  const Eigen::Vector3d su(std::cos(kPi / 6), 0, std::sin(kPi / 6)), sv(0, 1, 0), sn = su.cross(sv);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> jit(-0.2 * kSpacing, 0.2 * kSpacing);
  auto jitter = [&] { return Eigen::Vector3d(jit(rng), jit(rng), jit(rng)); };
  for (double a = -0.14; a <= 0.14; a += kSpacing)
    for (double b = -0.2; b <= 0.2; b += kSpacing)
      for (double c : {-0.5, 0.5}) sheet.push_back(Eigen::Vector3d(-0.4, 0, 0.45) + a * su + b * sv + c * kSpacing * sn + jitter());
  addLattice(Eigen::Vector3d(0.15, -1.5 * kSpacing, 0.45 - 1.5 * kSpacing), Eigen::Vector3d(0.65, 1.5 * kSpacing, 0.45 + 1.5 * kSpacing),
             0.2, 13, [](const Eigen::Vector3d&) { return true; }, &jet);
  for (double x = 0.15; x < 0.65; x += kSpacing) line.push_back(Eigen::Vector3d(x, 0.0, 0.7) + jitter());
  std::vector<Eigen::Vector3d> all = pool;
  for (const auto* part : {&sheet, &jet, &line}) all.insert(all.end(), part->begin(), part->end());
  std::string err;
  fiv::fluid::ParticleSurfaceStats stats;
  const VoxelGrid g = particleLevelSet(all, kSpacing, lo, hi, ParticleSurfaceParams(), &err, &stats);
  ASSERT_TRUE(err.empty()) << err;
  const double cell = std::pow(kSpacing, 3);
  const double v_sheet = volumeIn(g, {-0.7f, -0.35f, 0.25f}, {-0.1f, 0.35f, 0.7f}) / (sheet.size() * cell);
  const double v_jet = volumeIn(g, {0.05f, -0.2f, 0.3f}, {0.75f, 0.2f, 0.6f}) / (jet.size() * cell);
  const double v_pool = volumeIn(g, {-0.8f, -0.4f, 0.f}, {0.8f, 0.4f, 0.2f}) / (pool.size() * cell);
  EXPECT_NEAR(v_sheet, 1.0, 0.1);
  EXPECT_NEAR(v_jet, 1.0, 0.1);
  EXPECT_NEAR(v_pool, 1.0, 0.02);
  // Whole: the particles of the sheet and the jet are inside the surface; the single file is drops
  // that touch (a continuous stream), every one of its particles inside.
  EXPECT_GE(insideShare(g, sheet), 0.95);
  EXPECT_GE(insideShare(g, jet), 0.9);
  EXPECT_EQ(insideShare(g, line), 1.0);
  EXPECT_GE(stats.drops, line.size());
  std::printf("volume kept: sheet %.3f, jet %.3f, pool %.3f; inside: sheet %.3f, jet %.3f, single file %.3f (%zu drops)\n",
              v_sheet, v_jet, v_pool, insideShare(g, sheet), insideShare(g, jet), insideShare(g, line), stats.drops);
}

// The hose's jet of config/scene_walker_hose.yaml in an empty box, 0.35 s after it starts, seen
// from the side (along y, as the walker's camera sees it; orthographic): along the free jet's
// centre (free_jet.h) 0.02-0.3 s from the nozzle, the share of the free jet's width in the plane
// of the bend (its rim's extent across the path, which thins as the path turns) where the line of
// sight meets the particle surface, in 8 bins from the top edge to the bottom. The old measure's
// width, 2 x the nozzle's radius all along, is printed beside it: the particles are not there at
// the top edge (their top follows the free jet's, p98 printed by time).
TEST(ParticleSurface, FreeJetIsCoveredAcrossItsWidth) {
  fiv::fluid::FluidParams fp = fiv::fluid::waterPreset();
  fp.domain_min = {-1.2, 1.4, 0.0};
  fp.domain_max = {1.2, 2.6, 1.2};
  fp.voxel_size = 0.04;
  fiv::fluid::FluidSolver solver(fp);
  fiv::fluid::Emitter e;
  e.position = {-1.0, 2.0, 0.95};
  e.direction = Eigen::Vector3d(1, 0, 0.3).normalized();
  e.radius = 0.06;
  e.speed = 3.0;
  e.rate = 0.034;
  ASSERT_EQ(solver.addEmitter(e), "");
  solver.advanceTo(0.35);
  std::string err;
  const VoxelGrid g = fiv::fluid::liquidSurfaceLevelSet(solver, ParticleSurfaceParams(), &err);
  ASSERT_TRUE(err.empty()) << err;
  const fiv::fluid::FreeJet jet(e, fp.gravity);
  const auto liquidOnSight = [&](const Eigen::Vector3d& q) {  // along y through q, within the jet's width
    for (double y = e.position.y() - 1.5 * e.radius; y <= e.position.y() + 1.5 * e.radius; y += 0.005)
      if (g.sample(Eigen::Vector3f(float(q.x()), float(y), float(q.z()))) < 0.f) return true;
    return false;
  };
  std::array<int, 8> hit{}, n{};
  int hit_2r = 0, n_2r = 0;
  for (double t = 0.02; t <= 0.3; t += 0.005) {
    const Eigen::Vector3d c = jet.centre(t), v = jet.velocity(t);
    const Eigen::Vector3d up = Eigen::Vector3d(-v.z(), 0, v.x()).normalized();  // in the bend's plane, across the path
    double lo = 1e9, hi = -1e9;
    for (int k = 0; k < 64; ++k) {
      const double s = (jet.rim(t, 2 * kPi * k / 64) - c).dot(up);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    for (double s = hi; s >= lo; s -= 0.001) {
      const int bin = std::min(7, int((hi - s) / (hi - lo) * 8));
      ++n[bin];
      hit[bin] += liquidOnSight(c + s * up);
    }
    for (double s = e.radius; s >= -e.radius; s -= 0.001) ++n_2r, hit_2r += liquidOnSight(c + s * up);
  }
  int all_hit = 0, all_n = 0;
  std::printf("free jet, side view: covered top to bottom");
  for (int b = 0; b < 8; ++b) {
    all_hit += hit[b], all_n += n[b];
    std::printf(" %.0f", 100.0 * hit[b] / n[b]);
  }
  const double share = double(all_hit) / all_n, top = double(hit[0]) / n[0], bottom = double(hit[7]) / n[7];
  std::printf(" %%, all %.1f %% (of 2 r: %.1f %%)\n", 100 * share, 100.0 * hit_2r / n_2r);
  EXPECT_GE(share, 0.9);
  EXPECT_GE(top, 0.6);
  EXPECT_GE(bottom, 0.6);
  for (int b = 1; b < 7; ++b) EXPECT_GE(double(hit[b]) / n[b], 0.9) << "bin " << b;
}

TEST(ParticleSurface, BadInputIsAnError) {
  const Eigen::Vector3d lo(0, 0, 0), hi(1, 1, 1);
  std::string err;
  EXPECT_TRUE(particleLevelSet({{0.5, 0.5, std::nan("")}}, kSpacing, lo, hi, ParticleSurfaceParams(), &err).data.empty());
  EXPECT_NE(err.find("finite"), std::string::npos) << err;
  ParticleSurfaceParams bad;
  bad.iso_value = 1.5;
  EXPECT_TRUE(particleLevelSet({{0.5, 0.5, 0.5}}, kSpacing, lo, hi, bad, &err).data.empty());
  EXPECT_NE(err.find("iso_value"), std::string::npos) << err;
  EXPECT_TRUE(particleLevelSet({}, kSpacing, hi, lo, ParticleSurfaceParams(), &err).data.empty());
  // No particles: air everywhere, no mesh.
  const VoxelGrid air = particleLevelSet({}, kSpacing, lo, hi, ParticleSurfaceParams(), &err);
  ASSERT_FALSE(air.data.empty());
  for (float d : air.data) ASSERT_GT(d, 0.f);
  EXPECT_TRUE(levelSetSurface(air).empty());
}

}  // namespace
