// Ground-truth "stereo" for completion tests and tools: points with normals from a depth map
// inside a mask (left camera), and the matching scene-flow mesh from a velocity image.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/completion/surface_completion.h"
#include "fluid_in_video/synthetic/scene.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cmath>

namespace fiv {
namespace completion_test {

// Pixels whose 4 neighbours are foreground with depth within 3 cm give a point; its normal is
// the cross product of the central differences, turned towards the camera. velocity: CV_32FC3
// (m/s) or empty.
inline void depthToPoints(const cv::Mat& depth, const cv::Mat& mask, const cv::Mat& velocity, const StereoCamera& cam,
                          completion::OrientedPoints* pts, Mesh* flow) {
  auto P = [&](int u, int v) -> Eigen::Vector3f { return cam.unproject(u, v, depth.at<float>(v, u)).cast<float>(); };
  for (int v = 1; v + 1 < depth.rows; ++v)
    for (int u = 1; u + 1 < depth.cols; ++u) {
      if (!mask.at<std::uint8_t>(v, u)) continue;
      const float z = depth.at<float>(v, u);
      bool ok = std::isfinite(z);
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && ok; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        ok = mask.at<std::uint8_t>(vv, uu) && std::abs(depth.at<float>(vv, uu) - z) < 0.03f;
      }
      if (!ok) continue;
      Eigen::Vector3f n = (P(u + 1, v) - P(u - 1, v)).cross(P(u, v + 1) - P(u, v - 1));
      if (n.norm() == 0) continue;
      n.normalize();
      const Eigen::Vector3f p = P(u, v);
      if (n.dot(p) > 0) n = -n;
      pts->points.push_back(p);
      pts->normals.push_back(n);
      if (flow && !velocity.empty()) {
        const cv::Vec3f vel = velocity.at<cv::Vec3f>(v, u);
        flow->positions.push_back(p);
        flow->velocities.emplace_back(vel[0], vel[1], vel[2]);
        flow->visible.push_back(1);
      }
    }
}

// A completion input from a rendered synthetic frame, its stereo and scene flow from the true
// depth and velocity.
inline completion::CompletionFrame truthCompletionFrame(const synthetic::Frame& f, const StereoCamera& cam) {
  completion::CompletionFrame in;
  in.stamp = f.time;
  in.camera = cam;
  in.left_mask = f.left_mask;
  in.right_mask = f.right_mask;
  depthToPoints(f.left_depth, f.left_mask, f.left_velocity, cam, &in.stereo, &in.scene_flow);
  return in;
}

}  // namespace completion_test
}  // namespace fiv
