// Optical-flow files and scoring (ROS-free): Middlebury .flo reader/writer, the Middlebury
// colour-wheel visualisation, and the standard error measures (endpoint and angular error over
// pixels with known ground truth).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace flow {

// Reads a Middlebury .flo file (float 202021.25 tag, int32 width, int32 height, interleaved
// u,v float32) with cv::readOpticalFlow. Returns a CV_32FC2 image; empty on any error (missing
// file, bad tag, truncated), with the reason in *error.
// Unknown values (|u| or |v| >= 1e9) are kept as they are: use flowKnownMask().
cv::Mat readFlo(const std::string& path, std::string* error = nullptr);

// Writes a CV_32FC2 flow as .flo (cv::writeOpticalFlow). NaN components are written as 1e10
// (unknown). False on error.
bool writeFlo(const std::string& path, const cv::Mat& flow, std::string* error = nullptr);

// 255 where both components are finite and below 1e9 in magnitude (Middlebury "known").
cv::Mat flowKnownMask(const cv::Mat& flow);

// Middlebury colour coding (Baker et al. colour wheel, 55 hues): hue = direction, saturation
// = magnitude / max_magnitude (max_magnitude <= 0: the largest known magnitude of this flow).
// Unknown pixels are black. Returns CV_8UC3 in BGR order (ready for cv::imwrite).
cv::Mat flowToColor(const cv::Mat& flow, float max_magnitude = -1.f);

struct FlowError {
  double epe = 0.0;           // mean endpoint error (pixels) over evaluated pixels
  double epe_median = 0.0;    // median endpoint error (pixels)
  double angular_deg = 0.0;   // mean angular error (degrees) of (u,v,1) vs (u_gt,v_gt,1)
  double outliers_3px = 0.0;  // fraction of evaluated pixels with EPE > 3 px
  long pixels = 0;            // number of evaluated pixels
};

// Errors of `estimate` against `truth` over the pixels where the truth is known, the estimate
// is finite and `mask` (optional CV_8UC1, nonzero = evaluate) is set. pixels == 0 when none.
FlowError evaluateFlow(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask = cv::Mat());

}  // namespace flow
}  // namespace fiv
