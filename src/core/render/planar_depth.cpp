#include "fluid_in_video/render/planar_depth.h"

#include "../common/planes_in_turn.h"

#include <cmath>
#include <cstdlib>
#include <vector>

namespace fiv {
namespace render {

std::string PlanarDepthParams::validate() const {
  if (max_planes < 0) return "max_planes must be >= 0";
  if (!(min_support > 0 && min_support <= 1)) return "min_support must be in (0, 1]";
  if (!(inlier_disparity > 0)) return "inlier_disparity must be > 0";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (sample_step < 1) return "sample_step must be >= 1";
  return "";
}

cv::Mat1f planarizeDepth(const cv::Mat1f& depth, double focal_baseline, const PlanarDepthParams& params,
                         PlanarDepthReport* report, std::string* error) {
  if (report) *report = PlanarDepthReport();
  cv::Mat1f out = depth.clone();
  std::string why = params.validate();
  if (why.empty() && !(focal_baseline > 0)) why = "focal_baseline must be > 0";
  if (!why.empty()) {
    if (error) *error = why;
    return out;
  }
  const auto disparityAt = [&](int y, int x) {
    const float z = depth(y, x);
    return std::isfinite(z) && z > 0 ? focal_baseline / z : -1.0;
  };
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (int y = 0; y < depth.rows; y += params.sample_step)
    for (int x = 0; x < depth.cols; x += params.sample_step) {
      const double d = disparityAt(y, x);
      if (d > 0) cloud->push_back(pcl::PointXYZ(float(x), float(y), float(d)));
    }
  const std::size_t need = std::size_t(std::ceil(params.min_support * double(cloud->size())));
  std::vector<Eigen::Vector3d> planes;  // disparity = p[0] x + p[1] y + p[2]
  std::srand(params.seed);
  internal::planesInTurn(
      cloud, params.inlier_disparity, params.max_iterations, std::max<std::size_t>(need, 3),
      [&] { return int(planes.size()) < params.max_planes; },
      [&](const Eigen::VectorXf& refined, const std::vector<int>& inliers) {
        if (inliers.size() < need) return 0.0;  // the planes come largest first
        // Only a plane that is a function of (x, y) in disparity (not seen edge-on) gives a depth.
        if (std::abs(refined[2]) > 0.5f * Eigen::Vector3f(refined[0], refined[1], refined[2]).norm())
          planes.emplace_back(-refined[0] / refined[2], -refined[1] / refined[2], -refined[3] / refined[2]);
        // The points this plane explains (twice the inlier distance: no ghost of it from its own
        // noise's tail) leave the search for the next one.
        return 2 * params.inlier_disparity;
      });
  int on = 0;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const double d = disparityAt(y, x);
      if (d <= 0) continue;
      double plane_d = 0;  // the first plane (the largest) that holds the pixel
      for (const Eigen::Vector3d& p : planes) {
        const double dp = p[0] * x + p[1] * y + p[2];
        if (dp > 0 && std::abs(d - dp) <= params.inlier_disparity) {
          plane_d = dp;
          break;
        }
      }
      if (plane_d > 0) {
        out(y, x) = float(focal_baseline / plane_d);
        ++on;
      }
    }
  if (report) {
    report->planes = int(planes.size());
    report->pixels_on_planes = on;
  }
  if (error) error->clear();
  return out;
}

}  // namespace render
}  // namespace fiv
