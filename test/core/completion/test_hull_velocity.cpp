// Visual-hull velocities (issue 5a): a textured sphere translating in front of four calibrated
// cameras, ray-cast exactly; hulls of two frames, per-camera optic flow (flow stage), velocity
// completion for the unseen vertices. The true velocity is the same on every vertex.
#include "fluid_in_video/completion/hull_velocity.h"
#include "look_at_camera.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

using namespace fiv;
using namespace fiv::completion;

namespace {
// A camera at `centre` looking at (0, 0, 0.5) (world z up), 320x240, f = 250 px.
CalibratedCamera lookAt(const Eigen::Vector3d& centre) {
  return lookAtCamera(centre, Eigen::Vector3d(0, 0, 0.5), 320, 240, 250);
}

// Grey texture fixed to the sphere (object frame q, metres): wavelengths 4-9 cm, 3-7 px here.
double texture(const Eigen::Vector3d& q) {
  return 128 + 38 * std::sin(95 * q.x() + 31 * q.y()) + 38 * std::sin(120 * q.y() - 47 * q.z()) +
         30 * std::sin(150 * q.z() + 67 * q.x());
}

// Exact ray cast of the sphere (centre, radius) in one camera: image (CV_8UC3) and mask.
void render(const CalibratedCamera& cam, const Eigen::Vector3d& centre, double radius, cv::Mat* image, cv::Mat* mask) {
  *image = cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar(70, 70, 70));
  *mask = cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  const cv::Matx33d Kinv = cam.K.inv();
  const Eigen::Vector3d o = cam.centre();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const cv::Vec3d dc = Kinv * cv::Vec3d(u, v, 1.0);
      const cv::Vec3d dw = cam.R.t() * dc;
      const Eigen::Vector3d d = Eigen::Vector3d(dw[0], dw[1], dw[2]).normalized();
      const Eigen::Vector3d oc = o - centre;
      const double b = oc.dot(d), c = oc.squaredNorm() - radius * radius, disc = b * b - c;
      if (disc < 0) continue;
      const double s = -b - std::sqrt(disc);
      if (s <= 0) continue;
      const double g = std::min(255.0, std::max(0.0, texture(o + s * d - centre)));
      image->at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uchar>(g), static_cast<uchar>(g), static_cast<uchar>(g));
      mask->at<uchar>(v, u) = 255;
    }
}
}  // namespace

TEST(HullVelocity, TranslatingSphereFourCameras) {
  const double radius = 0.3, dt = 0.1;
  const Eigen::Vector3d c0(0, 0, 0.5), vel(0.4, -0.2, 0.1);  // m/s: 4.6 cm per frame, ~3 px
  std::vector<CalibratedCamera> cams;
  std::vector<cv::Mat> img0, img1, sil0, sil1;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2 + 0.3;
    cams.push_back(lookAt(Eigen::Vector3d(3 * std::cos(a), 3 * std::sin(a), 1.5)));
    cv::Mat i0, i1, m0, m1;
    render(cams.back(), c0, radius, &i0, &m0);
    render(cams.back(), c0 + dt * vel, radius, &i1, &m1);
    img0.push_back(i0); img1.push_back(i1); sil0.push_back(m0); sil1.push_back(m1);
  }
  VisualHullParams hp;
  hp.min_corner = Eigen::Vector3f(-0.6f, -0.6f, -0.1f);
  hp.max_corner = Eigen::Vector3f(0.7f, 0.6f, 1.2f);
  hp.voxel_size = 0.02f;
  const VisualHullResult h0 = visualHull(cams, sil0, hp), h1 = visualHull(cams, sil1, hp);
  ASSERT_TRUE(h0.error.empty()) << h0.error;
  ASSERT_TRUE(h1.error.empty()) << h1.error;
  HullVelocityParams p;
  const HullVelocityResult r = hullVelocities(h0.mesh, h1.occupancy, cams, img0, img1, sil0, sil1, dt, p);
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.velocities.size(), h0.mesh.numVertices());
  std::vector<double> err_measured, err_all;
  for (std::size_t i = 0; i < r.velocities.size(); ++i) {
    const double e = (r.velocities[i].cast<double>() - vel).norm() / vel.norm();
    err_all.push_back(e);
    if (r.measured[i]) err_measured.push_back(e);
  }
  auto median = [](std::vector<double> v) { std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end()); return v[v.size() / 2]; };
  std::printf("hull %zu vertices, %zu measured (seen per camera %zu %zu %zu %zu); median error measured %.1f %%, all %.1f %% of "
              "|v|; flow %.0f ms, total %.0f ms\n", r.velocities.size(), r.measured_vertices, r.seen_per_camera[0],
              r.seen_per_camera[1], r.seen_per_camera[2], r.seen_per_camera[3], 100 * median(err_measured),
              100 * median(err_all), r.ms_flow, r.ms_total);
  EXPECT_GT(r.measured_vertices, r.velocities.size() / 3);  // four views see most of the hull
  EXPECT_LT(median(err_measured), 0.15);
  EXPECT_LT(median(err_all), 0.15);
  // Zero velocities would be 100 % off: the bound above cannot pass on a do-nothing result.
  // Bad input: a clear error, zero velocities, no throw.
  EXPECT_FALSE(hullVelocities(h0.mesh, h1.occupancy, cams, img0, img1, sil0, sil1, 0.0, p).error.empty());
  std::vector<cv::Mat> fewer(img1.begin(), img1.end() - 1);
  EXPECT_FALSE(hullVelocities(h0.mesh, h1.occupancy, cams, img0, fewer, sil0, sil1, dt, p).error.empty());
  EXPECT_FALSE(hullVelocities(Mesh(), h1.occupancy, cams, img0, img1, sil0, sil1, dt, p).error.empty());
}
