#include "fluid_in_video/completion/velocity_completion.h"
#include "fluid_in_video/common/primitives.h"

#ifdef FIV_HAVE_SYNTHETIC
#include "fluid_in_video/synthetic/scene.h"
#include "velocity_parts.h"
#endif

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>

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
  // Started from zero (a zero fallback), so that CG does the work, not the rigid-fit start.
  const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
  const VelocityCompletionResult r = completeVelocities(m, measured, truth, zero);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 3);  // from zero: CG did the work
  EXPECT_LT(maxRelativeError(completeVelocities(m, measured, truth, {}).velocities, truth), 1e-4);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.components_without_measurement, 0);
  EXPECT_LT(maxRelativeError(r.velocities, truth), 1e-4) << "iterations " << r.iterations << " residual " << r.residual;
  // Measured velocities are hard constraints: copied exactly.
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (measured[i]) {
      EXPECT_EQ(r.velocities[i], truth[i]);
    }
  }
}

// Both preconditioners reach the same answer (started from zero, not from the rigid fit).
TEST(VelocityCompletion, IncompleteCholeskyPreconditionerAgrees) {
  const Mesh m = fiv::makeEllipsoid(Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f(0.2f, 0.2f, 0.3f), 16, 32);
  const std::vector<Eigen::Vector3f> truth = rigidField(m, Eigen::Vector3f(0.0f, 2.0f, 0.0f), Eigen::Vector3f(0.5f, 0, 0));
  std::vector<std::uint8_t> measured(m.numVertices(), 0);
  for (std::size_t i = 0; i < measured.size(); ++i) measured[i] = m.positions[i].z() < 1.5f;  // camera-facing half
  VelocityCompletionParams p;
  p.incomplete_cholesky = true;
  const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
  const VelocityCompletionResult r = completeVelocities(m, measured, truth, zero, p);
  EXPECT_GT(r.iterations, 0);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.converged);
  EXPECT_LT(maxRelativeError(r.velocities, truth), 1e-4);
}

// Every solver (multigrid CG, Jacobi CG, IC CG, direct LDLT) reaches the same answer on a
// non-rigid field (the hinge of HingedPartsKeepTheirOwnMotions, measured on one side).
TEST(VelocityCompletion, AllSolversAgree) {
  const Eigen::Vector3f c(0, 0, 2);
  const Mesh m = fiv::makeEllipsoid(c, Eigen::Vector3f(0.5f, 0.1f, 0.1f), 20, 48);
  std::vector<Eigen::Vector3f> truth(m.numVertices());
  std::vector<std::uint8_t> measured(m.numVertices(), 0);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Eigen::Vector3f r = m.positions[i] - c;
    truth[i] = r.x() < 0 ? Eigen::Vector3f(0.2f, 0, 0) : Eigen::Vector3f(Eigen::Vector3f(0.2f, 0, 0) + Eigen::Vector3f(0, 1.5f, 0).cross(r));
    measured[i] = r.z() < 0;
  }
  const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
  VelocityCompletionParams p;
  p.tolerance = 1e-10;
  p.solver = fiv::completion::VelocitySolver::kDirect;
  const VelocityCompletionResult ref = completeVelocities(m, measured, truth, zero, p);
  ASSERT_TRUE(ref.error.empty()) << ref.error;
  EXPECT_LT(ref.residual, 1e-10);
  for (const auto s : {fiv::completion::VelocitySolver::kMultigridCg, fiv::completion::VelocitySolver::kJacobiCg,
                       fiv::completion::VelocitySolver::kBlockJacobiCg,
                       fiv::completion::VelocitySolver::kIncompleteCholeskyCg, fiv::completion::VelocitySolver::kAuto}) {
    p.solver = s;
    const VelocityCompletionResult r = completeVelocities(m, measured, truth, zero, p);
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.residual, 1e-9);
    EXPECT_LT(maxRelativeError(r.velocities, ref.velocities), 1e-6) << "solver " << static_cast<int>(s);
  }
}

