// Liquid physics: hydrostatics, volume conservation, viscosity, emitters, drains, angular momentum.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/vdb_bridge.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

using namespace fiv;
using namespace fiv::fluid;

namespace {
FluidParams tank(double size_xy, double height, double dx) {
  FluidParams p = waterPreset();
  p.domain_min = {-0.5 * size_xy, -0.5 * size_xy, 0};
  p.domain_max = {0.5 * size_xy, 0.5 * size_xy, height};
  p.voxel_size = dx;
  return p;
}
InitialVolume box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  InitialVolume v;
  v.shape.type = ShapeType::kBox;
  v.shape.min_corner = lo;
  v.shape.max_corner = hi;
  return v;
}
double maxParticleSpeed(const FluidSolver& s) {
  double m = 0;
  for (const auto& v : s.particleVelocities()) m = std::max(m, v.norm());
  return m;
}
// RMS horizontal distance of the particles from the vertical axis through (0, 0).
double spreadRadius(const FluidSolver& s) {
  double r2 = 0;
  for (const auto& p : s.particlePositions()) r2 += p.x() * p.x() + p.y() * p.y();
  return std::sqrt(r2 / double(s.particlePositions().size()));
}
// The hose of config/scene_walker_hose.yaml (3 cells wide, 3 m/s, tilted up) in a domain round its
// flight.
FluidParams hoseJetDomain() {
  FluidParams p = waterPreset();
  p.domain_min = {-1.2, 1.4, 0.0};
  p.domain_max = {1.2, 2.6, 1.2};
  p.voxel_size = 0.04;
  return p;
}
Emitter hoseJet() {
  Emitter e;
  e.position = {-1.0, 2.0, 0.95};
  e.direction = Eigen::Vector3d(1, 0, 0.3).normalized();
  e.radius = 0.06;
  e.speed = 3.0;
  e.rate = M_PI * e.radius * e.radius * e.speed;
  return e;
}
}  // namespace

TEST(FluidLiquid, StillTankStaysStill) {
  FluidSolver s(tank(0.6, 0.6, 0.025));
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s.addVolume(box({-0.3, -0.3, 0}, {0.3, 0.3, 0.3})), "");
  const StepReport r = s.advanceTo(2.0);
  EXPECT_GT(r.substeps, 10);
  EXPECT_TRUE(r.converged);
  EXPECT_LE(maxParticleSpeed(s), 1e-3);
  EXPECT_LE(r.max_relative_divergence, 1e-5);
}

// Same tank with a static block standing in it (set before the liquid, so no particle starts
// inside it): the free surface meets the block's walls; spurious currents stay small.
TEST(FluidLiquid, StillTankWithStaticBlockStaysNearlyStill) {
  FluidSolver s(tank(0.6, 0.6, 0.025));
  ASSERT_EQ(s.setStaticSolid(makeBox({-0.1f, -0.1f, -0.05f}, {0.1f, 0.1f, 0.45f})), "");
  ASSERT_EQ(s.addVolume(box({-0.3, -0.3, 0}, {0.3, 0.3, 0.3})), "");
  const StepReport r = s.advanceTo(2.0);
  EXPECT_TRUE(r.converged);
  std::printf("still tank with a block: max speed after 2 s %.2e m/s\n", maxParticleSpeed(s));
  EXPECT_LE(maxParticleSpeed(s), 2e-3);  // measured 1.2e-3 (1.5e-7 without the block)
}

