#include "fluid_in_video/eval_pipeline/depth_raster.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fiv {
namespace eval_pipeline {

cv::Mat1f rasterizeDepth(const Mesh& mesh, const Pinhole& camera, double near) {
  cv::Mat1f depth(camera.size, std::numeric_limits<float>::quiet_NaN());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Eigen::Vector2d q[3];
    double inv_z[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = mesh.positions[t[k]].cast<double>();
      if (!(p.z() > near)) { ok = false; break; }
      q[k] = Eigen::Vector2d(camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy);
      inv_z[k] = 1.0 / p.z();
    }
    if (!ok) continue;
    const double area = (q[1] - q[0]).x() * (q[2] - q[0]).y() - (q[1] - q[0]).y() * (q[2] - q[0]).x();
    if (area == 0) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({q[0].x(), q[1].x(), q[2].x()}))));
    const int x1 = std::min(depth.cols - 1, static_cast<int>(std::floor(std::max({q[0].x(), q[1].x(), q[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({q[0].y(), q[1].y(), q[2].y()}))));
    const int y1 = std::min(depth.rows - 1, static_cast<int>(std::floor(std::max({q[0].y(), q[1].y(), q[2].y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        // Screen-space barycentrics; 1/z is affine in the image for a planar triangle.
        double w[3];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2d& a = q[(k + 1) % 3];
          const Eigen::Vector2d& b = q[(k + 2) % 3];
          w[k] = ((b - a).x() * (y - a.y()) - (b - a).y() * (x - a.x())) / area;
        }
        if (w[0] < 0 || w[1] < 0 || w[2] < 0) continue;
        const float z = static_cast<float>(1.0 / (w[0] * inv_z[0] + w[1] * inv_z[1] + w[2] * inv_z[2]));
        float& d = depth(y, x);
        if (!(d <= z)) d = z;  // NaN or farther
      }
  }
  return depth;
}

}  // namespace eval_pipeline
}  // namespace fiv
