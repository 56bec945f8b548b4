#include "fluid_in_video/flow/extrapolate_flow.h"

#include <cmath>
#include <stdexcept>

namespace fiv {
namespace flow {

cv::Mat extrapolateFlow(const cv::Mat& flow, int direction) {
  if (flow.type() != CV_32FC2) throw std::invalid_argument("extrapolateFlow: flow must be CV_32FC2");
  if (direction != 1 && direction != -1) throw std::invalid_argument("extrapolateFlow: direction must be +1 or -1");
  const int w = flow.cols, h = flow.rows;
  cv::Mat sum(flow.size(), CV_32FC3, cv::Scalar(0, 0, 0));  // weighted u, v and the weight
  for (int y = 0; y < h; ++y) {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < w; ++x) {
      const cv::Vec2f v = f[x];
      if (!std::isfinite(v[0]) || !std::isfinite(v[1])) continue;
      const float tx = x + direction * v[0], ty = y + direction * v[1];
      if (!(tx > -1.f && ty > -1.f && tx < w && ty < h)) continue;
      const int x0 = static_cast<int>(std::floor(tx)), y0 = static_cast<int>(std::floor(ty));
      const float ax = tx - x0, ay = ty - y0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int px = x0 + dx, py = y0 + dy;
          if (px < 0 || py < 0 || px >= w || py >= h) continue;
          const float wt = (dx ? ax : 1.f - ax) * (dy ? ay : 1.f - ay);
          cv::Vec3f& s = sum.at<cv::Vec3f>(py, px);
          s[0] += wt * v[0];
          s[1] += wt * v[1];
          s[2] += wt;
        }
    }
  }
  cv::Mat out(flow.size(), CV_32FC2);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* s = sum.ptr<cv::Vec3f>(y);
    cv::Vec2f* o = out.ptr<cv::Vec2f>(y);
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < w; ++x)
      o[x] = s[x][2] > 1e-3f                                        ? cv::Vec2f(s[x][0] / s[x][2], s[x][1] / s[x][2])
             : std::isfinite(f[x][0]) && std::isfinite(f[x][1]) ? f[x]
                                                                : cv::Vec2f(0.f, 0.f);
  }
  return out;
}

}  // namespace flow
}  // namespace fiv