// Dam break (32x8x24 cells, 2 s). The liquid surface - the pressure solve's free surface and the
// output, one level set - is the particle-density level set with a global iso-shift that gives it
// the particles' volume (FluidParams::volume_matched_surface); the particles' volume is exact
// (count x (dx/2)^3). Checked here: that surface's volume, the size of the shift it needs (a
// property of the simulation: 0.21 dx without the density projection, whose unshifted level set
// then loses 16 %), and the unshifted level set as the density projection leaves it.
struct DamBreakResult {
  double worst = 0, worst_raw = 0, worst_shift = 0, xmax = 0;
  double fewest_particles = 1;  // the smallest particle count over the frames, as a fraction of the start's
};
// band: FluidParams::narrow_band_cells (0: particles everywhere). With a band the interior's fill is
// summed in float, so the carried volume holds to float rounding instead of exactly.
DamBreakResult runDamBreak(double seed_jitter, unsigned seed, int band = 0) {
  FluidParams p = tank(0.8, 0.6, 0.025);
  p.domain_min.y() = -0.1;
  p.domain_max.y() = 0.1;
  p.seed_jitter = seed_jitter;
  p.seed = seed;
  p.narrow_band_cells = band;
  FluidSolver s(p);
  DamBreakResult res;
  EXPECT_EQ(s.addVolume(box({-0.4, -0.1, 0}, {-0.1, 0.1, 0.45})), "");
  const double box_volume = 0.3 * 0.2 * 0.45;
  const double v0 = s.liquidVolume(), raw0 = s.rawLiquidVolume(), pv0 = s.particleVolume();
  EXPECT_NEAR(v0, box_volume, 0.01 * box_volume);   // the level set measures the box
  EXPECT_NEAR(pv0, box_volume, 1e-9 * box_volume);  // 8 particles per cell (jitter moves, never drops)
  const double n0 = double(s.particleCount());
  for (int f = 1; f <= 20; ++f) {
    const StepReport r = s.advanceTo(0.1 * f);
    EXPECT_LE(r.max_relative_divergence, 1e-5);
    EXPECT_NEAR(s.particleVolume(), pv0, (band ? 1e-6 : 1e-12) * pv0);  // no particle (or fill) lost or made
    res.fewest_particles = std::min(res.fewest_particles, double(s.particleCount()) / n0);
    res.worst = std::max(res.worst, std::abs(s.liquidVolume() - v0) / v0);
    res.worst_raw = std::max(res.worst_raw, std::abs(s.rawLiquidVolume() - raw0) / raw0);
    res.worst_shift = std::max(res.worst_shift, std::abs(s.surfaceIsoShift()) / p.voxel_size);
  }
  for (const auto& q : s.particlePositions()) res.xmax = std::max(res.xmax, q.x());
  std::printf("dam break (jitter %.1f, seed %u, band %d): worst volume drift of the output level set %.4f %% (iso-shift "
              "at most %.4f dx), of the unshifted level set %.3f %%; fewest particles %.3f of the start's\n",
              seed_jitter, seed, band, 100 * res.worst, res.worst_shift, 100 * res.worst_raw, res.fewest_particles);
  return res;
}

TEST(FluidLiquid, DamBreakConservesVolume) {
  const DamBreakResult r = runDamBreak(0.0, 1);
  EXPECT_GT(r.xmax, 0.3);  // the column collapsed and ran across the tank
  RecordProperty("drift_percent", std::to_string(100 * r.worst));
  RecordProperty("raw_drift_percent", std::to_string(100 * r.worst_raw));
  RecordProperty("max_shift_dx", std::to_string(r.worst_shift));
  // The bound on the output surface (the iso-shift's bisection matches the volume).
  EXPECT_LE(r.worst, 0.01);
  // The shift that match needs stays a fraction of a cell, and the unshifted density level set
  // drifts little: the density projection does the work (figures per run: docs/fluid.md).
  EXPECT_LE(r.worst_shift, 0.12);
  EXPECT_LE(r.worst_raw, 0.025);
  // Neighbouring settings (seed jitter, cfl +-10 %) are measured in docs/fluid.md, not run here:
  // each is another 10-20 s and the binary must stay under a minute on the loaded machine.
}

// Narrow-band FLIP (narrow_band_cells 3): the deep interior carried on the grid as fill, particles
// only in the band; the dam break keeps the same bounds as with particles everywhere, and the band
// holds fewer particles than the full column (the column is 12 cells wide, 18 high).
TEST(FluidLiquid, NarrowBandDamBreakConservesVolume) {
  const DamBreakResult r = runDamBreak(0.0, 1, 3);
  EXPECT_GT(r.xmax, 0.3);
  EXPECT_LE(r.worst, 0.01);
  EXPECT_LE(r.worst_shift, 0.12);
  EXPECT_LE(r.worst_raw, 0.025);
  EXPECT_LT(r.fewest_particles, 0.5);
}