// The multigrid preconditioner keeps CG iterations nearly flat as the mesh is refined 16x
// (Jacobi's grow like sqrt(n)): measured 38 / 45 / 50 at 1.1k / 4.5k / 18k vertices with the
// default aggressive finest level (18 / 24 / 27 without) against Jacobi's 254 / 492 / 967
// (docs/completion.md has the full table and timings).
TEST(VelocityCompletion, MultigridIterationsNearlyFlat) {
  std::vector<int> amg_its, jacobi_its;
  for (int stacks : {24, 48, 96}) {
    const Eigen::Vector3f centre(0.05f, -0.02f, 1.5f);
    const Mesh m = fiv::makeEllipsoid(centre, Eigen::Vector3f(0.25f, 0.18f, 0.2f), stacks, 2 * stacks);
    const std::vector<Eigen::Vector3f> truth = rigidField(m, Eigen::Vector3f(0.4f, -1.1f, 0.7f), Eigen::Vector3f(0.3f, 0.1f, -0.2f));
    std::vector<std::uint8_t> measured(m.numVertices());
    for (std::size_t i = 0; i < measured.size(); ++i) measured[i] = m.positions[i].z() < centre.z();
    const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
    VelocityCompletionParams p;
    p.max_iterations = 20000;
    p.solver = fiv::completion::VelocitySolver::kMultigridCg;  // the default (kAuto) takes Jacobi at these sizes
    const VelocityCompletionResult a = completeVelocities(m, measured, truth, zero, p);
    p.solver = fiv::completion::VelocitySolver::kJacobiCg;
    const VelocityCompletionResult j = completeVelocities(m, measured, truth, zero, p);
    ASSERT_TRUE(a.error.empty() && j.error.empty()) << a.error << j.error;
    EXPECT_TRUE(a.converged);
    EXPECT_GE(a.amg_levels, 2);
    EXPECT_LT(maxRelativeError(a.velocities, truth), 1e-4);
    std::printf("%zu vertices: multigrid %d iterations (%d levels, complexity %.2f), Jacobi %d\n", m.numVertices(), a.iterations,
                a.amg_levels, a.amg_operator_complexity, j.iterations);
    amg_its.push_back(a.iterations);
    jacobi_its.push_back(j.iterations);
  }
  EXPECT_LE(amg_its.back(), 1.5 * amg_its.front() + 2);  // nearly flat over a 16x refinement
  EXPECT_LT(amg_its.back(), 80);
  EXPECT_GT(jacobi_its.back(), 2.5 * jacobi_its.front());  // the baseline does grow (~sqrt(16) = 4)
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

// Two parts joined at a hinge: the x < 0 half of an elongated ellipsoid translates, the x > 0
// half also swings about the hinge axis (y, through the centre). Only the camera-facing
// vertices away from the hinge are measured; the hidden side of each part must follow its own
// part's motion (the rigidity cost ties hidden vertices to their measured neighbours).
TEST(VelocityCompletion, HingedPartsKeepTheirOwnMotions) {
  const Eigen::Vector3f c(0, 0, 2);
  const Mesh m = fiv::makeEllipsoid(c, Eigen::Vector3f(0.5f, 0.1f, 0.1f), 24, 64);
  const Eigen::Vector3f t(0.2f, 0, 0), omega(0, 1.5f, 0);
  std::vector<Eigen::Vector3f> truth(m.numVertices());
  std::vector<std::uint8_t> measured(m.numVertices(), 0);
  double peak = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Eigen::Vector3f r = m.positions[i] - c;
    truth[i] = r.x() < 0 ? t : Eigen::Vector3f(t + omega.cross(r));
    peak = std::max(peak, static_cast<double>(truth[i].norm()));
    measured[i] = r.z() < 0 && std::abs(r.x()) > 0.1f;
  }
  const VelocityCompletionResult res = completeVelocities(m, measured, truth, {});
  ASSERT_TRUE(res.error.empty()) << res.error;
  EXPECT_TRUE(res.converged);
  std::vector<double> err_a, err_b;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const float x = m.positions[i].x() - c.x();
    if (measured[i] || std::abs(x) < 0.15f) continue;
    (x < 0 ? err_a : err_b).push_back((res.velocities[i] - truth[i]).norm() / peak);
  }
  ASSERT_FALSE(err_a.empty());
  ASSERT_FALSE(err_b.empty());
  std::sort(err_a.begin(), err_a.end());
  std::sort(err_b.begin(), err_b.end());
  std::printf("hinge: hidden median error %.4f (fixed part) %.4f (swinging part) of peak speed; %d CG iterations, residual %.2e\n",
              err_a[err_a.size() / 2], err_b[err_b.size() / 2], res.iterations, res.residual);
  // Measured: 5.8 % with the default weight 1e-2 (8.5 % at 1e-4, 4.9 % at 1e-1): the strain at
  // the hinge spreads into the hidden side; the bound for hidden vertices is 15 %.
  EXPECT_LT(err_a[err_a.size() / 2], 0.08);
  EXPECT_LT(err_b[err_b.size() / 2], 0.08);
}

