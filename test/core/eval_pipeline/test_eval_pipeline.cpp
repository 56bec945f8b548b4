// Exact small cases of the end-to-end scores (docs/evaluation.md).
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/eval_pipeline/depth_raster.h"
#include "fluid_in_video/eval_pipeline/disparity_scores.h"
#include "fluid_in_video/eval_pipeline/liquid_inside.h"
#include "fluid_in_video/eval_pipeline/occlusion_check.h"
#include "fluid_in_video/eval_pipeline/shape_scores.h"
#include "fluid_in_video/eval_pipeline/solid_union.h"
#include "fluid_in_video/eval_pipeline/surface_samples.h"
#include "fluid_in_video/eval_pipeline/closest_surface_point.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace fiv;
using namespace fiv::eval_pipeline;
using Eigen::Vector3f;

namespace {
Mesh scaled(Mesh m, const Vector3f& centre, float s) {
  for (Vector3f& p : m.positions) p = centre + s * (p - centre);
  return m;
}
}  // namespace

TEST(DisparityScore, CoverageAndBadOverCovered) {
  cv::Mat1f truth(10, 10, 10.f), est(10, 10, std::numeric_limits<float>::quiet_NaN());
  cv::Mat1b mask(10, 10, uchar(0));
  mask(cv::Rect(0, 0, 10, 5)) = 255;            // 50 true pixels
  est(cv::Rect(0, 0, 10, 4)) = 10.5f;           // 40 covered, good
  est(cv::Rect(0, 0, 3, 1)) = 12.f;             // 3 of them bad
  est(cv::Rect(0, 8, 10, 2)) = 0.f;             // outside the mask: ignored
  truth(0, 9) = std::numeric_limits<float>::quiet_NaN();  // no truth: not counted
  DisparityScore s = scoreForegroundDisparity(est, truth, mask, 1.0);
  EXPECT_EQ(s.truth_pixels, 49u);
  EXPECT_EQ(s.covered, 39u);
  EXPECT_EQ(s.bad, 3u);
  s += s;
  EXPECT_NEAR(s.coverage(), 39.0 / 49.0, 1e-12);
  EXPECT_NEAR(s.badFraction(), 3.0 / 39.0, 1e-12);
}