// A still tank with a narrow band: the interior (cells deeper than 3 below the surface) holds no
// particles and the liquid stays still and keeps its volume.
TEST(FluidLiquid, NarrowBandStillTankStaysStill) {
  FluidParams p = tank(0.6, 0.6, 0.025);
  p.narrow_band_cells = 3;
  FluidSolver s(p);
  ASSERT_EQ(s.addVolume(box({-0.3, -0.3, 0}, {0.3, 0.3, 0.3})), "");
  const double n0 = double(s.particleCount()), v0 = s.liquidVolume(), raw0 = s.rawLiquidVolume();
  const StepReport r = s.advanceTo(1.0);
  EXPECT_TRUE(r.converged);
  EXPECT_GT(s.interiorCellCount(), 0u);
  EXPECT_LT(double(s.particleCount()), 0.4 * n0);  // 3 of the 12 cell layers and the walls' cells
  EXPECT_LE(maxParticleSpeed(s), 1e-3);           // the particles' and the interior's (grid) velocities
  EXPECT_NEAR(s.liquidVolume(), v0, 1e-3 * v0);
  EXPECT_NEAR(s.rawLiquidVolume(), raw0, 1e-2 * raw0);
}

// The particles are stored as floats (ParticleArrays) and were doubles (two Eigen::Vector3d) up to
// 1c1333c: the float layout rounds every stored position and velocity, so single particles part
// ways in the splash, but the flow's aggregates must track the double layout's. Reference: the
// dam break's centre of mass (x, z; m) and its mean speed (m/s) every 0.1 s for 1 s, printed by this
// test on the double layout (1c1333c's particles with the density tolerance of 1e-2 and the
// advection's half gravity step of this layout's advectParticles).
TEST(FluidLiquid, FloatParticlesTrackTheDoubleLayout) {
  const double ref[10][3] = {
      {-0.233472, 0.194379, 0.691419}, {-0.175096, 0.135453, 1.121645}, {-0.076713, 0.096457, 1.218827},
      {0.007894, 0.106373, 1.153690},  {0.069393, 0.132867, 0.970085},  {0.109685, 0.156109, 0.707173},
      {0.133974, 0.167716, 0.517220},  {0.140812, 0.158526, 0.561582},  {0.117586, 0.129374, 0.758973},
      {0.062523, 0.102988, 0.929985}};
  FluidParams p = tank(0.8, 0.6, 0.025);
  p.domain_min.y() = -0.1;
  p.domain_max.y() = 0.1;
  FluidSolver s(p);
  ASSERT_EQ(s.addVolume(box({-0.4, -0.1, 0}, {-0.1, 0.1, 0.45})), "");
  double worst_com = 0, worst_speed = 0;
  for (int f = 1; f <= 10; ++f) {
    s.advanceTo(0.1 * f);
    const std::vector<Eigen::Vector3d> x = s.particlePositions(), v = s.particleVelocities();
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    double speed = 0;
    for (std::size_t i = 0; i < x.size(); ++i) com += x[i], speed += v[i].norm();
    com /= double(x.size());
    speed /= double(x.size());
    std::printf("t = %.1f s: centre of mass x %.6f z %.6f m, mean speed %.6f m/s\n", 0.1 * f, com.x(), com.z(), speed);
    worst_com = std::max({worst_com, std::abs(com.x() - ref[f - 1][0]), std::abs(com.z() - ref[f - 1][1])});
    worst_speed = std::max(worst_speed, std::abs(speed - ref[f - 1][2]) / ref[f - 1][2]);
  }
  std::printf("float against double layout: centre of mass within %.2e m (%.4f dx), mean speed within %.3f %%\n",
              worst_com, worst_com / p.voxel_size, 100 * worst_speed);
  EXPECT_LE(worst_com, 0.1 * p.voxel_size);
  EXPECT_LE(worst_speed, 0.03);
}

