// Rectified stereo pair geometry (pinhole, left camera is the reference), ROS-free.
// The ROS side fills it from image_geometry::StereoCameraModel (src/fiv_ros/camera_conversions.h).
#pragma once

#include <Eigen/Core>

#include <string>

namespace fiv {

struct StereoCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // rectified left intrinsics (pixels)
  double baseline = 0;                    // metres, right camera at +baseline along left x
  double cx_right = 0;                    // principal point x of the right rectified camera
  int width = 0, height = 0;

  // Disparity d = (u_left - u_right) with the convention of stereo_msgs/DisparityImage:
  // z = f*B / (d - (cx - cx_right)).
  double depthFromDisparity(double disparity) const { return fx * baseline / (disparity - (cx - cx_right)); }
  double disparityFromDepth(double z) const { return fx * baseline / z + (cx - cx_right); }

  Eigen::Vector3d unproject(double u, double v, double z) const {
    return Eigen::Vector3d((u - cx) * z / fx, (v - cy) * z / fy, z);
  }
  Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
  }
  // Projection into the right camera (a point in left-camera coordinates).
  Eigen::Vector2d projectRight(const Eigen::Vector3d& p) const {
    return Eigen::Vector2d(fx * (p.x() - baseline) / p.z() + cx_right, fy * p.y() / p.z() + cy);
  }
  Eigen::Vector3d rightCentre() const { return Eigen::Vector3d(baseline, 0, 0); }

  bool valid() const { return fx > 0 && fy > 0 && baseline > 0 && width > 0 && height > 0; }
  std::string validate() const;
};

}  // namespace fiv