#ifdef FIV_HAVE_SYNTHETIC
// Issue 4 on the synthetic closed ground-truth meshes: the vertices either camera sees are
// measured with their true velocities, the rest completed; median hidden-vertex error <= 15 %
// of the peak speed for EVERY part. The parts are first joined where they touch (joinParts,
// 3 cm), so that the walker is one connected articulated mesh and the rigidity term has to
// separate the parts' motions. Measured (12 frames, fiv_completion_eval parts): walker torso /
// head / arm_near / leg_near / arm_far / leg_far 0.6 / 0.4 / 0.3 / 0.5 / 0.3 / 0.5 %; two_objects
// crate / ball 0.0 / 0.0 % (p90 22.9 / 0.0 %: the 8-vertex crate is often seen at 2-3 vertices).
namespace {
void checkScenePerPart(const std::string& scene_name, int frames, int expected_parts) {
  fiv::synthetic::SceneParams sp;
  sp.scene = scene_name;
  sp.frames = frames;
  const fiv::synthetic::SceneRenderer scene(sp);
  fiv::completion_test::PartVelocityEvaluator ev;
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const fiv::synthetic::Frame f = scene.render(i);
    std::vector<int> part;
    ASSERT_EQ(fiv::vertexComponents(f.object_mesh, &part), expected_parts);
    const std::vector<std::uint8_t> vis = fiv::completion_test::cameraVisible(f.object_mesh, scene.camera(), f.left_depth,
                                                                              f.left_mask, f.right_depth, f.right_mask);
    const std::size_t seen = std::count(vis.begin(), vis.end(), 1);
    EXPECT_GT(seen, f.object_mesh.numVertices() / 5);
    EXPECT_LT(seen, f.object_mesh.numVertices() * 4 / 5);  // a real hidden side to complete
    const Mesh joined = fiv::completion_test::joinParts(f.object_mesh, part, 0.03f);
    const VelocityCompletionResult r = ev.addFrame(joined, part, vis);
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_TRUE(r.converged) << "frame " << i << ": " << r.iterations << " iterations, residual " << r.residual;
  }
  ASSERT_EQ(ev.parts(), expected_parts);
  for (int p = 0; p < ev.parts(); ++p) {
    std::printf("%s part %d: hidden median %.2f %% p90 %.2f %% of peak speed (%zu hidden, %zu measured vertex-frames)\n",
                scene_name.c_str(), p, ev.median(p), ev.quantile(p, 0.9), ev.hidden(p), ev.measured(p));
    EXPECT_GT(ev.hidden(p), 0u) << "part " << p;
    EXPECT_LE(ev.median(p), 15.0) << scene_name << " part " << p;
  }
  std::printf("%s: CG iterations at most %d per frame\n", scene_name.c_str(), ev.maxIterations());
}
}  // namespace

TEST(VelocityCompletion, SyntheticWalkerHiddenErrorPerPart) { checkScenePerPart("walker", 6, 6); }
TEST(VelocityCompletion, SyntheticTwoObjectsHiddenErrorPerPart) { checkScenePerPart("two_objects", 6, 2); }
#endif
