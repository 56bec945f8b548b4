// Triangulation of disparity maps: exact depth, orientation, no triangle across a step.
#include "fluid_in_video/stereo/triangulate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

fiv::StereoCamera camera() {
  fiv::StereoCamera c;
  c.fx = c.fy = 300;
  c.cx = 20;
  c.cy = 15;
  c.cx_right = 20;
  c.baseline = 0.12;
  c.width = 40;
  c.height = 30;
  return c;
}

TEST(Triangulate, PlaneDepthAndNormalsTowardsCamera) {
  const auto cam = camera();
  cv::Mat1f d(30, 40, 18.f);  // z = 300 * 0.12 / 18 = 2 m
  const auto depth = fiv::stereo::disparityToDepth(d, cam, {});
  EXPECT_NEAR(depth(5, 5), 2.0, 1e-6);
  const fiv::Mesh m = fiv::stereo::disparityToMesh(d, cam, {});
  ASSERT_EQ(m.numVertices(), 1200u);
  EXPECT_EQ(m.numTriangles(), 2u * 39 * 29);
  EXPECT_TRUE(m.validate().empty());
  for (std::size_t i = 0; i < m.numVertices(); ++i) {
    EXPECT_NEAR(m.positions[i].z(), 2.0f, 1e-5f);
    EXPECT_NEAR(m.normals[i].z(), -1.0f, 1e-5f);
  }
  const auto topo = fiv::analyzeTopology(m);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.inconsistent_edges, 0u);
  EXPECT_EQ(m.visible, std::vector<std::uint8_t>(1200, 1));
}

TEST(Triangulate, NoTriangleAcrossADisparityStep) {
  const auto cam = camera();
  cv::Mat1f d(30, 40, 10.f);
  d.colRange(20, 40).setTo(12.f);  // step of 2 px between columns 19 and 20
  std::vector<cv::Point> pix;
  const fiv::Mesh m = fiv::stereo::disparityToMesh(d, cam, {}, &pix);
  for (const auto& t : m.triangles) {
    const bool left = pix[t[0]].x < 20;
    for (int k = 1; k < 3; ++k) EXPECT_EQ(pix[t[k]].x < 20, left);
  }
  EXPECT_EQ(fiv::analyzeTopology(m).components, 2u);
  EXPECT_EQ(m.numTriangles(), 2u * (19 + 19) * 29);
}

TEST(Triangulate, InvalidPixelsAndEmptyMap) {
  const auto cam = camera();
  cv::Mat1f d(30, 40, std::numeric_limits<float>::quiet_NaN());
  fiv::Mesh m = fiv::stereo::disparityToMesh(d, cam, {});
  EXPECT_EQ(m.numVertices(), 0u);
  EXPECT_EQ(m.numTriangles(), 0u);
  d.setTo(15.f);
  d(10, 10) = std::numeric_limits<float>::quiet_NaN();
  d(20, 20) = -1.f;  // behind the camera: invalid
  fiv::stereo::TriangulationParams no_erosion;
  no_erosion.boundary_erosion = 0;
  m = fiv::stereo::disparityToMesh(d, cam, no_erosion);
  EXPECT_EQ(m.numVertices(), 1198u);
  // Each of the two holes removes the 6 triangles touching it, the other diagonal adds back 2.
  EXPECT_EQ(m.numTriangles(), 2u * 39 * 29 - 2 * 4);
  const cv::Mat1f masked = fiv::stereo::maskDisparity(d, cv::Mat1b(30, 40, static_cast<uchar>(0)));
  EXPECT_EQ(cv::countNonZero(masked == masked), 0);
}

TEST(Triangulate, SilhouetteRingIsNotMeshedImageBorderIs) {
  // A 20 x 12 foreground rectangle touching the image's left border, NaN elsewhere: with the
  // default 1 px erosion the ring next to NaN pixels gets no vertex, the image border keeps its.
  const auto cam = camera();
  cv::Mat1f d(30, 40, std::numeric_limits<float>::quiet_NaN());
  d(cv::Rect(0, 5, 20, 12)).setTo(15.f);
  std::vector<cv::Point> pix;
  cv::Mat1i vertex_of_pixel;
  const fiv::Mesh m = fiv::stereo::disparityToMesh(d, cam, {}, &pix, &vertex_of_pixel);
  EXPECT_EQ(m.numVertices(), 19u * 10u);  // columns 0..18, rows 6..15
  for (const cv::Point& p : pix) {
    EXPECT_GE(p.y, 6);
    EXPECT_LE(p.y, 15);
    EXPECT_LE(p.x, 18);
  }
  EXPECT_GE(vertex_of_pixel(10, 0), 0);   // on the image border: kept
  EXPECT_LT(vertex_of_pixel(10, 19), 0);  // next to the NaN column 20: dropped
  EXPECT_EQ(m.numTriangles(), 2u * 18u * 9u);
  fiv::stereo::TriangulationParams off;
  off.boundary_erosion = 0;
  EXPECT_EQ(fiv::stereo::disparityToMesh(d, cam, off).numVertices(), 20u * 12u);
  off.boundary_erosion = -1;
  EXPECT_FALSE(off.validate().empty());
}

}  // namespace
