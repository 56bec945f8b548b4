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
  p.voxel_size = 0.04;
  return p;
}
Emitter source() {
  Emitter e;
  e.position = {0, 0, 0.08};
  e.direction = {0, 0, 1};
  e.radius = 0.1;
  e.speed = 0.5;
  e.rate = 2.0;
  e.temperature = 10;
  return e;
}
struct Moments {
  double mass = 0, x = 0, z = 0, above = 0;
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
        if (c.z() > z_above) m.above += v;
      }
  m.x /= m.mass;
  m.z /= m.mass;
  m.above /= m.mass;
  return m;
}
Mesh sphereAt(double x, double z, double r, double vx) {
  Mesh m = makeEllipsoid({float(x), 0.f, float(z)}, {float(r), float(r), float(r)});
  m.velocities.assign(m.numVertices(), Eigen::Vector3f(float(vx), 0, 0));
  return m;
}
}  // namespace

TEST(FluidSmoke, PlumeRisesAroundStaticSphereAndIsDeflectedByMovingOne) {
  Moments result[2];
  for (int moving = 0; moving < 2; ++moving) {
    FluidSolver s(smokeBox());
    ASSERT_TRUE(s.ok());
    ASSERT_EQ(s.addEmitter(source()), "");
    const double vx = moving ? 0.8 : 0.0;
    double worst_inside = 0;
    for (int f = 1; f <= 25; ++f) {
      const double t = 0.08 * f;
      ASSERT_EQ(s.addMovingSolidKeyframe(sphereAt(-0.15 + vx * t * 0.3, 0.45, 0.14, vx * 0.3), t), "");
      const StepReport r = s.advanceTo(t);
      EXPECT_LE(r.max_relative_divergence, 1e-5);
      worst_inside = std::max(worst_inside, s.smokeInsideSolid(0.5 * s.grid().dx));
    }
    EXPECT_EQ(worst_inside, 0.0) << "density inside the solid";
    result[moving] = moments(s, 0.65);
    std::printf("%s sphere: centroid x %.3f z %.3f, fraction above sphere %.3f\n", moving ? "moving" : "static",
                result[moving].x, result[moving].z, result[moving].above);
  }
  EXPECT_GT(result[0].z, 0.35);      // the plume rose
  EXPECT_GT(result[0].above, 0.15);  // and got past the sphere
  EXPECT_GT(result[1].x, result[0].x + 0.02);  // the sphere moving +x pushed it along +x
}
