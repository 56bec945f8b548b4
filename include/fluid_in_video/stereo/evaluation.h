// Stereo evaluation helpers (ROS-free): Middlebury v2 scenes and bad-pixel scores, OpenCV's
// StereoSGBM as the baseline, PFM output. Used by the accuracy tests and the fiv_eval_stereo CLI.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace stereo {

struct MiddleburyScene {
  std::string name;
  cv::Mat left, right;        // CV_8UC3, BGR as read by OpenCV
  cv::Mat1f ground_truth;     // pixels, NaN = unknown
  cv::Mat1b nonocc, all, disc;  // 255 = evaluate (disc: 255 near discontinuities only)
  int max_disparity = 0;      // line 2 of info.txt
};

// Reads <dir>/{imL,imR,groundtruth,nonocc,all,disc}.png and info.txt. False with *error when
// a file is missing or unreadable.
// Without info.txt, falls back to loadMiddlebury2006Pair(dir, <last path component>).
bool loadMiddleburyScene(const std::string& dir, MiddleburyScene* scene, std::string* error = nullptr);

// Middlebury 2006 full-size pair as OpenCV's samples ship it (e.g. aloe): <dir>/<base>L and
// <base>R (.png or .jpg), <base>GT.png (left view, value = disparity in px, 0 = unknown).
// nonocc = all = known ground truth (no right view to tell occlusions apart); disc = known
// pixels within a 9x9 window of a ground-truth jump > 2 px (Middlebury v2's rule);
// max_disparity = the ground truth's maximum rounded up to 16 labels, minus 1.
bool loadMiddlebury2006Pair(const std::string& dir, const std::string& base, MiddleburyScene* scene,
                            std::string* error = nullptr);

struct BadPixelScore {
  double nonocc = 0, all = 0, disc = 0;  // percent of evaluated pixels with |d - gt| > threshold
};
// NaN (unknown) estimates count as bad.
double badPixelPercent(const cv::Mat1f& disparity, const cv::Mat1f& ground_truth, const cv::Mat1b& eval_mask,
                       double threshold);
BadPixelScore scoreMiddlebury(const cv::Mat1f& disparity, const MiddleburyScene& scene, double threshold = 1.0);

// cv::StereoSGBM in OpenCV's own terms, for the benchmarks (the stage's stock-node settings are
// stereo_stage.h's SgbmParams, in stereo_image_proc's terms).
struct OpenCvSgbmParams {
  int min_disparity = 0;       // pixels
  int num_disparities = 64;    // pixels, rounded up to a multiple of 16
  int block_size = 5;          // pixels, odd
  int p1_per_pixel = 8;        // P1 = p1_per_pixel * channels * block_size^2 (unless p1 > 0)
  int p2_per_pixel = 32;       // P2 = p2_per_pixel * channels * block_size^2 (unless p2 > 0)
  int p1 = 0, p2 = 0;          // absolute penalties when > 0 (stereo_image_proc sets them so)
  int uniqueness_ratio = 10;   // percent
  int speckle_window = 100;    // pixels (0 = off)
  int speckle_range = 2;       // pixels
  int disp12_max_diff = 1;     // pixels, left-right check (-1 = off)
  int pre_filter_cap = 0;      // OpenCV's preFilterCap (0: OpenCV's own minimum, 15)
  bool grey = false;           // match the grey images (stereo_image_proc gets mono8)
  bool full_dp = false;        // MODE_HH (8 paths) instead of MODE_SGBM (5 paths)
  bool three_way = false;      // MODE_SGBM_3WAY: OpenCV's multi-threaded variant (MODE_SGBM runs on one thread)
};
// The strongest OpenCV configuration measured on Middlebury v2 (docs/stereo.md): colour, block 3,
// P1 = 8*3*9, P2 = 32*3*9, uniqueness 10, speckle 100 / 2, MODE_HH.
OpenCvSgbmParams strongSgbmParams(int num_disparities);
// What launch/stereo.launch gives stereo_image_proc (stereo:=sgbm): mono8, block 5, P1 200,
// P2 800, uniqueness 10, speckle 100 / 2, disp12MaxDiff 1, preFilterCap 31 (its default), MODE_SGBM.
OpenCvSgbmParams stereoImageProcSgbmParams(int num_disparities);
// OpenCV StereoSGBM on the whole pair; NaN where SGBM gives no disparity.
cv::Mat1f computeSgbm(const cv::Mat& left, const cv::Mat& right, const OpenCvSgbmParams& params);

// Portable float map (little endian, bottom-up rows); NaN written as +inf (Middlebury "unknown").
bool writePfm(const std::string& path, const cv::Mat1f& image);

}  // namespace stereo
}  // namespace fiv
