#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace {
void expectSameMesh(const fiv::Mesh& a, const fiv::Mesh& b, float tol) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  ASSERT_EQ(a.velocities.size(), b.velocities.size());
  ASSERT_EQ(a.visible.size(), b.visible.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_NEAR((a.positions[i] - b.positions[i]).norm(), 0.f, tol);
    EXPECT_NEAR((a.velocities[i] - b.velocities[i]).norm(), 0.f, tol);
    EXPECT_EQ(a.visible[i], b.visible[i]);
  }
  for (std::size_t t = 0; t < a.triangles.size(); ++t) EXPECT_EQ(a.triangles[t], b.triangles[t]);
}
}  // namespace

TEST(PlyIo, BinaryAndAsciiRoundTrip) {
  fiv::Mesh m = fiv::makeEllipsoid(Eigen::Vector3f(0.1f, 0.2f, 0.3f), Eigen::Vector3f(0.3f, 0.2f, 0.1f), 8, 16);
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    m.velocities.push_back(Eigen::Vector3f(float(i), -0.5f, 0.25f));
    m.visible.push_back(i % 2);
  }
  const std::string bin = ::testing::TempDir() + "/fiv_test_bin.ply";
  const std::string asc = ::testing::TempDir() + "/fiv_test_ascii.ply";
  std::string error;
  ASSERT_TRUE(fiv::writePly(bin, m, false, &error)) << error;
  ASSERT_TRUE(fiv::writePly(asc, m, true, &error)) << error;
  fiv::Mesh rb, ra;
  ASSERT_TRUE(fiv::readPly(bin, &rb, &error)) << error;
  ASSERT_TRUE(fiv::readPly(asc, &ra, &error)) << error;
  expectSameMesh(m, rb, 0.f);     // binary float32 is exact
  expectSameMesh(m, ra, 1e-5f);   // ascii prints 6 significant digits
  std::remove(bin.c_str());
  std::remove(asc.c_str());
}

TEST(PlyIo, MissingAndTruncatedFilesFailWithReason) {
  fiv::Mesh m;
  std::string error;
  EXPECT_FALSE(fiv::readPly("/nonexistent/fiv.ply", &m, &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos);

  const std::string path = ::testing::TempDir() + "/fiv_test_trunc.ply";
  ASSERT_TRUE(fiv::writePly(path, fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones())));
  std::FILE* f = std::fopen(path.c_str(), "r+");
  ASSERT_NE(f, nullptr);
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fclose(f);
  ASSERT_EQ(truncate(path.c_str(), size - 10), 0);
  EXPECT_FALSE(fiv::readPly(path, &m, &error));
  std::remove(path.c_str());
}
