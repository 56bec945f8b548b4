// Implicit input (issue 5c): a sphere's signed-distance field and a box indicator on a grid ->
// closed mesh of the right size; a translating sphere -> velocities from the previous frame.
#include "fluid_in_video/completion/implicit_input.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace fiv;
using namespace fiv::completion;

namespace {
VoxelGrid sphereSdf(const Eigen::Vector3f& centre, float radius, float h, int n) {
  VoxelGrid g;
  g.origin = Eigen::Vector3f::Constant(-0.5f * h * (n - 1));
  g.voxel_size = h;
  g.quantity = "level_set";
  g.background = 1.f;
  g.resize(Eigen::Vector3i::Constant(n), 0.f);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g.at(i, j, k) = (g.centre(i, j, k) - centre).norm() - radius;
  return g;
}
}  // namespace

TEST(ImplicitInput, SphereSdfToWatertightMeshOfTheRightRadius) {
  const float r = 0.3f, h = 0.02f;
  const Eigen::Vector3f c(0.01f, -0.02f, 0.03f);
  ImplicitCompleter completer;
  const ImplicitResult res = completer.process(sphereSdf(c, r, h, 48), 0.0);
  ASSERT_TRUE(res.error.empty()) << res.error;
  const MeshTopology topo = analyzeTopology(res.mesh);
  EXPECT_TRUE(topo.watertight());
  EXPECT_EQ(topo.components, 1u);
  double max_err = 0, sum = 0;
  for (const auto& p : res.mesh.positions) {
    const double e = std::abs((p - c).norm() - r);
    max_err = std::max(max_err, e);
    sum += e;
  }
  const double mean_err = sum / res.mesh.numVertices();
  const double vol_ratio = res.volume / (4.0 / 3.0 * M_PI * r * r * r);
  std::printf("sphere sdf: %zu vertices, radius error mean %.2f mm max %.2f mm (voxel %.0f mm), volume ratio %.4f\n",
              res.mesh.numVertices(), 1e3 * mean_err, 1e3 * max_err, 1e3 * h, vol_ratio);
  EXPECT_LT(mean_err, 0.1 * h);  // linear interpolation of an exact distance field
  EXPECT_LT(max_err, 0.25 * h);
  EXPECT_NEAR(vol_ratio, 1.0, 0.01);
  EXPECT_FALSE(res.velocities_from_previous);  // first frame: zero, and said so
  EXPECT_NE(res.note.find("first frame"), std::string::npos);
  ASSERT_EQ(res.mesh.velocities.size(), res.mesh.numVertices());
  for (const auto& n : res.mesh.normals) ASSERT_NEAR(n.norm(), 1.f, 1e-3f);
  // Outward: normals point away from the centre.
  double outward = 0;
  for (std::size_t i = 0; i < res.mesh.numVertices(); ++i) outward += res.mesh.normals[i].dot((res.mesh.positions[i] - c).normalized());
  EXPECT_GT(outward / res.mesh.numVertices(), 0.99);
}

TEST(ImplicitInput, TranslatingSphereGetsItsVelocity) {
  const float r = 0.25f, h = 0.02f;
  const Eigen::Vector3f v(0.3f, -0.2f, 0.1f);  // m/s
  const double dt = 0.1;
  ImplicitCompleter completer;
  ASSERT_TRUE(completer.process(sphereSdf(Eigen::Vector3f::Zero(), r, h, 48), 1.0).error.empty());
  const ImplicitResult res = completer.process(sphereSdf(static_cast<float>(dt) * v, r, h, 48), 1.0 + dt);
  ASSERT_TRUE(res.error.empty()) << res.error;
  EXPECT_TRUE(res.velocities_from_previous);
  std::vector<double> err;
  for (const auto& w : res.mesh.velocities) err.push_back((w - v).norm() / v.norm());
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  const double med = err[err.size() / 2];
  std::printf("translating sphere: median velocity error %.2f %% of |v|, ICP rms %.2f mm\n", 100 * med, 1e3 * res.icp_rms);
  EXPECT_LT(med, 0.05);
  // A jump back in time: zero velocities, said so.
  const ImplicitResult back = completer.process(sphereSdf(Eigen::Vector3f::Zero(), r, h, 48), 0.5);
  ASSERT_TRUE(back.error.empty());
  EXPECT_FALSE(back.velocities_from_previous);
}

TEST(ImplicitInput, BoxIndicatorAndBadInput) {
  VoxelGrid g;
  g.voxel_size = 0.05f;
  g.quantity = "occupancy";
  g.resize(Eigen::Vector3i(20, 16, 12), 0.f);
  for (int k = 4; k < 8; ++k)
    for (int j = 3; j < 12; ++j)
      for (int i = 2; i < 17; ++i) g.at(i, j, k) = 1.f;
  ImplicitCompleter completer;
  ImplicitResult res = completer.process(g, 0.0);
  ASSERT_TRUE(res.error.empty()) << res.error;
  EXPECT_TRUE(analyzeTopology(res.mesh).watertight());
  // Iso 0.5 halfway between inside and outside nodes: 15 x 9 x 4 voxels of 5 cm.
  EXPECT_NEAR(res.volume, 15 * 9 * 4 * 0.05 * 0.05 * 0.05, 0.15 * 15 * 9 * 4 * 0.05 * 0.05 * 0.05);
  // An indicator touching the border is still closed (border treated as outside).
  for (int k = 0; k < 12; ++k) g.at(0, 5, k) = 1.f;
  res = completer.process(g, 0.1);
  ASSERT_TRUE(res.error.empty()) << res.error;
  EXPECT_TRUE(analyzeTopology(res.mesh).watertight());
  // Bad input: clear errors, no throw.
  VoxelGrid empty;
  EXPECT_FALSE(completer.process(empty, 0.2).error.empty());
  VoxelGrid nan_grid = g;
  nan_grid.data[5] = std::nanf("");
  EXPECT_NE(completer.process(nan_grid, 0.3).error.find("non-finite"), std::string::npos);
  VoxelGrid all_out = g;
  std::fill(all_out.data.begin(), all_out.data.end(), 0.f);
  EXPECT_FALSE(completer.process(all_out, 0.4).error.empty());
  ImplicitParams bad;
  bad.convention = "nonsense";
  EXPECT_FALSE(ImplicitCompleter(bad).process(g, 0.0).error.empty());
}
