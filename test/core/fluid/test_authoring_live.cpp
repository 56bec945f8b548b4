// Live authoring of emitters (issue 8, interactive authoring): an emitter moved on a running
// solver deposits fluid at its new place only, a disabled one deposits none, a re-enabled one
// resumes; bad edits are rejected with the reason and leave the emitter as it was.
#include "fluid_in_video/fluid/fluid_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace fiv::fluid;

namespace {
// 1 x 1 x 1 m box of 5 cm cells, no gravity: emitted fluid stays where the emitter put it,
// carried only by its own velocity.
FluidParams box(FluidKind kind) {
  FluidParams p = kind == FluidKind::kLiquid ? waterPreset() : smokePreset();
  p.kind = kind;
  p.domain_min = {0, 0, 0};
  p.domain_max = {1, 1, 1};
  p.voxel_size = 0.05;
  p.gravity = {0, 0, 0};
  p.buoyancy_density = p.buoyancy_temperature = 0.0;
  p.density_dissipation = p.temperature_dissipation = 0.0;
  return p;
}
Emitter hose(const Eigen::Vector3d& at, const Eigen::Vector3d& dir) {
  Emitter e;
  e.position = at;
  e.direction = dir;
  e.radius = 0.06;
  e.speed = 0.5;
  e.rate = 0.02;  // m^3/s: 1280 particles/s of (2.5 cm)^3
  return e;
}
// Smoke mass (density * dx^3) in cells whose centre is within r of c.
double smokeNear(const FluidSolver& s, const Eigen::Vector3d& c, double r) {
  const fiv::VoxelGrid g = s.smokeDensity();
  double m = 0;
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i)
        if ((g.centre(i, j, k).cast<double>() - c).norm() <= r) m += g.at(i, j, k) * std::pow(g.voxel_size, 3);
  return m;
}
}  // namespace

TEST(FluidAuthoringLive, MovedLiquidEmitterDepositsAtTheNewPlace) {
  FluidSolver s(box(FluidKind::kLiquid));
  ASSERT_TRUE(s.ok());
  const Eigen::Vector3d a(0.25, 0.5, 0.5), b(0.75, 0.5, 0.5);
  ASSERT_EQ(s.addEmitter(hose(a, {0, 0, 1})), "");
  s.advanceTo(0.2);
  const std::size_t n0 = s.particlePositions().size();
  ASSERT_GT(n0, 150u);  // ~256
  for (const auto& p : s.particlePositions()) ASSERT_LT((p - a).norm(), 0.3) << "particle far from the first place";

  // Move to b and turn it to -x: every new particle is near b, on its -x side. The solver keeps
  // its particles sorted by cell, so new ones are told apart by place (a and b are 0.5 m apart),
  // not by index.
  ASSERT_EQ(s.moveEmitter(0, b, {-2, 0, 0}), "");
  EXPECT_NEAR(s.emitters()[0].direction.norm(), 1.0, 1e-12);  // normalized
  EXPECT_NEAR((s.emitters()[0].position - b).norm(), 0.0, 1e-12);
  s.advanceTo(0.4);
  const auto& px = s.particlePositions();
  ASSERT_GT(px.size(), n0 + 150u);
  // The old particles fall and spread on a's side; every particle on b's side is new and near b.
  std::size_t a_side = 0, b_side = 0, b_side_far = 0;
  double mean_dx = 0;
  for (const auto& p : px) {
    if (p.x() < 0.5) {
      ++a_side;
      continue;
    }
    ++b_side;
    if ((p - b).norm() >= 0.3) ++b_side_far;
    mean_dx += p.x() - b.x();
  }
  mean_dx /= double(std::max<std::size_t>(b_side, 1));
  std::printf("moved emitter: %zu new particles, %zu on a's side, %zu on b's side (%zu of them over 0.3 m from b), "
              "mean x offset from b %.3f m\n",
              px.size() - n0, a_side, b_side, b_side_far, mean_dx);
  EXPECT_EQ(a_side, n0);  // the first place gains nothing after the move
  EXPECT_EQ(b_side, px.size() - n0);
  EXPECT_EQ(b_side_far, 0u);
  EXPECT_LT(mean_dx, -0.01);  // they travel along the new direction (-x)
}

