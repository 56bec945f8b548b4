// Central-symmetry prior of surface completion (symmetryPoints, surface_completion.h): an
// ellipsoid and a rotated box (centrally symmetric: their hidden sides are the reflections of
// the visible sides) and a tetrahedron (not: no points).
#include "completion_fixtures.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/surface_completion.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace fiv;
using namespace fiv::completion;

namespace {

// Points on the camera-facing triangles of a closed convex mesh (camera at the origin), every
// `step` metres, with the face normals: what the left camera sees of a convex body.
OrientedPoints visibleSamples(const Mesh& m, float step) {
  OrientedPoints out;
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    if (n.dot(a) >= 0.f) continue;  // facing away from the camera
    const int k = std::max(2, static_cast<int>(std::max((b - a).norm(), (c - a).norm()) / step));
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        out.points.push_back(a + (b - a) * (float(i) / k) + (c - a) * (float(j) / k));
        out.normals.push_back(n);
      }
  }
  return out;
}

struct Check {
  std::vector<SymmetryInfo> info;
  double median = 0, p90 = 0;
  std::size_t points = 0;
};

Check run(const Mesh& truth, const OrientedPoints& visible, const ViewingLineParams& params = ViewingLineParams()) {
  const StereoCamera cam = completion_test::testCamera();
  const cv::Mat mask = completion_test::silhouette(truth, cam, false);
  Check c;
  const OrientedPoints sym = symmetryPoints(mask, cam, visible, params, &c.info);
  c.points = sym.size();
  const MeshDistance md(truth);
  std::vector<double> d;
  for (const auto& p : sym.points) d.push_back(md.distance(p));
  std::sort(d.begin(), d.end());
  if (!d.empty()) { c.median = d[d.size() / 2]; c.p90 = d[d.size() * 9 / 10]; }
  for (std::size_t i = 0; i < sym.size(); ++i) EXPECT_NEAR(sym.normals[i].norm(), 1.f, 1e-4f);
  return c;
}

}  // namespace

TEST(CompletionSymmetry, EllipsoidHiddenSideFromReflection) {
  const auto s = completion_test::makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f), 64);
  const Check c = run(s.truth, s.visible);
  ASSERT_EQ(c.info.size(), 1u);
  const SymmetryInfo& si = c.info[0];
  std::printf("ellipsoid: IoU %.3f, centre error %.1f mm (depth %.1f mm), %zu points, distance to the truth median %.1f p90 %.1f mm\n",
              si.iou, 1e3 * (si.centre - s.centre).norm(), 1e3 * (si.centre.z() - s.centre.z()), c.points, 1e3 * c.median,
              1e3 * c.p90);
  EXPECT_GT(si.iou, 0.9);
  EXPECT_LT((si.centre - s.centre).norm(), 0.02);  // of a 0.5 m body
  EXPECT_GT(c.points, s.visible.size() / 2);
  EXPECT_LT(c.median, 0.01);
  EXPECT_LT(c.p90, 0.025);
}

TEST(CompletionSymmetry, RoundBodyWithCreasedLookingRimKeepsItsCentre) {
  // Stereo noise makes part of a round body's rim look straight to the crease test (here: a
  // looser bend threshold creases half the ellipsoid's rim lines). The reflection about the rim
  // contradicts nothing on a round body, so the centre must still come from the rim's circles,
  // not from the rim's depth (two_objects' ball end to end: 6-8 cm too shallow, half its volume).
  const auto s = completion_test::makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f), 64);
  ViewingLineParams p;
  p.crease_max_bend_deg = 18.0;
  const Check c = run(s.truth, s.visible, p);
  ASSERT_EQ(c.info.size(), 1u);
  const SymmetryInfo& si = c.info[0];
  std::printf("creased rim: %.0f %% creases, rim depth %.3f m, centre depth error %.1f mm\n", 100 * si.crease_fraction, si.rim_depth,
              1e3 * (si.centre.z() - s.centre.z()));
  EXPECT_GT(si.crease_fraction, 0.25);
  EXPECT_LT(std::abs(si.centre.z() - s.centre.z()), 0.015);  // the rim's depth is 53 mm short
  EXPECT_LT(c.median, 0.015);
}

TEST(CompletionSymmetry, RotatedBoxHiddenFacesFromReflection) {
  // 0.5 x 0.4 x 0.45 m box, turned 30 deg about y and tilted 25 deg about x: three faces visible.
  const Eigen::Vector3f centre(-0.1f, 0.05f, 2.0f);
  Mesh box = makeBox(Eigen::Vector3f(-0.25f, -0.2f, -0.225f), Eigen::Vector3f(0.25f, 0.2f, 0.225f));
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(0.52f, Eigen::Vector3f::UnitY()) * Eigen::AngleAxisf(0.44f, Eigen::Vector3f::UnitX())).toRotationMatrix();
  for (auto& p : box.positions) p = R * p + centre;
  const OrientedPoints vis = visibleSamples(box, 0.01f);
  ASSERT_GT(vis.size(), 500u);
  const Check c = run(box, vis);
  ASSERT_EQ(c.info.size(), 1u);
  const SymmetryInfo& si = c.info[0];
  std::printf("box: IoU %.3f, creases %.2f, centre error %.1f mm (depth %.1f mm), %zu points, distance to the truth median %.1f p90 %.1f mm\n",
              si.iou, si.crease_fraction, 1e3 * (si.centre - centre).norm(), 1e3 * (si.centre.z() - centre.z()), c.points,
              1e3 * c.median, 1e3 * c.p90);
  EXPECT_GT(si.iou, 0.85);
  EXPECT_LT((si.centre - centre).norm(), 0.04);  // of a 0.7 m body
  EXPECT_GT(c.points, vis.size() / 3);
  EXPECT_LT(c.median, 0.03);
}

