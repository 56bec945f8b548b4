// How much the part of a frame called background still looks like the background: the
// normalised cross-correlation of their grey images over the pixels outside the foreground mask
// (1 = the same up to gain and offset, 0 = unrelated, -1 = inverted). A wrong background or a
// global change of the scene's look lowers it; exposure flicker does not, and the object does
// not count. A slightly moved camera keeps much of it (a room's low frequencies). The background geometry can call such a frame background (its census
// matches survive a global change), so the segmentation stage warns from this figure as well as
// from the share of foreground.
//
//   const double c = viewCorrelation(frame, backgroundGrey(background_frames), mask);
//   if (c < 0.5) warn(...);
//
// Only OpenCV here.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace fiv {
namespace segmentation {

// The per-pixel mean of the frames' grey images (CV_8UC3 RGB or CV_8UC1, one size); empty when none.
cv::Mat1f backgroundGrey(const std::vector<cv::Mat>& frames);

// image: CV_8UC3 RGB or CV_8UC1 of background_grey's size; foreground: CV_8UC1 of that size
// (non-zero = left out) or empty (every pixel). NaN when the sizes differ, fewer than 100 pixels
// are left, or either image is flat over them (no correlation is defined).
double viewCorrelation(const cv::Mat& image, const cv::Mat1f& background_grey, const cv::Mat1b& foreground = cv::Mat1b());

}  // namespace segmentation
}  // namespace fiv