TEST(FluidAuthoringLive, DisabledLiquidEmitterDepositsNothingAndResumes) {
  FluidSolver s(box(FluidKind::kLiquid));
  const Eigen::Vector3d a(0.5, 0.5, 0.5);
  ASSERT_EQ(s.addEmitter(hose(a, {0, 0, 1})), "");
  ASSERT_EQ(s.addEmitter(hose({0.2, 0.2, 0.2}, {1, 0, 0})), "");
  EXPECT_TRUE(s.emitterEnabled(0));
  ASSERT_EQ(s.setEmitterEnabled(0, false), "");
  ASSERT_EQ(s.setEmitterEnabled(1, false), "");
  EXPECT_FALSE(s.emitterEnabled(0));
  s.advanceTo(0.3);
  EXPECT_EQ(s.particlePositions().size(), 0u);  // both off: nothing at all

  ASSERT_EQ(s.setEmitterEnabled(0, true), "");  // only emitter 0 back on
  s.advanceTo(0.6);
  const std::size_t n = s.particlePositions().size();
  EXPECT_GT(n, 250u);  // 0.3 s x 1280 particles/s = ~384
  for (const auto& p : s.particlePositions()) EXPECT_LT((p - a).norm(), 0.35) << "particle from the disabled emitter";
}

TEST(FluidAuthoringLive, BadEditsAreRejectedAndChangeNothing) {
  FluidSolver s(box(FluidKind::kLiquid));
  const Eigen::Vector3d a(0.5, 0.5, 0.5);
  ASSERT_EQ(s.addEmitter(hose(a, {0, 0, 1})), "");
  EXPECT_NE(s.moveEmitter(0, {1.5, 0.5, 0.5}, {0, 0, 1}), "");  // outside the domain
  EXPECT_NE(s.moveEmitter(0, {0.4, 0.5, 0.5}, {0, 0, 0}), "");  // no direction
  EXPECT_NE(s.moveEmitter(0, {NAN, 0.5, 0.5}, {0, 0, 1}), "");
  EXPECT_NE(s.moveEmitter(1, a, {0, 0, 1}), "");  // no such emitter
  EXPECT_NE(s.setEmitterEnabled(3, false), "");
  EXPECT_NEAR((s.emitters()[0].position - a).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.emitters()[0].direction - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(s.emitterEnabled(0));
}

TEST(FluidAuthoringLive, SmokeEmitterMovedAndDisabled) {
  FluidSolver s(box(FluidKind::kSmoke));
  ASSERT_TRUE(s.ok());
  const Eigen::Vector3d a(0.25, 0.5, 0.3), b(0.75, 0.5, 0.3);
  Emitter e = hose(a, {0, 0, 1});
  e.radius = 0.1;
  e.rate = 1.0;
  ASSERT_EQ(s.addEmitter(e), "");
  ASSERT_EQ(s.setEmitterEnabled(0, false), "");
  s.advanceTo(0.2);
  EXPECT_EQ(s.totalSmoke(), 0.0);  // disabled: no smoke at all

  ASSERT_EQ(s.setEmitterEnabled(0, true), "");
  s.advanceTo(0.4);
  const double m_a = s.totalSmoke();
  ASSERT_GT(m_a, 0.1);  // ~0.2 s x 1.0 per second
  const double near_a = smokeNear(s, a, 0.22);
  EXPECT_GT(near_a, 0.9 * m_a);
  ASSERT_EQ(s.moveEmitter(0, b, {0, 0, 1}), "");
  s.advanceTo(0.6);
  const double added = s.totalSmoke() - m_a, near_b = smokeNear(s, b, 0.22);
  std::printf("smoke: %.3f at a, %.3f added after the move, %.3f of it near b; near a %.3f -> %.3f\n", m_a, added,
              near_b / added, near_a, smokeNear(s, a, 0.22));
  ASSERT_GT(added, 0.1);
  EXPECT_GT(near_b, 0.9 * added);                       // the new smoke is at b
  // None was added at a (still emitting there would add ~m_a; advection is not exactly
  // conservative: measured +2.6 %).
  EXPECT_LT(smokeNear(s, a, 0.22), near_a + 0.1 * m_a);
}
