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
cv::Mat census(const cv::Mat& gray, int window) {
  const int r = window / 2, w = gray.cols, h = gray.rows;
  cv::Mat out(gray.size(), CV_64FC1);  // 64-bit words stored in a double-sized cell
  cv::Mat padded;  // the edge replicated: a neighbour outside the image is the nearest edge pixel
  cv::copyMakeBorder(gray, padded, r, r, r, r, cv::BORDER_REPLICATE);
  for (int y = 0; y < h; ++y) {
    std::uint64_t* o = out.ptr<std::uint64_t>(y);
    const std::uint8_t* c = padded.ptr<std::uint8_t>(y + r) + r;
    std::fill(o, o + w, 0);
    // Neighbours row by row (the bit order both views share), one shifted row at a time.
    for (int dy = -r; dy <= r; ++dy) {
      const std::uint8_t* row = padded.ptr<std::uint8_t>(y + r + dy) + r;
      for (int dx = -r; dx <= r; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const std::uint8_t* n = row + dx;
        for (int x = 0; x < w; ++x) o[x] = (o[x] << 1) | (n[x] < c[x] ? 1u : 0u);
      }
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

// Sums (is_min false) or minima over the (2r+1)^2 box around each pixel, the image's edge
// replicated: columns first, then rows through a copy padded by r on each side.
void boxFilter16(const std::vector<std::uint16_t>& in, int w, int h, int r, bool is_min,
                 std::vector<std::uint16_t>* col, std::vector<std::uint16_t>* row, std::vector<std::uint16_t>* out) {
  for (int y = 0; y < h; ++y) {
    std::uint16_t* o = col->data() + static_cast<std::size_t>(y) * w;
    std::copy_n(in.data() + static_cast<std::size_t>(std::clamp(y - r, 0, h - 1)) * w, w, o);
    for (int k = -r + 1; k <= r; ++k) {
      const std::uint16_t* a = in.data() + static_cast<std::size_t>(std::clamp(y + k, 0, h - 1)) * w;
      if (is_min)
        for (int x = 0; x < w; ++x) o[x] = std::min(o[x], a[x]);
      else
        for (int x = 0; x < w; ++x) o[x] = static_cast<std::uint16_t>(o[x] + a[x]);
    }
  }
  row->resize(static_cast<std::size_t>(w) + 2 * r);
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* c = col->data() + static_cast<std::size_t>(y) * w;
    std::uint16_t* p = row->data();
    std::fill(p, p + r, c[0]);
    std::copy_n(c, w, p + r);
    std::fill(p + r + w, p + 2 * r + w, c[w - 1]);
    std::uint16_t* o = out->data() + static_cast<std::size_t>(y) * w;
    std::copy_n(p, w, o);
    for (int k = 1; k <= 2 * r; ++k) {
      const std::uint16_t* a = p + k;
      if (is_min)
        for (int x = 0; x < w; ++x) o[x] = std::min(o[x], a[x]);
      else
        for (int x = 0; x < w; ++x) o[x] = static_cast<std::uint16_t>(o[x] + a[x]);
    }
  }
}

constexpr int kNone = std::numeric_limits<int>::max();

// One disparity's aggregated costs c into the running minima at the background's disparities
// (bg_lo <= d <= bg_hi) and at nearer ones (d >= near_lo, not the background's), the sum and the
// count over every searched disparity (pixels with a known background disparity).
void accumulate(int d, const float* __restrict c, const int* __restrict known, const int* __restrict bg_lo,
                const int* __restrict bg_hi, const int* __restrict near_lo, float* __restrict min_bg,
                float* __restrict min_near, float* __restrict sum, int* __restrict count, int n) {
  for (int x = 0; x < n; ++x) {  // branch-free, so that it vectorises
    const int on_bg = (d >= bg_lo[x]) & (d <= bg_hi[x]);
    const int nearer = (on_bg ^ 1) & (d >= near_lo[x]);
    const float v = c[x], mb = min_bg[x], mn = min_near[x];
    min_bg[x] = (on_bg & (v < mb)) ? v : mb;
    min_near[x] = (nearer & (v < mn)) ? v : mn;
    sum[x] += known[x] ? v : 0.f;
    count[x] += known[x];
  }
}

// The evidence with census windows of side `window` (input checked by the caller). Also built
// for CPUs with the popcnt instruction (chosen at run time): the Hamming distances are most of
// the work, and without it each is a library call.
__attribute__((target_clones("popcnt", "default")))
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
  // Per pixel, the searched disparities that are the background's (|d - bd| <= margin: one
  // interval [bg_lo, bg_hi], as the float difference grows with d) and from which on they are
  // nearer (d > bd, not the background's); none (and not known) for an unknown bd.
  const int d1 = p.max_disparity;
  std::vector<int> bg_lo(static_cast<std::size_t>(w) * h, kNone), bg_hi(bg_lo.size(), -kNone), near_lo(bg_lo.size(), kNone),
      known(bg_lo.size(), 0);
  for (int y = 0; y < h; ++y) {
    const float* bd = background_disparity.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float b = bd[x];
      if (!(b > 0) || !std::isfinite(b)) continue;
      auto on_bg = [&](int d) { return std::abs(d - b) <= p.disparity_margin; };
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      known[i] = 1;
      int lo = std::clamp(static_cast<int>(std::ceil(b - p.disparity_margin)), d0, d1 + 1);
      while (lo > d0 && on_bg(lo - 1)) --lo;
      while (lo <= d1 && !on_bg(lo)) ++lo;
      int n = d0;
      if (lo <= d1) {
        int hi = lo;
        while (hi < d1 && on_bg(hi + 1)) ++hi;
        bg_lo[i] = lo, bg_hi[i] = hi;
        n = hi + 1;
      }
      while (n <= d1 && !(n > b && !on_bg(n))) ++n;
      if (n <= d1) near_lo[i] = n;
    }
  }
  const int r = p.aggregation_radius;
  const double inv_area = 1.0 / ((2 * r + 1) * (2 * r + 1));
  // Per disparity: the census costs, their (2r+1)^2 box sums and (shiftable windows) the least
  // box sum over the boxes that contain the pixel, in integers (exact; the same values as
  // OpenCV's normalised boxFilter and erode on the float costs, replicated borders), scaled once.
  std::vector<std::uint16_t> cost(static_cast<std::size_t>(w) * h), col(cost.size()), box(cost.size()), row;
  cv::Mat1f agg(h, w);
  for (int d = d0; d <= p.max_disparity; ++d) {
    const std::uint16_t outside = static_cast<std::uint16_t>(bits);
    for (int y = 0; y < h; ++y) {
      const std::uint64_t* a = cr.ptr<std::uint64_t>(y);
      const std::uint64_t* b = co.ptr<std::uint64_t>(y);
      std::uint16_t* c = cost.data() + static_cast<std::size_t>(y) * w;
      // Pixels whose match leaves the image: [0, d) of the left view, [w - d, w) of the right.
      const int x0 = reference_is_left ? std::min(d, w) : 0, x1 = reference_is_left ? w : std::max(w - d, 0);
      const int shift = reference_is_left ? -d : d;
      std::fill(c, c + x0, outside);
      std::fill(c + x1, c + w, outside);
      for (int x = x0; x < x1; ++x) c[x] = static_cast<std::uint16_t>(__builtin_popcountll(a[x] ^ b[x + shift]));
    }
    if (r > 0) {
      boxFilter16(cost, w, h, r, false, &col, &row, &box);
      if (p.shiftable_windows) boxFilter16(box, w, h, r, true, &col, &row, &cost);  // cost now holds the minima
      const std::vector<std::uint16_t>& v = p.shiftable_windows ? cost : box;
      for (int y = 0; y < h; ++y) {
        const std::uint16_t* src = v.data() + static_cast<std::size_t>(y) * w;
        float* dst = agg.ptr<float>(y);
        for (int x = 0; x < w; ++x) dst[x] = static_cast<float>(src[x] * inv_area);
      }
    } else {
      for (int y = 0; y < h; ++y) {
        const std::uint16_t* src = cost.data() + static_cast<std::size_t>(y) * w;
        float* dst = agg.ptr<float>(y);
        for (int x = 0; x < w; ++x) dst[x] = static_cast<float>(src[x]);
      }
    }
    for (int y = 0; y < h; ++y) {
      const std::size_t o = static_cast<std::size_t>(y) * w;
      // Only where the match stays in the image (no evidence from one that leaves it).
      const int x0 = reference_is_left ? std::min(d, w) : 0, x1 = reference_is_left ? w : std::max(w - d, 0);
      accumulate(d, agg.ptr<float>(y) + x0, known.data() + o + x0, bg_lo.data() + o + x0, bg_hi.data() + o + x0, near_lo.data() + o + x0,
                 c_bg.ptr<float>(y) + x0, c_near.ptr<float>(y) + x0, c_sum.ptr<float>(y) + x0, c_count.ptr<int>(y) + x0,
                 x1 - x0);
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