TEST(SurfaceSamples, AreaUniformOnTheSurface) {
  const Mesh box = makeBox(Vector3f(-0.5f, -0.5f, -0.5f), Vector3f(0.5f, 0.5f, 0.5f));
  const std::vector<SurfaceSample> s = sampleSurface(box, 0.1);
  double area = 0;
  for (const SurfaceSample& x : s) {
    area += x.area;
    EXPECT_NEAR(x.position.cwiseAbs().maxCoeff(), 0.5f, 1e-6f);
  }
  EXPECT_NEAR(area, 6.0, 1e-5);
  // Diagonal 1.41 / 0.1 -> 15 splits: 225 samples per triangle.
  EXPECT_EQ(s.size(), 12u * 15 * 15);
  EXPECT_TRUE(sampleSurface(box, 0.0).empty());
  EXPECT_DOUBLE_EQ(weightedQuantile({{3, 1}, {1, 1}, {2, 2}}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(weightedQuantile({{3, 1}, {1, 1}, {2, 2}}, 1.0), 3.0);
  EXPECT_TRUE(std::isnan(weightedQuantile({}, 0.5)));
}

TEST(SolidUnion, OverlappingPartsCountOnce) {
  Mesh two = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  appendMesh(makeBox(Vector3f(0.5f, 0, 0), Vector3f(1.5f, 1, 1)), &two);
  EXPECT_NEAR(signedVolume(two), 2.0, 1e-6);  // the overlap twice
  const SolidUnion u(two, 0.02f);
  ASSERT_TRUE(u.error().empty()) << u.error();
  EXPECT_EQ(u.components(), 2);
  EXPECT_NEAR(u.volume(), 1.5, 0.015);
  EXPECT_TRUE(u.inside(Vector3f(0.75f, 0.5f, 0.5f)));
  EXPECT_TRUE(u.inside(Vector3f(1.4f, 0.5f, 0.5f)));
  EXPECT_FALSE(u.inside(Vector3f(1.6f, 0.5f, 0.5f)));
  EXPECT_FALSE(u.inside(Vector3f(0.25f, 0.5f, 0.5f), 0));  // only in component 0
  EXPECT_TRUE(u.inside(Vector3f(0.75f, 0.5f, 0.5f), 0));   // also in component 1
  EXPECT_EQ(u.componentAt(Vector3f(1.4f, 0.5f, 0.5f)), 1);
  Mesh open = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  open.triangles.pop_back();
  EXPECT_FALSE(SolidUnion(open, 0.05f).error().empty());
}

TEST(ClosestSurfacePoint, RigidMotionIsExactAtTheClosestPoint) {
  Mesh box = makeBox(Vector3f(-0.5f, -0.5f, -0.5f), Vector3f(0.5f, 0.5f, 0.5f));
  const Vector3f omega(0.3f, -1.2f, 0.7f), u(0.2f, 0.f, -0.1f);
  for (const Vector3f& p : box.positions) box.velocities.push_back(omega.cross(p) + u);
  const ClosestSurfacePoint sv(box);
  ASSERT_FALSE(sv.empty());
  double d = 0;
  const Vector3f v = sv.velocity(Vector3f(0.8f, 0.1f, 0.2f), &d);
  EXPECT_NEAR(d, 0.3, 1e-6);
  EXPECT_NEAR(sv.distance(Vector3f(0.8f, 0.1f, 0.2f)), 0.3, 1e-6);
  EXPECT_NEAR(sv.distance(Vector3f(0.4f, 0.1f, 0.2f)), 0.1, 1e-6);  // inside: to the nearest face
  EXPECT_LT((v - (omega.cross(Vector3f(0.5f, 0.1f, 0.2f)) + u)).norm(), 1e-5f);
  const Vector3f corner = sv.velocity(Vector3f(0.7f, 0.6f, -0.9f), &d);  // nearest the corner (0.5, 0.5, -0.5)
  EXPECT_NEAR(d, std::sqrt(0.04 + 0.01 + 0.16), 1e-6);
  EXPECT_LT((corner - (omega.cross(Vector3f(0.5f, 0.5f, -0.5f)) + u)).norm(), 1e-5f);
  // A result mesh on the same motion: zero error; half of it marked visible.
  Mesh result = scaled(box, Vector3f::Zero(), 1.0f);
  result.visible.assign(result.positions.size(), 0);
  for (std::size_t i = 0; i < result.visible.size(); i += 2) result.visible[i] = 1;
  const VelocityErrors e = velocityErrors(result, sv);
  EXPECT_EQ(e.visible.size(), 4u);
  EXPECT_EQ(e.hidden.size(), 4u);
  for (double x : e.visible) EXPECT_LT(x, 1e-5);
  EXPECT_TRUE(ClosestSurfacePoint(Mesh()).empty());
  EXPECT_TRUE(std::isinf(ClosestSurfacePoint(Mesh()).distance(Vector3f::Zero())));
}

TEST(ShapeScore, IdentityScaledAndUnion) {
  const Vector3f c(0.2f, -0.1f, 2.0f);
  const Mesh sphere = makeEllipsoid(c, Vector3f(0.3f, 0.3f, 0.3f), 24, 48);
  const ShapeScore same = scoreShape(sphere, sphere);
  ASSERT_TRUE(same.error.empty()) << same.error;
  ASSERT_EQ(same.objects.size(), 1u);
  EXPECT_TRUE(same.result_watertight);
  EXPECT_NEAR(same.objects[0].size, 0.6, 1e-3);
  EXPECT_LT(same.objects[0].max_mesh_to_truth, 1e-5);
  EXPECT_LT(same.objects[0].max_truth_to_mesh, 1e-5);
  EXPECT_DOUBLE_EQ(same.objects[0].completeness, 1.0);
  EXPECT_NEAR(same.objects[0].volumeError(), 0.0, 0.01);
  // Grown by 10 %: every result point 3 cm (+ chord error) out, volume +33.1 %.
  const ShapeScore big = scoreShape(scaled(sphere, c, 1.1f), sphere);
  EXPECT_NEAR(big.objects[0].p95_mesh_to_truth, 0.03, 0.002);
  EXPECT_NEAR(big.objects[0].max_truth_to_mesh, 0.03, 0.002);
  EXPECT_NEAR(big.objects[0].volumeError(), 0.331, 0.01);
  EXPECT_DOUBLE_EQ(big.objects[0].completeness, 1.0);  // 3 cm < 5 % of 0.6 m
  ShapeParams few;  // a large result surface is sampled more coarsely: the same figures
  few.max_samples = 2000;
  EXPECT_NEAR(scoreShape(scaled(sphere, c, 1.1f), sphere, few).objects[0].p95_mesh_to_truth, 0.03, 0.003);
  ShapeParams tight;
  tight.completeness_tolerance = 0.03;  // 1.8 cm
  EXPECT_DOUBLE_EQ(scoreShape(scaled(sphere, c, 1.1f), sphere, tight).objects[0].completeness, 0.0);
  // Two overlapping parts are one object whose outer surface is the union box's (metre boxes:
  // 2 cm samples and voxels).
  ShapeParams coarse;
  coarse.sample_spacing = 0.02;
  coarse.voxel_size = 0.02f;
  coarse.split_spacing = 0.05f;
  Mesh parts = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  appendMesh(makeBox(Vector3f(0.5f, 0, 0), Vector3f(1.5f, 1, 1)), &parts);
  const ShapeScore uni = scoreShape(makeBox(Vector3f(0, 0, 0), Vector3f(1.5f, 1, 1)), parts, coarse);
  ASSERT_EQ(uni.objects.size(), 1u);
  EXPECT_NEAR(uni.objects[0].truth_volume, 1.5, 0.03);
  EXPECT_NEAR(uni.objects[0].mesh_volume, 1.5, 1e-5);
  EXPECT_LT(uni.objects[0].max_truth_to_mesh, 0.02);  // inner faces skipped
  EXPECT_DOUBLE_EQ(uni.objects[0].completeness, 1.0);
  // Two separate objects, only one found: the other is missed entirely.
  Mesh pair = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  appendMesh(makeBox(Vector3f(3, 0, 0), Vector3f(4, 1, 1)), &pair);
  const ShapeScore one = scoreShape(makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1)), pair, coarse);
  ASSERT_EQ(one.objects.size(), 2u);
  EXPECT_NEAR(one.objects[0].mesh_volume, 1.0, 1e-5);
  EXPECT_NEAR(one.objects[1].mesh_volume, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(one.objects[1].completeness, 0.0);
  EXPECT_TRUE(std::isnan(one.objects[1].p95_mesh_to_truth));
  EXPECT_NEAR(one.objects[1].max_truth_to_mesh, 3.0, 1e-3);  // the far face x = 4
  // Parts 4 cm apart are one object, 10 cm apart two (object_gap 5 cm).
  Mesh near_parts = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  appendMesh(makeBox(Vector3f(1.04f, 0, 0), Vector3f(2, 1, 1)), &near_parts);
  EXPECT_EQ(scoreShape(near_parts, near_parts, coarse).objects.size(), 1u);
  Mesh far_parts = makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1));
  appendMesh(makeBox(Vector3f(1.1f, 0, 0), Vector3f(2, 1, 1)), &far_parts);
  EXPECT_EQ(scoreShape(far_parts, far_parts, coarse).objects.size(), 2u);
  // One result blob spanning both: its volume is shared by nearness (x < 2 to the first).
  const ShapeScore merged = scoreShape(makeBox(Vector3f(0, 0, 0), Vector3f(4, 1, 1)), pair, coarse);
  EXPECT_NEAR(merged.objects[0].mesh_volume, 2.0, 0.02);
  EXPECT_NEAR(merged.objects[1].mesh_volume, 2.0, 0.02);
  Mesh open = sphere;
  open.triangles.pop_back();
  EXPECT_TRUE(std::isnan(scoreShape(open, sphere).objects[0].mesh_volume));
  const ShapeScore empty = scoreShape(Mesh(), sphere);
  EXPECT_DOUBLE_EQ(empty.objects[0].mesh_volume, 0.0);
  EXPECT_DOUBLE_EQ(empty.objects[0].completeness, 0.0);
  EXPECT_TRUE(std::isinf(empty.objects[0].max_truth_to_mesh));
}

