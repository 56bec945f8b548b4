#include "fluid_in_video/render/scene_depth.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace fiv {
namespace render {

cv::Mat1f disparityToDepth(const cv::Mat1f& disparity, double f, double baseline, double delta_cx,
                           double min_disparity) {
  cv::Mat1f depth(disparity.size(), std::numeric_limits<float>::quiet_NaN());
  const double fb = f * baseline;
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const double dd = double(d[x]) - delta_cx;
      if (std::isfinite(dd) && dd > min_disparity && dd > 0.0) z[x] = static_cast<float>(fb / dd);
    }
  }
  return depth;
}

bool combineSceneDepth(const cv::Mat& background_depth, const cv::Mat& foreground_depth, cv::Mat1f* scene,
                       std::string* error, double foreground_margin) {
  scene->release();
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(foreground_margin >= 0.0 && foreground_margin < 0.5)) return fail("foreground_margin must be in [0, 0.5)");
  for (const cv::Mat* m : {&background_depth, &foreground_depth})
    if (!m->empty() && m->type() != CV_32FC1) return fail("scene depth must be 32FC1 (metres)");
  if (!background_depth.empty() && !foreground_depth.empty() && background_depth.size() != foreground_depth.size()) {
    std::ostringstream s;
    s << "background depth is " << background_depth.cols << "x" << background_depth.rows << ", foreground depth "
      << foreground_depth.cols << "x" << foreground_depth.rows;
    return fail(s.str());
  }
  const cv::Mat& any = background_depth.empty() ? foreground_depth : background_depth;
  if (any.empty()) return true;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float nearer = float(1.0 - foreground_margin);
  scene->create(any.size());
  for (int y = 0; y < any.rows; ++y) {
    const float* b = background_depth.empty() ? nullptr : background_depth.ptr<float>(y);
    const float* f = foreground_depth.empty() ? nullptr : foreground_depth.ptr<float>(y);
    float* s = scene->ptr<float>(y);
    for (int x = 0; x < any.cols; ++x) {
      float z = nan;
      if (b && std::isfinite(b[x]) && b[x] > 0.f) z = b[x];
      if (f && std::isfinite(f[x]) && f[x] > 0.f && !(nearer * f[x] >= z)) z = nearer * f[x];
      s[x] = z;
    }
  }
  return true;
}

}  // namespace render
}  // namespace fiv
