// Fills the pixels whose forward and backward flows disagree (a part the flow lost, or one that is
// occluded in the other frame) from the consistent pixels around them, interpolated along the
// image's edges (EpicFlow's edge-aware interpolation, opencv_contrib ximgproc): docs/flow.md,
// "Forward-backward fill".
#pragma once

#include <opencv2/core.hpp>

namespace fiv {
namespace flow {

// `flow` (CV_32FC2, image -> the other frame), `fb_error` (CV_32FC1, forwardBackwardError of it),
// `image` (CV_8UC1 or CV_8UC3, the flow's first frame, whose edges bound the interpolation),
// `region` (CV_8UC1, nonzero = filled where inconsistent; empty = the whole image). A pixel is
// consistent where fb_error <= max_error. Returns the flow with the region's inconsistent
// pixels replaced; unchanged when fewer than min_fraction of the region's pixels are consistent
// (too little to interpolate from: the flow is lost as a whole, not in parts). `scale` in (0, 1]:
// the interpolation runs on the image resized by it (cheaper), the result resized back.
cv::Mat fillInconsistentFlow(const cv::Mat& flow, const cv::Mat& fb_error, const cv::Mat& image,
                             const cv::Mat& region, double max_error, double min_fraction, double scale = 1.0);

}  // namespace flow
}  // namespace fiv
