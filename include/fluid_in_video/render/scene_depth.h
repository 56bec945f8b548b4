// The compositor's scene depth map (paper §6: "the 3D information of the scene directly from
// the depth map"): the static background's depth combined with this frame's foreground depth.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace render {

// Depth (m) from a disparity map (CV_32FC1, pixels) with z = f*B / (d - delta_cx), the
// convention of StereoCamera::depthFromDisparity and stereo_msgs/DisparityImage (delta_cx = 0
// there: its f and T already describe the rectified pair). Disparities that are not finite or
// <= delta_cx + min_disparity give NaN.
cv::Mat1f disparityToDepth(const cv::Mat1f& disparity, double f, double baseline, double delta_cx = 0.0,
                           double min_disparity = 0.0);

// Scene depth = per-pixel nearest of the background and foreground depths, over the values
// that are finite and > 0 (NaN where neither is). The foreground (a moving object, from this
// frame's stereo) counts foreground_margin of its depth nearer than measured: the object hides
// liquid that close behind its measured surface (stereo's depth error there is about 1-2 % at
// 2 m), so that an object standing in the liquid is never drawn over. Either input may be empty
// (then the other is used alone); both empty gives an empty Mat. Returns false with *error when
// the non-empty inputs are not CV_32FC1 or differ in size or the margin is not in [0, 0.5)
// (*scene then is empty).
bool combineSceneDepth(const cv::Mat& background_depth, const cv::Mat& foreground_depth, cv::Mat1f* scene,
                       std::string* error = nullptr, double foreground_margin = 0.02);

}  // namespace render
}  // namespace fiv