// The particle passes split their work in fixed chunks (the sort's, P2G's slabs two apart, the
// advection's density chunks) and add partial sums in order: one and two threads give the same
// particles bit for bit.
TEST(FluidLiquid, OneAndTwoThreadsGiveTheSameParticles) {
  const auto run = [](int threads, int band) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    FluidParams p = tank(0.8, 0.6, 0.025);
    p.domain_min.y() = -0.1;
    p.domain_max.y() = 0.1;
    p.narrow_band_cells = band;
    FluidSolver s(p);
    EXPECT_EQ(s.addVolume(box({-0.4, -0.1, 0}, {-0.1, 0.1, 0.45})), "");
    s.advanceTo(0.3);
    return std::make_pair(s.particlePositions(), s.particleVelocities());
  };
  for (int band : {0, 3}) {  // particles everywhere, and a narrow band (its grid passes too)
    const auto one = run(1, band), two = run(2, band);
    ASSERT_EQ(one.first.size(), two.first.size()) << "band " << band;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < one.first.size(); ++i) differ += one.first[i] != two.first[i] || one.second[i] != two.second[i];
    EXPECT_EQ(differ, 0u) << "of " << one.first.size() << " particles, band " << band;
  }
}

// The output mesh meets the domain walls: liquid against a wall is closed on the wall plane, not
// half a cell inside it (before: a half-full box's mesh was 13 % below its volume).
TEST(FluidLiquid, HalfFullBoxMeshMeetsTheWalls) {
  GridSpec g;
  g.n = {32, 8, 24};
  g.dx = 0.025;
  g.origin = {-0.4, -0.1, 0};
  for (double h : {0.3, 0.2125}) {  // on a cell centre's level and between two
    Array3f phi(g.n.x(), g.n.y(), g.n.z());
    for (int k = 0; k < g.n.z(); ++k)
      for (int j = 0; j < g.n.y(); ++j)
        for (int i = 0; i < g.n.x(); ++i) phi(i, j, k) = float((k + 0.5) * g.dx - h);
    const Mesh m = levelSetToMesh(phi, g);
    const MeshTopology topo = analyzeTopology(m);
    EXPECT_TRUE(topo.closed());
    const double truth = 0.8 * 0.2 * h, vol = signedVolume(m);
    std::printf("half-full box (h = %.4f m): mesh volume %+.4f %% of the true volume\n", h, 100 * (vol - truth) / truth);
    EXPECT_NEAR(vol, truth, 1e-3 * truth);
    for (const auto& p : m.positions) {  // inside the box, the walls reached
      EXPECT_GE(p.x(), -0.4f - 1e-6f);
      EXPECT_LE(p.x(), 0.4f + 1e-6f);
      EXPECT_GE(p.z(), -1e-6f);
      EXPECT_LE(p.z(), float(h + 1e-3));
    }
  }
  // The solver's own output at t = 0 (particles 2 per axis per cell filling a box against three walls).
  FluidParams p = tank(0.8, 0.6, 0.025);
  p.domain_min.y() = -0.1;
  p.domain_max.y() = 0.1;
  FluidSolver s(p);
  ASSERT_EQ(s.addVolume(box({-0.4, -0.1, 0}, {-0.1, 0.1, 0.45})), "");
  const Mesh m = s.liquidSurface();
  EXPECT_TRUE(analyzeTopology(m).closed());
  const double truth = 0.3 * 0.2 * 0.45, vol = signedVolume(m);
  std::printf("dam-break column at t = 0: mesh volume %+.3f %% of the box\n", 100 * (vol - truth) / truth);
  EXPECT_NEAR(vol, truth, 0.01 * truth);
}

TEST(FluidLiquid, HoneySpreadsSlowerThanWater) {
  double radius[2][3];
  for (int h = 0; h < 2; ++h) {
    FluidParams p = h ? honeyPreset() : waterPreset();
    p.domain_min = {-0.5, -0.5, 0};
    p.domain_max = {0.5, 0.5, 0.4};
    p.voxel_size = 0.03;
    FluidSolver s(p);
    ASSERT_EQ(s.addVolume(box({-0.12, -0.12, 0}, {0.12, 0.12, 0.3})), "");
    for (int t = 0; t < 3; ++t) {
      s.advanceTo(0.2 * (t + 1));
      radius[h][t] = spreadRadius(s);
    }
  }
  for (int t = 0; t < 3; ++t) {
    RecordProperty("water_r_" + std::to_string(t), std::to_string(radius[0][t]));
    RecordProperty("honey_r_" + std::to_string(t), std::to_string(radius[1][t]));
    std::printf("t = %.1f s: spread radius water %.3f m, honey %.3f m\n", 0.2 * (t + 1), radius[0][t], radius[1][t]);
  }
  EXPECT_GT(radius[0][2], 0.15);                       // water spread out
  EXPECT_LT(radius[1][2], radius[0][2] - 0.02);        // honey measurably less
  EXPECT_LT(radius[1][1], radius[0][1]);
}

