#include "fluid_in_video/flow/fill_inconsistent_flow.h"

#include <opencv2/ximgproc/sparse_match_interpolator.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace fiv {
namespace flow {

namespace {
// The interpolator's cost grows with its points and neighbours: a grid of at most this many
// consistent pixels, and each pixel's fit from the nearest kNeighbours (docs/flow.md).
constexpr double kMaxPoints = 1000;
constexpr int kNeighbours = 64;
}  // namespace

cv::Mat fillInconsistentFlow(const cv::Mat& flow, const cv::Mat& fb_error, const cv::Mat& image,
                             const cv::Mat& region, double max_error, double min_fraction) {
  if (flow.type() != CV_32FC2 || fb_error.type() != CV_32FC1 || fb_error.size() != flow.size() ||
      image.size() != flow.size() || (image.type() != CV_8UC1 && image.type() != CV_8UC3) ||
      (!region.empty() && (region.type() != CV_8UC1 || region.size() != flow.size())))
    throw std::invalid_argument("fillInconsistentFlow: flow CV_32FC2, fb_error CV_32FC1, image 8-bit, region CV_8UC1, one size");
  const cv::Mat in = region.empty() ? cv::Mat(flow.size(), CV_8UC1, cv::Scalar(255)) : (region != 0);
  const cv::Mat ok = (fb_error <= max_error) & in;  // NaN and +inf compare false
  const int n_in = cv::countNonZero(in), n_ok = cv::countNonZero(ok);
  if (n_in == 0 || n_ok == n_in || n_ok < min_fraction * n_in || n_ok < 3) return flow;
  const int stride = std::max(1, static_cast<int>(std::ceil(std::sqrt(n_ok / kMaxPoints))));
  std::vector<cv::Point2f> from, to;
  for (int y = 0; y < flow.rows; y += stride) {
    const uchar* o = ok.ptr<uchar>(y);
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < flow.cols; x += stride)
      if (o[x]) {
        from.emplace_back(static_cast<float>(x), static_cast<float>(y));
        to.emplace_back(x + f[x][0], y + f[x][1]);
      }
  }
  if (from.size() < 3) return flow;
  cv::Mat dense;
  cv::Ptr<cv::ximgproc::EdgeAwareInterpolator> ea = cv::ximgproc::createEdgeAwareInterpolator();
  ea->setK(std::min(kNeighbours, static_cast<int>(from.size())));
  ea->interpolate(image, from, image, to, dense);
  cv::Mat out = flow.clone();
  const cv::Mat fill = in & ~ok;
  dense.copyTo(out, fill);
  return out;
}

}  // namespace flow
}  // namespace fiv
