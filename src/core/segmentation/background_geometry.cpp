#include "fluid_in_video/segmentation/background_geometry.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

namespace fiv {
namespace segmentation {

namespace {

cv::Mat toGray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, cv::COLOR_RGB2GRAY);  // the channel order only changes the weights
  return g;
}

// Census transform: one bit per window neighbour, set when it is darker than the centre.
// Pixels whose window leaves the image get no bits compared there (0).
cv::Mat census(const cv::Mat& gray, int window) {
  const int r = window / 2, w = gray.cols, h = gray.rows;
  cv::Mat out(gray.size(), CV_64FC1);  // 64-bit words stored in a double-sized cell
  for (int y = 0; y < h; ++y) {
    std::uint64_t* o = out.ptr<std::uint64_t>(y);
    for (int x = 0; x < w; ++x) {
      const std::uint8_t c = gray.at<std::uint8_t>(y, x);
      std::uint64_t bits = 0;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int yy = std::clamp(y + dy, 0, h - 1), xx = std::clamp(x + dx, 0, w - 1);
          bits = (bits << 1) | (gray.at<std::uint8_t>(yy, xx) < c ? 1u : 0u);
        }
      o[x] = bits;
    }
  }
  return out;
}

}  // namespace

std::string GeometryEvidenceParams::validate() const {
  std::ostringstream s;
  if (census_window < 3 || census_window > 7 || census_window % 2 == 0) s << "census_window must be 3, 5 or 7";
  else if (fine_census_window != 0 && (fine_census_window < 3 || fine_census_window > census_window || fine_census_window % 2 == 0))
    s << "fine_census_window must be 0 or odd in [3, census_window]";
  else if (aggregation_radius < 0 || aggregation_radius > 10) s << "aggregation_radius must be in [0, 10] px";
  else if (!(disparity_margin >= 0.5 && disparity_margin <= 10)) s << "disparity_margin must be in [0.5, 10] px";
  else if (max_disparity < 1 || max_disparity > 1024) s << "max_disparity must be in [1, 1024] px";
  else if (!(cost_scale > 0)) s << "cost_scale must be > 0";
  else if (!(texture_scale > 0)) s << "texture_scale must be > 0";
  return s.str();
}

namespace {

// The evidence with census windows of side `window` (input checked by the caller).
cv::Mat1f evidenceWithWindow(const cv::Mat& reference, const cv::Mat& other, const cv::Mat1f& background_disparity,
                             bool reference_is_left, const GeometryEvidenceParams& p, int window) {
  cv::Mat1f evidence(reference.size(), 0.f);
  const int w = reference.cols, h = reference.rows;
  const cv::Mat cr = census(toGray(reference), window), co = census(toGray(other), window);
  const float bits = static_cast<float>(window * window - 1);
  const float kInf = std::numeric_limits<float>::infinity();

  // Running minima of the aggregated cost at the background's disparities and at nearer ones,
  // and the sum over every searched disparity (how distinct a good match is from a bad one).
  cv::Mat1f c_bg(h, w, kInf), c_near(h, w, kInf), c_sum(h, w, 0.f);
  cv::Mat1i c_count(h, w, 0);
  double lo_d = 1e9;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = background_disparity(y, x);
      if (d > 0 && std::isfinite(d)) lo_d = std::min(lo_d, static_cast<double>(d));
    }
  if (lo_d > p.max_disparity) return evidence;
  const int d0 = std::max(0, static_cast<int>(std::floor(lo_d - p.disparity_margin)));
  const int r = p.aggregation_radius;
  cv::Mat1f slice(h, w), agg;
  for (int d = d0; d <= p.max_disparity; ++d) {
    for (int y = 0; y < h; ++y) {
      const std::uint64_t* a = cr.ptr<std::uint64_t>(y);
      const std::uint64_t* b = co.ptr<std::uint64_t>(y);
      float* s = slice.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const int xo = reference_is_left ? x - d : x + d;
        s[x] = (xo < 0 || xo >= w) ? bits : static_cast<float>(__builtin_popcountll(a[x] ^ b[xo]));
      }
    }
    if (r > 0) {
      const cv::Size box(2 * r + 1, 2 * r + 1);
      cv::boxFilter(slice, agg, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
      // Shiftable windows: the best of the boxes that contain the pixel, so that a pixel next
      // to a depth edge is judged by the window on its own side (less fattening).
      if (p.shiftable_windows) cv::erode(agg, agg, cv::getStructuringElement(cv::MORPH_RECT, box), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    } else {
      agg = slice;
    }
    for (int y = 0; y < h; ++y) {
      const float* bd = background_disparity.ptr<float>(y);
      const float* c = agg.ptr<float>(y);
      float* mb = c_bg.ptr<float>(y);
      float* mn = c_near.ptr<float>(y);
      float* sum = c_sum.ptr<float>(y);
      int* count = c_count.ptr<int>(y);
      for (int x = 0; x < w; ++x) {
        if (!(bd[x] > 0) || !std::isfinite(bd[x])) continue;
        const int xo = reference_is_left ? x - d : x + d;
        if (xo < 0 || xo >= w) continue;  // the match leaves the image: no evidence from it
        if (std::abs(d - bd[x]) <= p.disparity_margin) mb[x] = std::min(mb[x], c[x]);
        else if (d > bd[x]) mn[x] = std::min(mn[x], c[x]);
        sum[x] += c[x];
        ++count[x];
      }
    }
  }
  // Where every disparity matches about equally (no texture, noise only), the best of many
  // nearer disparities beats the background's by chance: the evidence is scaled by how far
  // the best match lies below the mean cost over all searched disparities.
  const float scale = static_cast<float>(p.cost_scale), texture = static_cast<float>(p.texture_scale);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float b = c_bg(y, x), n = c_near(y, x);
      if (!std::isfinite(b) || !std::isfinite(n) || c_count(y, x) == 0) continue;
      const float mean = c_sum(y, x) / c_count(y, x);
      const float distinct = std::clamp((mean - std::min(b, n)) / texture, 0.f, 1.f);
      evidence(y, x) = distinct * std::clamp((n - b) / scale, -1.f, 1.f);
    }
  return evidence;
}

}  // namespace

