#include "fluid_in_video/segmentation/view_correlation.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

namespace fiv {
namespace segmentation {
namespace {

cv::Mat1f grey(const cv::Mat& image) {
  cv::Mat g = image;
  if (image.channels() == 3) cv::cvtColor(image, g, cv::COLOR_RGB2GRAY);
  cv::Mat1f f;
  g.convertTo(f, CV_32F);
  return f;
}

}  // namespace

cv::Mat1f backgroundGrey(const std::vector<cv::Mat>& frames) {
  if (frames.empty()) return cv::Mat1f();
  cv::Mat1f sum(frames.front().size(), 0.0f);
  for (const cv::Mat& f : frames) {
    if (f.size() != sum.size()) return cv::Mat1f();
    sum += grey(f);
  }
  return sum / static_cast<float>(frames.size());
}

double viewCorrelation(const cv::Mat& image, const cv::Mat1f& background_grey, const cv::Mat1b& foreground) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (image.empty() || image.size() != background_grey.size()) return nan;
  if (!foreground.empty() && foreground.size() != image.size()) return nan;
  cv::Mat1b use(image.size(), 255);
  if (!foreground.empty()) use.setTo(0, foreground);
  if (cv::countNonZero(use) < 100) return nan;
  const cv::Mat1f a = grey(image);
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa, use);
  cv::meanStdDev(background_grey, mb, sb, use);
  if (!(sa[0] > 1e-6) || !(sb[0] > 1e-6)) return nan;
  const cv::Mat1f product = (a - ma[0]).mul(background_grey - mb[0]);
  return cv::mean(product, use)[0] / (sa[0] * sb[0]);
}

}  // namespace segmentation
}  // namespace fiv
