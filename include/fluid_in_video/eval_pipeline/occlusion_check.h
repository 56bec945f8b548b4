// The composite where the real object occludes the liquid (the true object is nearer than the
// liquid's surface along the pixel's ray): there the output must be the input image unchanged.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>

namespace fiv {
namespace eval_pipeline {

struct OcclusionScore {
  std::size_t occluded = 0;  // pixels of the true object nearer than the liquid
  std::size_t changed = 0;   // of those, composite differs from input by more than the tolerance
  double changedFraction() const { return occluded ? double(changed) / occluded : 0.0; }
};

// composite, input: CV_8UC3 of one size; object_depth: CV_32FC1 true depth (m) of the surface
// seen; object_mask: CV_8UC1, nonzero = the true object; liquid_depth: CV_32FC1 nearest liquid
// depth (m), NaN = no liquid (depth_raster.h). A pixel changed when any channel differs by more
// than tolerance grey levels.
OcclusionScore occludedPixelsChanged(const cv::Mat& composite, const cv::Mat& input, const cv::Mat1f& object_depth,
                                     const cv::Mat& object_mask, const cv::Mat1f& liquid_depth, int tolerance = 0);
OcclusionScore& operator+=(OcclusionScore& a, const OcclusionScore& b);

}  // namespace eval_pipeline
}  // namespace fiv