cv::Mat1f backgroundGeometryEvidence(const cv::Mat& reference, const cv::Mat& other, const cv::Mat1f& background_disparity,
                                     bool reference_is_left, const GeometryEvidenceParams& p) {
  if (reference.empty() || other.size() != reference.size() || background_disparity.size() != reference.size() ||
      (reference.type() != CV_8UC3 && reference.type() != CV_8UC1) || other.type() != reference.type() ||
      !p.validate().empty())
    return cv::Mat1f(reference.size(), 0.f);
  cv::Mat1f evidence = evidenceWithWindow(reference, other, background_disparity, reference_is_left, p, p.census_window);
  if (p.fine_census_window > 0) {
    // Multiple windows: next to an object a wide census window also compares object pixels,
    // and the background between thin parts (legs, a neck) looks nearer than it is; the
    // background counts as confirmed where either window confirms it.
    const cv::Mat1f fine = evidenceWithWindow(reference, other, background_disparity, reference_is_left, p, p.fine_census_window);
    evidence = cv::max(evidence, fine);
  }
  return evidence;
}

cv::Mat1f warpDisparityToRight(const cv::Mat1f& left) {
  cv::Mat1f right(left.size(), std::numeric_limits<float>::quiet_NaN());
  const int w = left.cols;
  for (int y = 0; y < left.rows; ++y) {
    const float* l = left.ptr<float>(y);
    float* r = right.ptr<float>(y);
    // Each pair of neighbouring left pixels on one surface (disparities within 1 px) covers
    // the right pixels between their matches; the nearer surface (larger d) wins.
    for (int x = 0; x < w; ++x) {
      const float d0 = l[x];
      if (!(d0 > 0) || !std::isfinite(d0)) continue;
      const float d1 = x + 1 < w ? l[x + 1] : std::numeric_limits<float>::quiet_NaN();
      const bool span = d1 > 0 && std::isfinite(d1) && std::abs(d1 - d0) < 1.f;
      const float xa = x - d0, xb = span ? (x + 1) - d1 : xa;
      for (int xr = static_cast<int>(std::ceil(std::min(xa, xb))); xr <= static_cast<int>(std::floor(std::max(xa, xb))); ++xr) {
        if (xr < 0 || xr >= w) continue;
        const float t = xb != xa ? (xr - xa) / (xb - xa) : 0.f;
        const float d = d0 + t * ((span ? d1 : d0) - d0);
        if (!(r[xr] >= d)) r[xr] = d;  // NaN or farther: replace
      }
    }
  }
  return right;
}

}  // namespace segmentation
}  // namespace fiv