TEST(FluidLiquid, EmitterAddsItsRateAndDrainRemoves) {
  FluidParams p = tank(0.8, 0.8, 0.04);
  FluidSolver s(p);
  Emitter hose;
  hose.position = {-0.2, 0, 0.6};
  hose.direction = {1, 0, -0.5};
  hose.radius = 0.05;
  hose.speed = 1.5;
  hose.rate = 0.004;  // m^3/s
  hose.start = 0.0;
  hose.duration = 0.5;
  ASSERT_EQ(s.addEmitter(hose), "");
  Emitter bad = hose;
  bad.position = {3, 0, 0};
  EXPECT_NE(s.addEmitter(bad), "");
  s.advanceTo(1.0);
  const double vp = std::pow(p.voxel_size / p.particles_per_axis, 3);
  const double emitted = double(s.particlePositions().size()) * vp;
  EXPECT_NEAR(emitted, hose.rate * hose.duration, 0.03 * hose.rate * hose.duration);
  // the stream travelled along +x before landing
  double xm = 0;
  for (const auto& q : s.particlePositions()) xm += q.x();
  EXPECT_GT(xm / double(s.particlePositions().size()), -0.1);

  Drain d;
  d.shape.type = ShapeType::kBox;
  d.shape.min_corner = {-0.4, -0.4, 0};
  d.shape.max_corner = {0.4, 0.4, 0.2};
  ASSERT_EQ(s.addDrain(d), "");
  s.advanceTo(1.6);
  EXPECT_LT(double(s.particlePositions().size()) * vp, 0.1 * emitted);
}

// A paddle rotating about the vertical axis drives the liquid round in the same sense.
TEST(FluidLiquid, RotatingPaddleImpartsAngularMomentum) {
  for (double omega : {3.0, -3.0}) {
    FluidSolver s(tank(0.8, 0.4, 0.04));
    ASSERT_EQ(s.addVolume(box({-0.4, -0.4, 0}, {0.4, 0.4, 0.24})), "");
    const Mesh paddle0 = makeBox({-0.3f, -0.03f, 0.02f}, {0.3f, 0.03f, 0.36f});
    for (int f = 1; f <= 10; ++f) {
      const double t = 0.05 * f, ang = omega * t;
      Mesh m = paddle0;
      const Eigen::Matrix3f R = Eigen::AngleAxisf(float(ang), Eigen::Vector3f::UnitZ()).toRotationMatrix();
      m.velocities.resize(m.numVertices());
      for (std::size_t i = 0; i < m.numVertices(); ++i) {
        m.positions[i] = R * paddle0.positions[i];
        m.velocities[i] = Eigen::Vector3f(0, 0, float(omega)).cross(m.positions[i]);
      }
      ASSERT_EQ(s.addMovingSolidKeyframe(m, t), "");
      s.advanceTo(t);
    }
    double Lz = 0;
    const std::vector<Eigen::Vector3d> xs = s.particlePositions(), vs = s.particleVelocities();
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const auto& x = xs[i];
      const auto& v = vs[i];
      Lz += x.x() * v.y() - x.y() * v.x();
    }
    Lz /= double(xs.size());
    EXPECT_GT(Lz * omega, 0.0) << "omega " << omega << " Lz " << Lz;
    EXPECT_GT(std::abs(Lz), 0.01);  // m^2/s per particle
  }
}

