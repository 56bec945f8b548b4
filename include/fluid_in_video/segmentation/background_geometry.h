// Background geometry as evidence for segmentation (paper §3.1 keeps the background's geometry
// beside its appearance; ROS-free). A pixel that changed colour but whose stereo pair still
// matches at the background's disparity is background: a shadow, a lighting change, flicker.
// An object in front of the background matches at a larger (nearer) disparity instead.
//
//   backgroundGeometryEvidence(reference, other, background_disparity, reference_is_left, params)
//       per pixel s in [-1, 1]: +1 = the pair matches at the background's disparity clearly
//       better than at any nearer one, -1 = a nearer disparity matches clearly better, 0 =
//       undecided (no texture, no background disparity there, the match leaves the image,
//       half-occlusions where neither fits); scaled down where no disparity matches clearly. Costs: census transforms (invariant to each
//       camera's gain and to a shadow's darkening), Hamming distances box-aggregated.
//   warpDisparityToRight(left_disparity)
//       the right view's background disparity by z-buffered forward warping of the left one.
// Degenerate input: an empty or all-unknown disparity gives all-zero evidence, no throw.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace segmentation {

struct GeometryEvidenceParams {
  int census_window = 5;          // px, odd, 3..7: census transform window side
  int fine_census_window = 3;     // px: also this smaller window, the evidence the larger of both (0 = off)
  int aggregation_radius = 2;     // px: costs averaged over a (2r+1)^2 box
  bool shiftable_windows = false; // true: the best box containing the pixel instead of the centred one
  double disparity_margin = 1.0;  // px: disparities within this of the background's are "the background's"
  int max_disparity = 64;         // px: largest disparity searched for a nearer match
  double cost_scale = 2.0;        // census bits (window average): a cost difference this large gives |s| = 1
  double texture_scale = 2.0;     // census bits: full evidence needs the best match this far below the mean
                                  // cost over the searched disparities (untextured: less evidence)
  std::string validate() const;   // empty when usable
};

// reference, other: CV_8UC3 or CV_8UC1 rectified images of the same size (any channel order);
// background_disparity: CV_32FC1 of the reference view, pixels, NaN or <= 0 = unknown; the
// reference pixel x matches other pixel x - d when reference_is_left, x + d otherwise.
// Returns CV_32FC1 evidence s (all 0 for invalid input).
cv::Mat1f backgroundGeometryEvidence(const cv::Mat& reference, const cv::Mat& other, const cv::Mat1f& background_disparity,
                                     bool reference_is_left, const GeometryEvidenceParams& params);

// Right-view disparity d_r (right pixel x sees what left pixel x + d_r sees) from the left one,
// nearest surface kept where several land on a pixel, holes (occluded in the left view) NaN.
cv::Mat1f warpDisparityToRight(const cv::Mat1f& left_disparity);

}  // namespace segmentation
}  // namespace fiv
