#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/visual_hull.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <fstream>

using namespace fiv;
using namespace fiv::completion;

namespace {
// A camera at `centre` looking at the origin (world z up), 640x480, f = 500 px.
CalibratedCamera lookAt(const Eigen::Vector3d& centre) {
  CalibratedCamera c;
  c.width = 640;
  c.height = 480;
  c.K = cv::Matx33d(500, 0, 320, 0, 500, 240, 0, 0, 1);
  const Eigen::Vector3d z = (-centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  const Eigen::Vector3d t = -R * centre;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.R(i, j) = R(i, j);
    c.t[i] = t[i];
  }
  return c;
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

// The real four-camera room (approximate student calibration): one closed mesh of the seated
// person (with the chair) of plausible size.
TEST(VisualHull, RealRoomFootage) {
  const std::string dir = std::string(FIV_SHARED_DATA_DIR) + "/multicam_room";
  if (!std::ifstream(dir + "/cam1/config.xml")) GTEST_SKIP() << "no " << dir;
  std::vector<CalibratedCamera> cams;
  std::vector<cv::Mat> masks;
  for (int c = 1; c <= 4; ++c) {
    const std::string cd = dir + "/cam" + std::to_string(c);
    cv::VideoCapture bgv(cd + "/background.avi"), vid(cd + "/video.avi");
    cv::Mat bg, f, acc;
    int nbg = 0;
    for (int i = 0; i < 40 && bgv.read(f); ++i) {
      if (i % 4) continue;
      cv::Mat f32;
      f.convertTo(f32, CV_32FC3);
      if (acc.empty()) acc = f32; else acc += f32;
      ++nbg;
    }
    ASSERT_GT(nbg, 0);
    acc.convertTo(bg, CV_8UC3, 1.0 / nbg);
    for (int i = 0; i <= 100; ++i) ASSERT_TRUE(vid.read(f));
    CalibratedCamera cam;
    std::string err;
    ASSERT_TRUE(readCameraConfig(cd + "/config.xml", 1000.0, f.cols, f.rows, &cam, &err)) << err;
    cams.push_back(cam);
    masks.push_back(subtractBackground(bg, f, 30, 2, 400));
    ASSERT_GT(cv::countNonZero(masks.back()), 2000) << "camera " << c;
  }
  // Coarse pass over the box of the camera centres (floor at z = 0, up is -z), then a fine one
  // around what it found, as fiv_visual_hull_room does.
  Eigen::Vector3f lo = cams[0].centre().cast<float>(), hi = lo;
  for (const auto& c : cams) { lo = lo.cwiseMin(c.centre().cast<float>()); hi = hi.cwiseMax(c.centre().cast<float>()); }
  VisualHullParams coarse;
  coarse.min_corner = Eigen::Vector3f(lo.x(), lo.y(), -2.5f);
  coarse.max_corner = Eigen::Vector3f(hi.x(), hi.y(), 0.2f);
  coarse.voxel_size = 0.08f;
  coarse.smoothing_passes = 0;
  coarse.keep_largest = true;
  const VisualHullResult c0 = visualHull(cams, masks, coarse);
  ASSERT_TRUE(c0.error.empty()) << c0.error;
  VisualHullParams p;
  boundingBox(c0.mesh, &p.min_corner, &p.max_corner);
  p.min_corner.array() -= 0.2f;
  p.max_corner.array() += 0.2f;
  p.voxel_size = 0.04f;
  p.keep_largest = true;
  const VisualHullResult r = visualHull(cams, masks, p);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(analyzeTopology(r.mesh).watertight());
  boundingBox(r.mesh, &lo, &hi);
  const Eigen::Vector3f ext = hi - lo;
  std::printf("room hull: %.3f m^3, %.2f x %.2f x %.2f m\n", signedVolume(r.mesh), ext.x(), ext.y(), ext.z());
  EXPECT_GT(signedVolume(r.mesh), 0.05);  // a seated adult with chair: 0.05 .. 1 m^3
  EXPECT_LT(signedVolume(r.mesh), 1.0);
  EXPECT_GT(ext.z(), 0.8);                // taller than 0.8 m, shorter than 2.2 m
  EXPECT_LT(ext.z(), 2.2);
}
