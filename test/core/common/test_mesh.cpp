#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/primitives.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

using fiv::Mesh;

TEST(Mesh, BoxIsWatertightWithExactVolume) {
  const Mesh box = fiv::makeBox(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 2, 3));
  const fiv::MeshTopology topo = fiv::analyzeTopology(box);
  EXPECT_TRUE(topo.watertight());
  EXPECT_EQ(topo.components, 1u);
  EXPECT_NEAR(fiv::signedVolume(box), 6.0, 1e-6);
  // Normals point away from the centre.
  for (std::size_t i = 0; i < box.positions.size(); ++i) {
    EXPECT_GT(box.normals[i].dot(box.positions[i] - Eigen::Vector3f(0.5f, 1.f, 1.5f)), 0.f);
  }
}

TEST(Mesh, SphereVolumeConvergesToAnalytic) {
  const Mesh sphere = fiv::makeEllipsoid(Eigen::Vector3f(1, 1, 1), Eigen::Vector3f::Constant(0.5f), 64, 128);
  EXPECT_TRUE(fiv::analyzeTopology(sphere).watertight());
  const double exact = 4.0 / 3.0 * M_PI * 0.125;
  // Inscribed polyhedron: volume below the sphere's by O(h^2), h = pi/64 -> < 0.3 %.
  EXPECT_NEAR(fiv::signedVolume(sphere), exact, 3e-3 * exact);
  EXPECT_LT(fiv::signedVolume(sphere), exact);
}

TEST(Mesh, OpenAndFlippedMeshesAreDetected) {
  Mesh box = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones());
  Mesh open = box;
  open.triangles.pop_back();
  fiv::MeshTopology topo = fiv::analyzeTopology(open);
  EXPECT_FALSE(topo.closed());
  EXPECT_EQ(topo.boundary_edges, 3u);

  Mesh flipped = box;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  topo = fiv::analyzeTopology(flipped);
  EXPECT_TRUE(topo.closed());
  EXPECT_FALSE(topo.watertight());
  EXPECT_EQ(topo.inconsistent_edges, 3u);
}

TEST(Mesh, ComponentsAndAppend) {
  Mesh a = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones());
  const Mesh b = fiv::makeBox(Eigen::Vector3f(3, 0, 0), Eigen::Vector3f(4, 1, 1));
  fiv::appendMesh(b, &a);
  std::vector<int> labels;
  EXPECT_EQ(fiv::vertexComponents(a, &labels), 2);
  EXPECT_EQ(labels[0], labels[7]);
  EXPECT_NE(labels[0], labels[8]);
  EXPECT_EQ(fiv::analyzeTopology(a).components, 2u);
  EXPECT_NEAR(fiv::signedVolume(a), 2.0, 1e-6);
  EXPECT_EQ(fiv::uniqueEdges(a).size(), 2u * 18u);  // a triangulated cube has 18 edges
}

TEST(Mesh, ValidateCatchesBadIndicesAndSizes) {
  Mesh m = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones());
  EXPECT_EQ(m.validate(), "");
  m.velocities.resize(3);
  EXPECT_NE(m.validate(), "");
  m.velocities.clear();
  m.triangles[0][0] = 99;
  EXPECT_NE(m.validate(), "");
}

TEST(Mesh, RigidTransformKeepsVolumeAndRotatesVelocities) {
  Mesh m = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f(1, 2, 3));
  m.velocities.assign(m.positions.size(), Eigen::Vector3f::UnitX());
  const Eigen::Matrix3f r = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  fiv::transformMesh(r, Eigen::Vector3f(5, -1, 2), &m);
  EXPECT_NEAR(fiv::signedVolume(m), 6.0, 1e-4);
  EXPECT_NEAR((m.velocities[0] - r * Eigen::Vector3f::UnitX()).norm(), 0.f, 1e-6f);
}