// Each point moved along its camera ray by N(0, sigma): the depth noise of stereo at 320x240
// (0.1 px of disparity is 1.1 cm at 2 m here).
OrientedPoints withDepthNoise(OrientedPoints p, double sigma) {
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.f, static_cast<float>(sigma));
  for (auto& q : p.points) q *= 1.f + n(rng) / q.norm();
  return p;
}

TEST(CompletionSymmetry, CreaseTestReadsThroughDepthNoise) {
  // The straight-face test on noisy depth (issue 15: end to end the walker's flat torso was a
  // crease on exact depth and none on stereo): noise adds to every |bend|, so the median of the
  // neighbours' signed bends decides. The box keeps its creases, the ellipsoid gets none.
  const Eigen::Vector3f centre(-0.1f, 0.05f, 2.0f);
  Mesh box = makeBox(Eigen::Vector3f(-0.25f, -0.2f, -0.225f), Eigen::Vector3f(0.25f, 0.2f, 0.225f));
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(0.52f, Eigen::Vector3f::UnitY()) * Eigen::AngleAxisf(0.44f, Eigen::Vector3f::UnitX())).toRotationMatrix();
  for (auto& p : box.positions) p = R * p + centre;
  const OrientedPoints vis = visibleSamples(box, 0.01f);
  const auto e = completion_test::makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 2.0f), Eigen::Vector3f(0.25f, 0.18f, 0.2f), 64);
  for (const double sigma : {0.0, 0.01}) {
    const Check b = run(box, withDepthNoise(vis, sigma)), r = run(e.truth, withDepthNoise(e.visible, sigma));
    ASSERT_EQ(b.info.size(), 1u);
    ASSERT_EQ(r.info.size(), 1u);
    std::printf("depth noise %.0f mm: box creases %.2f, ellipsoid creases %.2f\n", 1e3 * sigma, b.info[0].crease_fraction,
                r.info[0].crease_fraction);
    EXPECT_GT(b.info[0].crease_fraction, sigma > 0 ? 0.35 : 0.5);  // 0.64 / 0.45 (the median of |bend|: 0.62 / 0.24)
    EXPECT_LT(r.info[0].crease_fraction, 0.1);
  }
}

TEST(CompletionSymmetry, TetrahedronIsNotCentrallySymmetric) {
  // A tetrahedron seen face-on: a triangular silhouette (IoU with its 180-degree rotation ~0.5).
  const Eigen::Vector3f o(0.f, 0.f, 1.8f);
  Mesh tet;
  tet.positions = {o + Eigen::Vector3f(0, -0.3f, 0.1f), o + Eigen::Vector3f(0.26f, 0.15f, 0.1f),
                   o + Eigen::Vector3f(-0.26f, 0.15f, 0.1f), o + Eigen::Vector3f(0, 0, -0.2f)};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  if (signedVolume(tet) < 0) for (auto& t : tet.triangles) std::swap(t[1], t[2]);
  const OrientedPoints vis = visibleSamples(tet, 0.01f);
  ASSERT_GT(vis.size(), 200u);
  const Check c = run(tet, vis);
  ASSERT_EQ(c.info.size(), 1u);
  std::printf("tetrahedron: IoU %.3f, %zu points\n", c.info[0].iou, c.points);
  EXPECT_LT(c.info[0].iou, 0.8);
  EXPECT_EQ(c.points, 0u);
}

TEST(CompletionSymmetry, BadInputGivesNoPoints) {
  const StereoCamera cam = completion_test::testCamera();
  const cv::Mat empty(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  OrientedPoints vis;
  vis.points.push_back(Eigen::Vector3f(0, 0, 1));
  vis.normals.push_back(Eigen::Vector3f(0, 0, -1));
  EXPECT_EQ(symmetryPoints(empty, cam, vis, ViewingLineParams()).size(), 0u);   // empty silhouette
  EXPECT_EQ(symmetryPoints(cv::Mat(), cam, vis, ViewingLineParams()).size(), 0u);
  OrientedPoints bad = vis;
  bad.normals.clear();                                                           // normals missing
  cv::Mat disk(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  cv::circle(disk, cv::Point(160, 120), 40, cv::Scalar(255), -1);
  EXPECT_EQ(symmetryPoints(disk, cam, bad, ViewingLineParams()).size(), 0u);
  ViewingLineParams p;
  p.symmetry_min_iou = 2.0;                                                      // invalid parameter
  EXPECT_FALSE(p.validate().empty());
  EXPECT_EQ(symmetryPoints(disk, cam, vis, p).size(), 0u);
}
