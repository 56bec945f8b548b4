#include "fluid_in_video/segmentation/background_check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

namespace fiv {
namespace segmentation {

std::string BackgroundCheckParams::validate() const {
  if (!(change_threshold > 0)) return "background change_threshold must be > 0 grey levels";
  if (!(max_changed_fraction >= 0 && max_changed_fraction < 1)) return "max_changed_fraction must be in [0, 1)";
  return std::string();
}

BackgroundCheck checkBackgroundFrames(const std::vector<cv::Mat>& frames, const BackgroundCheckParams& params) {
  BackgroundCheck c;
  c.frames = static_cast<int>(frames.size());
  if (frames.size() < 2 || frames[0].empty()) return c;
  std::vector<cv::Mat1f> grey;
  for (const cv::Mat& f : frames) {
    if (f.size() != frames[0].size()) return c;  // the caller drops such pairs; nothing to compare
    cv::Mat g;
    if (f.channels() == 3) cv::cvtColor(f, g, cv::COLOR_RGB2GRAY);
    else g = f;
    cv::Mat1f gf;
    g.convertTo(gf, CV_32F);
    cv::blur(gf, gf, cv::Size(5, 5));
    grey.push_back(gf);
  }
  // Per-pixel median of the frames.
  const int n = static_cast<int>(grey.size());
  cv::Mat1f median(grey[0].size());
  std::vector<float> v(n);
  for (int y = 0; y < median.rows; ++y)
    for (int x = 0; x < median.cols; ++x) {
      for (int i = 0; i < n; ++i) v[i] = grey[i](y, x);
      std::nth_element(v.begin(), v.begin() + n / 2, v.end());
      median(y, x) = v[n / 2];
    }
  const double ref = cv::mean(median)[0];
  cv::Mat1b changed = cv::Mat1b::zeros(median.size());
  for (const cv::Mat1f& g : grey) {
    const double m = cv::mean(g)[0];
    const double gain = m > 1e-6 ? ref / m : 1.0;
    cv::Mat1f d;
    cv::absdiff(g * gain, median, d);
    changed.setTo(255, d > params.change_threshold);
  }
  const int count = cv::countNonZero(changed);
  c.changed_fraction = double(count) / double(changed.total());
  if (count > 0) c.changed_box = cv::boundingRect(changed);
  c.empty_scene = c.changed_fraction <= params.max_changed_fraction;
  if (!c.empty_scene) {
    char buf[300];
    std::snprintf(buf, sizeof(buf),
                  "%.1f %% of the view changes during the %d background frames (x %d..%d, y %d..%d): something moves "
                  "in them, so they are not the empty scene",
                  100.0 * c.changed_fraction, c.frames, c.changed_box.x, c.changed_box.x + c.changed_box.width - 1,
                  c.changed_box.y, c.changed_box.y + c.changed_box.height - 1);
    c.line = buf;
  }
  return c;
}

}  // namespace segmentation
}  // namespace fiv