// A free jet (the hose of config/scene_walker_hose.yaml: 3 cells wide, 3 m/s, tilted up) in 1/480 s
// sub-steps follows the ballistic parabola: the solver adds no vertical impulse beyond gravity
// (the particles' momentum against the emitted momentum plus g dt per particle that was there at
// the step's start: the emitted ones leave the nozzle at its end), and the median height of the
// particles at a given distance is the parabola's (figures before and after: docs/fluid.md "Free jets").
TEST(FluidLiquid, FreeJetFollowsTheBallisticParabola) {
  const FluidParams p = hoseJetDomain();
  FluidSolver s(p);
  const Emitter e = hoseJet();
  ASSERT_EQ(s.addEmitter(e), "");
  const Eigen::Vector3d v0 = e.speed * e.direction, g = p.gravity;
  const double dt = 1.0 / 480;
  double residual = 0;  // vertical impulse beyond gravity, summed over the steps after 0.1 s
  double weight = 0;    // particle-steps in that sum, times dt
  for (int n = 0; n < 144; ++n) {  // 0.3 s: the jet is still in the air
    Eigen::Vector3d m0 = Eigen::Vector3d::Zero();
    for (const auto& v : s.particleVelocities()) m0 += v;
    const std::size_t n0 = s.particleVelocities().size();
    s.step(dt);
    const std::size_t n1 = s.particleVelocities().size();
    Eigen::Vector3d m1 = Eigen::Vector3d::Zero();
    for (const auto& v : s.particleVelocities()) m1 += v;
    if (n * dt < 0.1) continue;
    residual += (m1 - m0 - double(n1 - n0) * v0 - double(n0) * g * dt).z();
    weight += double(n1) * dt;
  }
  const double accel = residual / weight;
  std::vector<double> dz;  // particles 0.05-0.25 s downstream: height above the parabola
  for (const auto& x : s.particlePositions()) {
    const double t = (x.x() - e.position.x()) / v0.x();
    if (t < 0.05 || t > 0.25) continue;
    dz.push_back(x.z() - (e.position.z() + v0.z() * t + 0.5 * g.z() * t * t));
  }
  ASSERT_GT(dz.size(), 500u);
  std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
  const double median = dz[dz.size() / 2];
  std::printf("free jet, 1/480 s steps: vertical acceleration beyond gravity %+.4f m/s^2, median height above "
              "the parabola %+.2f cm (%zu particles)\n", accel, 100 * median, dz.size());
  EXPECT_LE(std::abs(accel), 0.1);
  EXPECT_LE(std::abs(median), 0.01);
}

// The same jet in the solver's own sub-steps (the default CFL, advanced frame by frame as the
// pipeline does): the sub-step's gravity is integrated, not taken whole at its end, so the jet
// stays on its parabola and keeps its top edge (before: the particles fell 1/2 g dt per second of
// flight below it; figures: docs/fluid.md "Free jets").
TEST(FluidLiquid, FreeJetInFrameStepsKeepsItsTopEdge) {
  const FluidParams p = hoseJetDomain();
  FluidSolver s(p);
  const Emitter e = hoseJet();
  ASSERT_EQ(s.addEmitter(e), "");
  const Eigen::Vector3d v0 = e.speed * e.direction, g = p.gravity;
  double dt_max = 0;  // of the last frame
  for (int f = 1; f <= 9; ++f) dt_max = s.advanceTo(f / 30.0).dt_max;  // 0.3 s
  // At a given x, the free jet's disc (tilted by the nozzle's elevation a) reaches
  // r (cos a + sin a vz(t) / vx) above the parabola.
  const double sa = e.direction.z(), ca = std::sqrt(1 - sa * sa);
  std::vector<double> dz, top;
  for (const auto& x : s.particlePositions()) {
    const double t = (x.x() - e.position.x()) / v0.x();
    if (t < 0.05 || t > 0.25) continue;
    const double h = x.z() - (e.position.z() + v0.z() * t + 0.5 * g.z() * t * t);
    dz.push_back(h);
    top.push_back(h / (e.radius * (ca + sa * (v0.z() + g.z() * t) / v0.x())));
  }
  ASSERT_GT(dz.size(), 500u);
  std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
  const std::size_t k98 = top.size() * 98 / 100;
  std::nth_element(top.begin(), top.begin() + k98, top.end());
  std::printf("free jet, sub-steps up to %.1f ms: median height above the parabola %+.2f cm, top edge (p98) %.2f of "
              "the free jet's (a uniform disc: 0.87; %zu particles)\n",
              1e3 * dt_max, 100 * dz[dz.size() / 2], top[k98], dz.size());
  EXPECT_GT(dt_max, 0.006);  // the CFL's sub-steps, not fine ones
  EXPECT_LE(std::abs(dz[dz.size() / 2]), 0.003);
  EXPECT_GE(top[k98], 0.92);
}
