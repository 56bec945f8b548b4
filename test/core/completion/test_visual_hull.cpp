#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/visual_hull.h"
#include "look_at_camera.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

using namespace fiv;
using namespace fiv::completion;

namespace {
// A camera at `centre` looking at the origin (world z up), 640x480, f = 500 px.
CalibratedCamera lookAt(const Eigen::Vector3d& centre) {
  return lookAtCamera(centre, Eigen::Vector3d::Zero(), 640, 480, 500);
}

cv::Mat silhouette(const Mesh& m, const CalibratedCamera& c) {
  std::vector<cv::Point3f> pts;
  for (const auto& p : m.positions) pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2f> px;
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(c.R), rvec);
  cv::projectPoints(pts, rvec, cv::Mat(c.t), cv::Mat(c.K), cv::Mat(), px);
  cv::Mat mask(c.height, c.width, CV_8UC1, cv::Scalar(0));
  for (const auto& t : m.triangles) {
    std::vector<cv::Point> poly;
    for (int k = 0; k < 3; ++k) poly.emplace_back(cvRound(px[t[k]].x), cvRound(px[t[k]].y));
    cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  }
  return mask;
}
}  // namespace

// Four cameras around a sphere: the hull is closed, encloses the sphere (to a voxel) and is
// larger than it by no more than the four-view hull of a sphere allows.
TEST(VisualHull, FourViewsOfASphere) {
  const Mesh sphere = makeEllipsoid(Eigen::Vector3f(0, 0, 0.5f), Eigen::Vector3f::Constant(0.3f), 48, 96);
  std::vector<CalibratedCamera> cams;
  std::vector<cv::Mat> masks;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2 + 0.3;
    cams.push_back(lookAt(Eigen::Vector3d(3 * std::cos(a), 3 * std::sin(a), 1.5)));
    masks.push_back(silhouette(sphere, cams.back()));
  }
  VisualHullParams p;
  p.min_corner = Eigen::Vector3f(-0.6f, -0.6f, -0.1f);
  p.max_corner = Eigen::Vector3f(0.6f, 0.6f, 1.1f);
  p.voxel_size = 0.02f;
  const VisualHullResult r = visualHull(cams, masks, p);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(analyzeTopology(r.mesh).watertight());
  EXPECT_EQ(analyzeTopology(r.mesh).components, 1u);
  const double ratio = signedVolume(r.mesh) / signedVolume(sphere);
  std::printf("visual hull / sphere volume %.3f, %zu vertices\n", ratio, r.mesh.numVertices());
  EXPECT_GT(ratio, 0.95);
  EXPECT_LT(ratio, 1.6);
  const MeshDistance md(r.mesh);
  for (std::size_t i = 0; i < sphere.numVertices(); i += 7) EXPECT_LT(md.distance(sphere.positions[i]), 0.25 * 0.3);
  // Bad input: an empty silhouette, a size mismatch.
  masks[2].setTo(0);
  EXPECT_NE(visualHull(cams, masks, p).error.find("no foreground"), std::string::npos);
  masks.pop_back();
  EXPECT_FALSE(visualHull(cams, masks, p).error.empty());
}
