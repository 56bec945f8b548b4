#include "fluid_in_video/completion/velocity_completion.h"
#include "fluid_in_video/common/primitives.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using fiv::Mesh;
using fiv::completion::completeVelocities;
using fiv::completion::VelocityCompletionParams;
using fiv::completion::VelocityCompletionResult;

namespace {

std::vector<Eigen::Vector3f> rigidField(const Mesh& m, const Eigen::Vector3f& omega, const Eigen::Vector3f& t) {
  std::vector<Eigen::Vector3f> v(m.numVertices());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = omega.cross(m.positions[i]) + t;
  return v;
}

// Largest error over all vertices relative to the largest true speed.
double maxRelativeError(const std::vector<Eigen::Vector3f>& got, const std::vector<Eigen::Vector3f>& want) {
  double err = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    err = std::max(err, static_cast<double>((got[i] - want[i]).norm()));
    peak = std::max(peak, static_cast<double>(want[i].norm()));
  }
  return err / peak;
}

}  // namespace

TEST(VelocityCompletion, ParamsValidate) {
  VelocityCompletionParams p;
  EXPECT_TRUE(p.validate().empty());
  p.laplacian_weight = -1;
  EXPECT_FALSE(p.validate().empty());
  p = VelocityCompletionParams();
  p.tolerance = 0;
  EXPECT_FALSE(p.validate().empty());
}

// Rigid motion v = w x r + t given on the half x < centre of a closed ellipsoid is reproduced on
// the hidden half: a rigid field has zero rigidity cost, so only the weak Laplacian can bias it.
TEST(VelocityCompletion, RigidMotionFromHalfTheVertices) {
  const Eigen::Vector3f centre(0.1f, -0.2f, 2.0f);
  const Mesh m = fiv::makeEllipsoid(centre, Eigen::Vector3f(0.3f, 0.2f, 0.25f), 24, 48);
  const std::vector<Eigen::Vector3f> truth = rigidField(m, Eigen::Vector3f(0.4f, -1.1f, 0.7f), Eigen::Vector3f(0.3f, 0.1f, -0.2f));
  std::vector<std::uint8_t> measured(m.numVertices(), 0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < measured.size(); ++i) {
    measured[i] = m.positions[i].x() < centre.x();
    count += measured[i];
  }
  ASSERT_GT(count, m.numVertices() / 3);
  const VelocityCompletionResult r = completeVelocities(m, measured, truth, {});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.components_without_measurement, 0);
  EXPECT_LT(maxRelativeError(r.velocities, truth), 1e-4) << "iterations " << r.iterations << " residual " << r.residual;
  // Measured velocities are hard constraints: copied exactly.
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (measured[i]) EXPECT_EQ(r.velocities[i], truth[i]);
  }
}

// Both preconditioners reach the same answer.
TEST(VelocityCompletion, JacobiPreconditionerAgrees) {
  const Mesh m = fiv::makeEllipsoid(Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f(0.2f, 0.2f, 0.3f), 16, 32);
  const std::vector<Eigen::Vector3f> truth = rigidField(m, Eigen::Vector3f(0.0f, 2.0f, 0.0f), Eigen::Vector3f(0.5f, 0, 0));
  std::vector<std::uint8_t> measured(m.numVertices(), 0);
  for (std::size_t i = 0; i < measured.size(); ++i) measured[i] = m.positions[i].z() < 1.5f;  // camera-facing half
  VelocityCompletionParams p;
  p.incomplete_cholesky = false;
  p.max_iterations = 20000;
  const VelocityCompletionResult r = completeVelocities(m, measured, truth, {}, p);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.converged);
  EXPECT_LT(maxRelativeError(r.velocities, truth), 1e-4);
}

// Two separate objects, each with its own rigid motion, and a third one nobody measured:
// each measured component gets its own motion; the unmeasured one gets the fallback, or zero.
TEST(VelocityCompletion, ComponentsAreIndependentAndFallbackIsUsed) {
  Mesh a = fiv::makeEllipsoid(Eigen::Vector3f(-0.5f, 0, 2), Eigen::Vector3f::Constant(0.2f), 12, 24);
  const Mesh b = fiv::makeEllipsoid(Eigen::Vector3f(0.5f, 0, 2), Eigen::Vector3f::Constant(0.2f), 12, 24);
  const Mesh c = fiv::makeBox(Eigen::Vector3f(0, 1, 2), Eigen::Vector3f(0.2f, 1.2f, 2.2f));
  const std::size_t na = a.numVertices(), nb = b.numVertices();
  fiv::appendMesh(b, &a);
  fiv::appendMesh(c, &a);
  const std::vector<Eigen::Vector3f> va = rigidField(a, Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f(0.1f, 0, 0));
  const std::vector<Eigen::Vector3f> vb = rigidField(a, Eigen::Vector3f(1.0f, 0, 0), Eigen::Vector3f(0, -0.2f, 0));
  std::vector<Eigen::Vector3f> truth(a.numVertices()), fallback(a.numVertices(), Eigen::Vector3f(0.3f, 0.2f, 0.1f));
  std::vector<std::uint8_t> measured(a.numVertices(), 0);
  for (std::size_t i = 0; i < a.numVertices(); ++i) {
    if (i < na) truth[i] = va[i]; else if (i < na + nb) truth[i] = vb[i]; else truth[i] = fallback[i];
    measured[i] = i < na + nb && a.positions[i].z() < 2.0f;
  }
  VelocityCompletionResult r = completeVelocities(a, measured, truth, fallback);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.components, 3);
  EXPECT_EQ(r.components_without_measurement, 1);
  EXPECT_TRUE(r.used_fallback);
  EXPECT_LT(maxRelativeError(r.velocities, truth), 1e-4);
  r = completeVelocities(a, measured, truth, {});
  EXPECT_FALSE(r.used_fallback);
  for (std::size_t i = na + nb; i < a.numVertices(); ++i) EXPECT_EQ(r.velocities[i], Eigen::Vector3f::Zero());
}

TEST(VelocityCompletion, BadInputGivesErrorNotCrash) {
  const Mesh m = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones());
  std::vector<Eigen::Vector3f> v(m.numVertices(), Eigen::Vector3f::Ones());
  std::vector<std::uint8_t> measured(m.numVertices(), 1);
  EXPECT_FALSE(completeVelocities(m, {1, 0}, v, {}).error.empty());
  v[0].x() = std::nanf("");
  const VelocityCompletionResult r = completeVelocities(m, measured, v, {});
  EXPECT_FALSE(r.error.empty());
  EXPECT_EQ(r.velocities.size(), m.numVertices());
  EXPECT_TRUE(completeVelocities(Mesh(), {}, {}, {}).error.empty());
}
