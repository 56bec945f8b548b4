// Smoke: buoyant plume around a static sphere, deflected by a moving one; no smoke in solids.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/fluid_solver.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using namespace fiv;
using namespace fiv::fluid;

namespace {
FluidParams smokeBox() {
  FluidParams p = smokePreset();
  p.domain_min = {-0.5, -0.3, 0};
  p.domain_max = {0.5, 0.3, 1.2};
  p.voxel_size = 0.05;
  return p;
}
Emitter source() {
  Emitter e;
  e.position = {0, 0, 0.08};
  e.direction = {0, 0, 1};
  e.radius = 0.1;
  e.speed = 0.5;
  e.rate = 0.02;  // density * m^3 / s: about 1.3 density units in the rising column
  e.temperature = 10;
  return e;
}
struct Moments {
  double mass = 0, x = 0, z = 0, above = 0, ux = 0;  // ux: density-weighted mean x velocity
};
Moments moments(const FluidSolver& s, double z_above) {
  Moments m;
  const auto& g = s.grid();
  const auto& d = s.density();
  for (int k = 0; k < d.nz; ++k)
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i) {
        const double v = d(i, j, k);
        const Eigen::Vector3d c = g.origin + g.dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        m.mass += v;
        m.x += v * c.x();
        m.z += v * c.z();
        m.ux += v * 0.5 * (s.u()(i, j, k) + s.u()(i + 1, j, k));
        if (c.z() > z_above) m.above += v;
      }
  m.x /= m.mass;
  m.z /= m.mass;
  m.ux /= m.mass;
  m.above /= m.mass;
  return m;
}
Mesh sphereAt(double x, double z, double r, double vx) {
  Mesh m = makeEllipsoid({float(x), 0.f, float(z)}, {float(r), float(r), float(r)});
  m.velocities.assign(m.numVertices(), Eigen::Vector3f(float(vx), 0, 0));
  return m;
}
}  // namespace

TEST(FluidSmoke, PlumeRisesAroundStaticSphere) {
  FluidSolver s(smokeBox());
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s.addEmitter(source()), "");
  ASSERT_EQ(s.setStaticSolid(sphereAt(-0.08, 0.45, 0.14, 0.0)), "");
  double worst_inside = 0;
  for (int f = 1; f <= 25; ++f) {
    const StepReport r = s.advanceTo(0.08 * f);
    EXPECT_LE(r.max_relative_divergence, 1e-5);
    worst_inside = std::max(worst_inside, s.smokeInsideSolid(0.5 * s.grid().dx));
  }
  const Moments m = moments(s, 0.65);
  std::printf("plume: centroid z %.3f m, fraction above the sphere %.3f\n", m.z, m.above);
  EXPECT_EQ(worst_inside, 0.0) << "density inside the solid";
  EXPECT_GT(m.z, 0.35);      // the plume rose from z = 0.08
  EXPECT_GT(m.above, 0.15);  // and got round the sphere (centre 0.45, radius 0.14) above it
}

// A smoke cloud (no buoyancy) with a sphere sweeping through it along +x: the smoke just ahead
// of the sphere is pushed along +x (density-weighted mean u_x of the smoke in the cap 1..1.6 radii
// in front, >= 20 % of the sphere's speed -- potential flow gives 24..100 % there; ~0 with the
// sphere at rest); never inside the sphere.
TEST(FluidSmoke, MovingSphereDeflectsSmoke) {
  double push[2];
  for (int moving = 0; moving < 2; ++moving) {
    FluidParams p = smokeBox();
    p.buoyancy_density = p.buoyancy_temperature = 0.0;
    p.vorticity = 0.0;
    FluidSolver s(p);
    InitialVolume cloud;
    cloud.shape.min_corner = {-0.3, -0.3, 0.2};
    cloud.shape.max_corner = {0.3, 0.3, 0.7};
    ASSERT_EQ(s.addVolume(cloud), "");
    const double vx = moving ? 0.6 : 0.0, r = 0.12;
    double worst_inside = 0, xs = 0;
    for (int f = 1; f <= 8; ++f) {
      const double t = 0.05 * f;
      xs = -0.3 + vx * t;
      ASSERT_EQ(s.addMovingSolidKeyframe(sphereAt(xs, 0.45, r, vx), t), "");
      const StepReport rep = s.advanceTo(t);
      EXPECT_LE(rep.max_relative_divergence, 1e-5);
      worst_inside = std::max(worst_inside, s.smokeInsideSolid(0.5 * s.grid().dx));
    }
    EXPECT_EQ(worst_inside, 0.0);
    const auto& g = s.grid();
    const auto& d = s.density();
    double m = 0, mu = 0;
    for (int k = 0; k < d.nz; ++k)
      for (int j = 0; j < d.ny; ++j)
        for (int i = 0; i < d.nx; ++i) {
          const Eigen::Vector3d c = g.origin + g.dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          const Eigen::Vector3d q = c - Eigen::Vector3d(xs, 0, 0.45);
          if (q.x() < 0.7 * q.norm() || q.norm() < r || q.norm() > 1.6 * r) continue;  // front cap
          m += d(i, j, k);
          mu += d(i, j, k) * 0.5 * (s.u()(i, j, k) + s.u()(i + 1, j, k));
        }
    ASSERT_GT(m, 0.0);
    push[moving] = mu / m;
  }
  std::printf("smoke ahead of the sphere: mean u_x %.3f m/s at rest, %.3f m/s moving at 0.6 m/s\n", push[0], push[1]);
  EXPECT_LT(std::abs(push[0]), 0.02);
  EXPECT_GT(push[1], 0.2 * 0.6);
}
