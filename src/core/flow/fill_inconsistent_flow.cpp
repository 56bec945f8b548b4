#include "fluid_in_video/flow/fill_inconsistent_flow.h"

#include <opencv2/imgproc.hpp>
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
                             const cv::Mat& region, double max_error, double min_fraction, double scale) {
  if (flow.type() != CV_32FC2 || fb_error.type() != CV_32FC1 || fb_error.size() != flow.size() ||
      image.size() != flow.size() || (image.type() != CV_8UC1 && image.type() != CV_8UC3) ||
      (!region.empty() && (region.type() != CV_8UC1 || region.size() != flow.size())))
    throw std::invalid_argument("fillInconsistentFlow: flow CV_32FC2, fb_error CV_32FC1, image 8-bit, region CV_8UC1, one size");
  if (!(scale > 0 && scale <= 1)) throw std::invalid_argument("fillInconsistentFlow: scale must be in (0, 1]");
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
        const float sx = static_cast<float>(scale * x), sy = static_cast<float>(scale * y);
        from.emplace_back(sx, sy);
        to.emplace_back(sx + static_cast<float>(scale) * f[x][0], sy + static_cast<float>(scale) * f[x][1]);
      }
  }
  if (from.size() < 3) return flow;
  // scale < 1: the interpolation on a coarser grid (its cost is per pixel of the image), the
  // result resized back and its displacements scaled up.
  cv::Mat small = image;
  if (scale < 1) cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat dense;
  cv::Ptr<cv::ximgproc::EdgeAwareInterpolator> ea = cv::ximgproc::createEdgeAwareInterpolator();
  ea->setK(std::min(kNeighbours, static_cast<int>(from.size())));
  ea->interpolate(small, from, small, to, dense);
  if (scale < 1) {
    cv::resize(dense, dense, flow.size(), 0, 0, cv::INTER_LINEAR);
    dense *= 1.0 / scale;
  }
  cv::Mat out = flow.clone();
  const cv::Mat fill = in & ~ok;
  dense.copyTo(out, fill);
  return out;
}

}  // namespace flow
}  // namespace fiv
