// The scene's dominant light from the background's shading (issue 18 item 5): the grey level of
// the background's pixels is fitted as Lambertian shading of their depth normals,
// I = a + b max(0, n . l) for a directional light l, or I = a + b max(0, n . l(x)) / |P - x|^2 for a
// lamp at P (l(x) towards P), a and b > 0 by least squares for each candidate light; the candidate
// of the least residual wins (directions on a Fibonacci sphere; lamps at those directions and a few
// distances from the background's centroid), refined by a pattern search. The texture's albedo is
// the fit's noise. Camera frame
// (x right, y down, z forward). Only std, Eigen and OpenCV here.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace render {

struct LightEstimateParams {
  int directions = 500;                          // candidate directions (Fibonacci sphere), then a pattern search
  std::vector<double> lamp_distances{0.75, 1.25, 2.0, 3.0};  // m from the centroid; empty: directional only
  int sample_step = 5;                           // px between the pixels used
  int normal_step = 3;                           // px: the normal from the points this far either side
  double max_depth_jump = 0.03;                  // relative: no normal across a larger depth step
  int min_pixels = 500;                          // usable pixels needed
  std::string validate() const;
};

struct LightEstimate {
  bool ok = false;
  std::string error;                               // why not, when !ok
  bool point = false;                              // a lamp fits better than a directional light
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit, towards the light (the lamp: from the centroid)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // the lamp (point only), m
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();   // of the background points used, m
  double ambient = 0.0, gain = 0.0;                // a, b of the fit (grey levels)
  double rms = 0.0;                                // residual, grey levels
  int pixels = 0;
  // Towards the light from a point p (the lamp's direction there, or the directional light's).
  Eigen::Vector3d directionFrom(const Eigen::Vector3d& p) const {
    return point ? Eigen::Vector3d((position - p).normalized()) : direction;
  }
};

// image: CV_8UC3 RGB (or CV_8UC1) of the background; depth: CV_32FC1 m (NaN / <= 0 unknown), the
// same size; fx, fy, cx, cy: the camera's intrinsics.
LightEstimate estimateLight(const cv::Mat& image, const cv::Mat1f& depth, double fx, double fy, double cx, double cy,
                            const LightEstimateParams& params = LightEstimateParams());

}  // namespace render
}  // namespace fiv
