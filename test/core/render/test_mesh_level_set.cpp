// Mesh -> level set for the compositor: a tessellated sphere and box against their exact
// signed distances; open meshes are refused.
#include "fluid_in_video/render/mesh_level_set.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using fiv::render::meshToLevelSet;

TEST(MeshLevelSet, SphereMatchesExactSignedDistance) {
  const Eigen::Vector3f c(0.1f, -0.2f, 2.f);
  const float r = 0.4f, voxel = 0.02f;
  const fiv::Mesh sphere = fiv::makeEllipsoid(c, Eigen::Vector3f::Constant(r), 48, 96);
  fiv::VoxelGrid g;
  ASSERT_EQ(meshToLevelSet(sphere, voxel, 3, &g), "");
  EXPECT_EQ(g.quantity, "level_set");
  // Chord error of the tessellation: r (1 - cos(pi / 48)) = 0.86 mm.
  const float tess = r * (1.f - std::cos(float(M_PI) / 48.f));
  double max_err = 0;
  int inside = 0, band = 0, sign_errors = 0;
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const float exact = (g.centre(x, y, z) - c).norm() - r;
        const float got = g.at(x, y, z);
        if ((exact < -tess && got >= 0) || (exact > tess && got <= 0)) ++sign_errors;
        inside += got < 0;
        if (std::abs(exact) < 2.5f * voxel) {
          max_err = std::max<double>(max_err, std::abs(got - exact));
          ++band;
        }
      }
  EXPECT_EQ(sign_errors, 0);
  EXPECT_LE(max_err, tess + 1e-4) << "over " << band << " band voxels";
  // Inside count ~ sphere volume / voxel^3.
  const double expect = 4.0 / 3.0 * M_PI * r * r * r / (voxel * voxel * voxel);
  EXPECT_NEAR(inside, expect, 0.01 * expect);
}

TEST(MeshLevelSet, BoxAndBadMeshes) {
  const fiv::Mesh box = fiv::makeBox(Eigen::Vector3f(-0.3f, -0.2f, 1.f), Eigen::Vector3f(0.3f, 0.2f, 1.5f));
  fiv::VoxelGrid g;
  ASSERT_EQ(meshToLevelSet(box, 0.025f, 3, &g), "");
  // Cell centres on the grid lie at lo + k*voxel; compare with the exact box distance.
  double max_err = 0;
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) {
        const Eigen::Vector3f p = g.centre(x, y, z);
        const Eigen::Vector3f q = (p - Eigen::Vector3f(0.f, 0.f, 1.25f)).cwiseAbs() - Eigen::Vector3f(0.3f, 0.2f, 0.25f);
        const float exact = q.cwiseMax(0.f).norm() + std::min(q.maxCoeff(), 0.f);
        if (std::abs(exact) < 0.06f) max_err = std::max<double>(max_err, std::abs(g.at(x, y, z) - exact));
      }
  EXPECT_LE(max_err, 1e-4);
  fiv::Mesh open = box;
  open.triangles.pop_back();
  std::string err = meshToLevelSet(open, 0.025f, 3, &g);
  EXPECT_NE(err.find("not closed"), std::string::npos) << err;
  EXPECT_NE(meshToLevelSet(fiv::Mesh(), 0.025f, 3, &g), "");
  EXPECT_NE(meshToLevelSet(box, 1e-5f, 3, &g).find("exceeds"), std::string::npos);
}

}  // namespace
