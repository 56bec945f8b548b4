#include "fluid_in_video/eval_pipeline/occlusion_check.h"

#include <cmath>
#include <cstdlib>

namespace fiv {
namespace eval_pipeline {

OcclusionScore occludedPixelsChanged(const cv::Mat& composite, const cv::Mat& input, const cv::Mat1f& object_depth,
                                     const cv::Mat& object_mask, const cv::Mat1f& liquid_depth, int tolerance) {
  CV_Assert(composite.type() == CV_8UC3 && input.type() == CV_8UC3 && object_mask.type() == CV_8UC1);
  CV_Assert(composite.size() == input.size() && input.size() == object_depth.size() &&
            object_depth.size() == object_mask.size() && object_mask.size() == liquid_depth.size());
  OcclusionScore s;
  for (int y = 0; y < input.rows; ++y)
    for (int x = 0; x < input.cols; ++x) {
      const float zo = object_depth(y, x), zl = liquid_depth(y, x);
      if (!object_mask.at<unsigned char>(y, x) || !std::isfinite(zl) || !(zo < zl)) continue;
      ++s.occluded;
      const cv::Vec3b a = composite.at<cv::Vec3b>(y, x), b = input.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k)
        if (std::abs(int(a[k]) - int(b[k])) > tolerance) { ++s.changed; break; }
    }
  return s;
}

OcclusionScore& operator+=(OcclusionScore& a, const OcclusionScore& b) {
  a.occluded += b.occluded;
  a.changed += b.changed;
  return a;
}

}  // namespace eval_pipeline
}  // namespace fiv
