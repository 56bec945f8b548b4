// The background's depth made planar where the background is planar (issue 18 item 1): the rays
// refracted through a pool meet the floor, and the stereo depth's sub-pixel disparity noise there
// moves the texture they fetch. Planes (floor, walls) are fitted one after another in disparity
// space (u, v, f B / z), where a 3-D plane is a plane and the stereo's noise about uniform: PCL
// RANSAC, then least squares on the inliers. A pixel within inlier_disparity of a plane takes the
// plane's depth (the largest plane's where several hold it); the rest keep theirs.
// Only std and OpenCV in this header (PCL in planar_depth.cpp).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace render {

struct PlanarDepthParams {
  int max_planes = 4;             // planes fitted one after another
  double min_support = 0.05;      // fraction of the finite pixels a plane must hold to be used
  double inlier_disparity = 0.3;  // px: distance to a plane in disparity that counts as on it
  int max_iterations = 1000;      // RANSAC iterations per plane
  int sample_step = 2;            // px: the fits see every sample_step-th row and column
  unsigned seed = 1;              // RANSAC (PCL draws with std::rand)
  std::string validate() const;   // empty when usable, else the reason
};

struct PlanarDepthReport {
  int planes = 0;           // planes used
  int pixels_on_planes = 0;  // pixels that took a plane's depth
};

// depth: CV_32FC1 m, NaN or <= 0 unknown; focal_baseline: f B (px m), disparity = f B / z.
// Returns the depth with the planes' pixels replaced (a copy of depth when no plane holds
// min_support, or when the params or the inputs are unusable: then *error says why).
cv::Mat1f planarizeDepth(const cv::Mat1f& depth, double focal_baseline, const PlanarDepthParams& params,
                         PlanarDepthReport* report = nullptr, std::string* error = nullptr);

}  // namespace render
}  // namespace fiv
