#include "completion_fixtures.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/surface_completion.h"

#include <gtest/gtest.h>

#include <chrono>

using namespace fiv;
using namespace fiv::completion;
using fiv::completion_test::makeEllipsoidScene;
using fiv::completion_test::testCamera;

namespace {
struct Score {
  DistanceStats visible, hidden;
  double volume_ratio = 0;
};
// Vertices of `mesh` on the camera-facing side (z < centre) vs hidden side, distances to truth.
Score score(const Mesh& mesh, const completion_test::EllipsoidScene& s) {
  const MeshDistance md(s.truth);
  std::vector<double> vis, hid;
  for (const auto& p : mesh.positions) (p.z() < s.centre.z() ? vis : hid).push_back(md.distance(p));
  Score r;
  r.visible = distanceStats(vis);
  r.hidden = distanceStats(hid);
  r.volume_ratio = signedVolume(mesh) / signedVolume(s.truth);
  return r;
}
}  // namespace

TEST(SurfaceCompletion, HalfEllipsoidWithViewingLines) {
  const auto s = makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f), 64);
  const StereoCamera cam = testCamera();
  OrientedPoints pts = s.visible;
  ViewingLineParams vp;
  const OrientedPoints vl = viewingLinePoints(s.left_mask, cam, false, s.visible.points, vp);
  ASSERT_GT(vl.size(), 100u);
  pts.append(vl);
  PoissonParams pp;
  const auto t0 = std::chrono::steady_clock::now();
  const SurfaceCompletionResult r = completeSurface(pts, Eigen::Vector3f::Zero(), pp);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const MeshTopology topo = analyzeTopology(r.mesh);
  EXPECT_TRUE(topo.watertight()) << topo.boundary_edges << " boundary, " << topo.non_manifold_edges << " non-manifold, "
                                 << topo.inconsistent_edges << " inconsistent";
  EXPECT_EQ(topo.components, 1u);
  EXPECT_GT(signedVolume(r.mesh), 0.0);
  const Score sc = score(r.mesh, s);
  const double size = 2 * s.radii.maxCoeff();
  std::printf("points %zu (+%zu viewing-line), grid %dx%dx%d, %d CG its, %.0f ms, %zu vertices\n", s.visible.size(),
              vl.size(), r.poisson.indicator.dims.x(), r.poisson.indicator.dims.y(), r.poisson.indicator.dims.z(),
              r.poisson.iterations, ms, r.mesh.numVertices());
  std::printf("visible median %.2f mm mean %.2f max %.2f; hidden median %.2f mean %.2f max %.2f mm; volume ratio %.3f\n",
              1e3 * sc.visible.median, 1e3 * sc.visible.mean, 1e3 * sc.visible.max, 1e3 * sc.hidden.median,
              1e3 * sc.hidden.mean, 1e3 * sc.hidden.max, sc.volume_ratio);
  EXPECT_LT(sc.visible.median, 0.01 * size);
  EXPECT_LT(sc.hidden.max, 0.15 * size);
}

TEST(SurfaceCompletion, BadInputGivesClearErrors) {
  const PoissonParams pp;
  OrientedPoints none;
  EXPECT_NE(completeSurface(none, Eigen::Vector3f::Zero(), pp).error.find("only 0"), std::string::npos);
  OrientedPoints three;
  for (int i = 0; i < 3; ++i) {
    three.points.emplace_back(0.1f * i, 0.f, 1.f);
    three.normals.emplace_back(0.f, 0.f, -1.f);
  }
  EXPECT_NE(completeSurface(three, Eigen::Vector3f::Zero(), pp).error.find("only 3"), std::string::npos);
  OrientedPoints plane;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      plane.points.emplace_back(0.01f * i, 0.01f * j, 1.f);
      plane.normals.emplace_back(0.f, 0.f, -1.f);
    }
  EXPECT_NE(completeSurface(plane, Eigen::Vector3f::Zero(), pp).error.find("coplanar"), std::string::npos);
  OrientedPoints nan_normal = completion_test::makeEllipsoidScene(Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f::Constant(0.2f), 16).visible;
  nan_normal.normals[3].x() = std::nanf("");
  const SurfaceCompletionResult r = completeSurface(nan_normal, Eigen::Vector3f::Zero(), pp);
  EXPECT_NE(r.error.find("normal 3"), std::string::npos) << r.error;
  EXPECT_TRUE(r.mesh.empty());
  PoissonParams bad;
  bad.resolution = 2;
  EXPECT_FALSE(bad.validate().empty());
  ViewingLineParams vbad;
  vbad.contour_step = 0;
  EXPECT_FALSE(vbad.validate().empty());
}

// Carving by a silhouette that hides the right part of the object: the result stays closed,
// and no vertex projects more than a voxel's image width into the background.
TEST(SurfaceCompletion, CarvingKeepsTheMeshClosed) {
  const auto s = makeEllipsoidScene(Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f), 48);
  const StereoCamera cam = testCamera();
  OrientedPoints pts = s.visible;
  pts.append(viewingLinePoints(s.left_mask, cam, false, s.visible.points, ViewingLineParams()));
  PoissonResult pr = solvePoissonIndicator(pts, Eigen::Vector3f::Zero(), PoissonParams());
  ASSERT_TRUE(pr.error.empty()) << pr.error;
  cv::Mat cut = s.left_mask.clone();
  cut.colRange(static_cast<int>(cam.cx), cut.cols).setTo(0);  // x > 0 is background now
  const double before = signedVolume(extractIsoSurface(pr.indicator, pr.iso));
  const long carved = carveBySilhouette(cut, cam, false, 0.f, &pr.indicator);
  EXPECT_GT(carved, 0);
  const Mesh m = extractIsoSurface(pr.indicator, pr.iso);
  EXPECT_TRUE(analyzeTopology(m).watertight());
  for (const auto& p : m.positions) EXPECT_LT(p.x(), 1.5f * pr.indicator.voxel_size);
  EXPECT_NEAR(signedVolume(m) / before, 0.5, 0.1);  // symmetric object, half carved away
  EXPECT_EQ(carveBySilhouette(cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(0)), cam, false, 0.f, &pr.indicator), -1);
}

// The volume-preservation option: the iso-value found by bisection reproduces a target volume.
TEST(SurfaceCompletion, IsoForVolumeHitsTarget) {
  const auto s = makeEllipsoidScene(Eigen::Vector3f(0, 0, 1.5f), Eigen::Vector3f(0.2f, 0.2f, 0.2f), 32);
  OrientedPoints pts = s.visible;
  pts.append(viewingLinePoints(s.left_mask, testCamera(), false, s.visible.points, ViewingLineParams()));
  PoissonParams pp;
  pp.resolution = 48;
  const PoissonResult pr = solvePoissonIndicator(pts, Eigen::Vector3f::Zero(), pp);
  ASSERT_TRUE(pr.error.empty());
  const double v0 = signedVolume(extractIsoSurface(pr.indicator, pr.iso));
  double achieved = 0;
  const float iso = isoForVolume(pr.indicator, 0.9 * v0, 0.f, 1.f, 20, &achieved);
  EXPECT_GT(iso, pr.iso);
  EXPECT_NEAR(achieved / v0, 0.9, 0.005);
}
