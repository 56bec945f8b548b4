// Test cameras of the visual-hull tests: a pinhole camera at `centre` looking at `target`
// (world z up, image x along target-direction x up), principal point at the image centre.
#pragma once

#include "fluid_in_video/completion/visual_hull.h"

#include <Eigen/Geometry>

namespace fiv {
namespace completion {

inline CalibratedCamera lookAtCamera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, int width,
                                     int height, double focal_px) {
  CalibratedCamera c;
  c.width = width;
  c.height = height;
  c.K = cv::Matx33d(focal_px, 0, width / 2.0, 0, focal_px, height / 2.0, 0, 0, 1);
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x.transpose(), y.transpose(), z.transpose();
  const Eigen::Vector3d t = -R * centre;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.R(i, j) = R(i, j);
    c.t[i] = t[i];
  }
  return c;
}

}  // namespace completion
}  // namespace fiv