TEST(DepthRaster, PlanesAndNearest) {
  Pinhole cam;
  cam.fx = cam.fy = 100;
  cam.cx = 20;
  cam.cy = 15;
  cam.size = cv::Size(40, 30);
  // A tilted plane z = 2 + 0.5 x, larger than the view.
  Mesh plane;
  for (float y : {-2.f, 2.f})
    for (float x : {-2.f, 2.f}) plane.positions.emplace_back(x, y, 2 + 0.5f * x);
  plane.triangles = {Eigen::Vector3i(0, 1, 3), Eigen::Vector3i(0, 3, 2)};
  const cv::Mat1f d = rasterizeDepth(plane, cam);
  for (int v = 0; v < d.rows; v += 7)
    for (int u = 0; u < d.cols; u += 5) {
      const double rx = (u - cam.cx) / cam.fx;  // ray (rx, ry, 1): z = 2 + 0.5 rx z
      EXPECT_NEAR(d(v, u), 2.0 / (1 - 0.5 * rx), 1e-5);
    }
  // A nearer small square (u 10..30, v 5..25) covers only some pixels.
  Mesh near = plane;
  for (Vector3f& p : near.positions) p = Vector3f(0.05f * p.x(), 0.05f * p.y(), 1.0f);
  appendMesh(near, &plane);
  const cv::Mat1f both = rasterizeDepth(plane, cam);
  EXPECT_FLOAT_EQ(both(15, 20), 1.0f);  // principal point: behind (0, 0, 1)
  EXPECT_GT(both(0, 0), 1.5f);
  const cv::Mat1f none = rasterizeDepth(Mesh(), cam);
  EXPECT_TRUE(std::isnan(none(3, 3)));
}

