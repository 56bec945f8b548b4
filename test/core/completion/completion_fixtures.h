// Exact fixtures for the completion tests: the camera-facing half of an ellipsoid seen by a
// rectified stereo pair, its silhouettes, and the closed ground-truth mesh.
#pragma once

#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/completion/surface_completion.h"

#include <opencv2/imgproc.hpp>

#include <vector>

namespace fiv {
namespace completion_test {

inline StereoCamera testCamera() {
  StereoCamera cam;
  cam.fx = cam.fy = 300;
  cam.width = 320;
  cam.height = 240;
  cam.cx = cam.cx_right = 160;
  cam.cy = 120;
  cam.baseline = 0.12;
  return cam;
}

// Silhouette of a closed mesh in the left (or right) camera: every triangle filled.
inline cv::Mat silhouette(const Mesh& mesh, const StereoCamera& cam, bool right) {
  cv::Mat mask(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  for (const Eigen::Vector3i& t : mesh.triangles) {
    std::vector<cv::Point> poly;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = mesh.positions[t[k]].cast<double>();
      const Eigen::Vector2d uv = right ? cam.projectRight(p) : cam.project(p);
      poly.emplace_back(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
    }
    cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  }
  return mask;
}

struct EllipsoidScene {
  Eigen::Vector3f centre, radii;
  Mesh truth;                          // closed, fine
  completion::OrientedPoints visible;  // camera-facing samples with analytic normals
  cv::Mat left_mask, right_mask;
};

// Samples on a latitude/longitude grid of `stacks` x 2*stacks; the points the left camera sees
// (normal facing the camera centre) are kept.
inline EllipsoidScene makeEllipsoidScene(const Eigen::Vector3f& centre, const Eigen::Vector3f& radii, int stacks) {
  EllipsoidScene s;
  s.centre = centre;
  s.radii = radii;
  s.truth = makeEllipsoid(centre, radii, 96, 192);
  const Mesh samples = makeEllipsoid(centre, radii, stacks, 2 * stacks);
  for (const Eigen::Vector3f& p : samples.positions) {
    const Eigen::Vector3f n = ((p - centre).array() / (radii.array() * radii.array())).matrix().normalized();
    if (n.dot(p) < 0.f) {  // camera at the origin
      s.visible.points.push_back(p);
      s.visible.normals.push_back(n);
    }
  }
  const StereoCamera cam = testCamera();
  s.left_mask = silhouette(s.truth, cam, false);
  s.right_mask = silhouette(s.truth, cam, true);
  return s;
}

}  // namespace completion_test
}  // namespace fiv