TEST(LiquidInside, CellsInTheSolid) {
  VoxelGrid g;
  g.origin = Vector3f(0.05f, 0.05f, 0.05f);
  g.voxel_size = 0.1f;
  g.resize(Eigen::Vector3i(20, 10, 10), 1.f);
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 20; ++x) g.at(x, y, z) = z < 5 ? -0.1f : 0.1f;  // 1000 liquid cells, z < 0.5
  const SolidUnion solid(makeBox(Vector3f(0, 0, 0), Vector3f(1, 1, 1)), 0.02f);
  LiquidInside r = liquidInsideSolid(g, Eigen::Isometry3f::Identity(), solid);
  EXPECT_EQ(r.liquid_cells, 1000u);
  EXPECT_EQ(r.inside_cells, 500u);  // x < 1
  Eigen::Isometry3f shift = Eigen::Isometry3f::Identity();
  shift.translation() = Vector3f(5, 0, 0);
  r += liquidInsideSolid(g, shift, solid);
  EXPECT_EQ(r.liquid_cells, 2000u);
  EXPECT_NEAR(r.fraction(), 0.25, 1e-12);
}

TEST(OcclusionCheck, OnlyWhereTheObjectIsInFront) {
  cv::Mat3b input(4, 4, cv::Vec3b(10, 20, 30)), comp = input.clone();
  cv::Mat1f object(4, 4, 2.f), liquid(4, 4, std::numeric_limits<float>::quiet_NaN());
  cv::Mat1b mask(4, 4, uchar(0));
  mask(cv::Rect(0, 0, 4, 2)) = 255;        // object on rows 0-1
  liquid(cv::Rect(0, 0, 4, 1)) = 3.f;      // row 0: liquid behind the object
  liquid(cv::Rect(0, 1, 4, 1)) = 1.f;      // row 1: liquid in front
  liquid(cv::Rect(0, 2, 4, 1)) = 3.f;      // row 2: no object
  comp(0, 0) = cv::Vec3b(10, 20, 40);      // changed where occluded
  comp(0, 1) = cv::Vec3b(10, 21, 30);      // within tolerance 1
  comp(1, 0) = cv::Vec3b(0, 0, 0);         // liquid in front: may change
  const OcclusionScore s = occludedPixelsChanged(comp, input, object, mask, liquid, 1);
  EXPECT_EQ(s.occluded, 4u);
  EXPECT_EQ(s.changed, 1u);
  EXPECT_EQ(occludedPixelsChanged(comp, input, object, mask, liquid, 0).changed, 2u);
}
