// Alpha-expansion stereo (BVZ 2001) with libmaxflow; see the header for the model.
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include <maxflow.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <vector>

namespace fiv {
namespace stereo {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr std::uint16_t kForbidden = std::numeric_limits<std::uint16_t>::max();

// Per channel: the image and the min / max of its half-pixel linear interpolants (BT sampling).
struct BTImage {
  int channels = 0;
  std::vector<cv::Mat1f> value, lo, hi;
};

BTImage makeBT(const cv::Mat& img) {
  BTImage bt;
  bt.channels = img.channels();
  std::vector<cv::Mat> planes;
  cv::split(img, planes);
  for (const cv::Mat& p8 : planes) {
    cv::Mat1f p;
    p8.convertTo(p, CV_32F);
    cv::Mat1f lo(p.size()), hi(p.size());
    for (int y = 0; y < p.rows; ++y) {
      const float* r = p.ptr<float>(y);
      float* l = lo.ptr<float>(y);
      float* h = hi.ptr<float>(y);
      for (int x = 0; x < p.cols; ++x) {
        const float minus = 0.5f * (r[x] + r[std::max(x - 1, 0)]);
        const float plus = 0.5f * (r[x] + r[std::min(x + 1, p.cols - 1)]);
        l[x] = std::min({minus, r[x], plus});
        h[x] = std::max({minus, r[x], plus});
      }
    }
    bt.value.push_back(p);
    bt.lo.push_back(lo);
    bt.hi.push_back(hi);
  }
  return bt;
}

cv::Mat census(const cv::Mat& img, int window) {
  cv::Mat grey;
  if (img.channels() == 3) {
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);  // channel order only changes the weights slightly
  } else {
    grey = img;
  }
  const int r = window / 2;
  cv::Mat out(grey.size(), CV_64FC1);  // bit pattern stored in 64 bits
  for (int y = 0; y < grey.rows; ++y) {
    auto* o = out.ptr<std::uint64_t>(y);
    for (int x = 0; x < grey.cols; ++x) {
      const std::uint8_t c = grey.at<std::uint8_t>(y, x);
      std::uint64_t bits = 0;
      for (int dy = -r; dy <= r; ++dy) {
        const int yy = std::clamp(y + dy, 0, grey.rows - 1);
        const std::uint8_t* row = grey.ptr<std::uint8_t>(yy);
        for (int dx = -r; dx <= r; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int xx = std::clamp(x + dx, 0, grey.cols - 1);
          bits = (bits << 1) | (row[xx] < c ? 1u : 0u);
        }
      }
      o[x] = bits;
    }
  }
  return out;
}

// Problem on the active pixels.
struct Problem {
  int width = 0, height = 0, labels = 0, dmin = 0;
  std::vector<cv::Point> pixels;        // active pixel coordinates
  cv::Mat1i index;                      // active index per pixel, -1 outside
  std::vector<std::uint16_t> cost;      // pixels.size() * labels, kForbidden = not allowed
  std::vector<int> right, down;         // neighbour active index or -1
  std::vector<int> w_right, w_down;     // smoothness weight per pair (cost units per label step)
  std::vector<long long> w_sum;         // sum of the pair weights around a pixel times truncation
  int trunc = 1;

  int V(int a, int b) const { return std::min(std::abs(a - b), trunc); }
  std::uint16_t D(int i, int l) const { return cost[static_cast<std::size_t>(i) * labels + l]; }

  long long energy(const std::vector<int>& lab) const {
    long long e = 0;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      e += D(static_cast<int>(i), lab[i]);
      if (right[i] >= 0) e += static_cast<long long>(w_right[i]) * V(lab[i], lab[right[i]]);
      if (down[i] >= 0) e += static_cast<long long>(w_down[i]) * V(lab[i], lab[down[i]]);
    }
    return e;
  }
};

using Graph = maxflow::Graph<int, int, int>;

// The 4-neighbours of active pixel i with their pair weights (-1 = none).
inline void neighbours(const Problem& pb, int i, int nb[4], int w[4]) {
  const cv::Point p = pb.pixels[i];
  nb[0] = pb.right[i];
  w[0] = pb.w_right[i];
  nb[1] = pb.down[i];
  w[1] = pb.w_down[i];
  nb[2] = p.x > 0 ? pb.index(p.y, p.x - 1) : -1;
  w[2] = nb[2] >= 0 ? pb.w_right[nb[2]] : 0;
  nb[3] = p.y > 0 ? pb.index(p.y - 1, p.x) : -1;
  w[3] = nb[3] >= 0 ? pb.w_down[nb[3]] : 0;
}

// One expansion move on label a over the pixels that allow it (candidates); returns true when
// the labelling changed (energy went down). The energy change is computed locally.
bool expand(const Problem& pb, int a, const std::vector<int>& candidates, std::vector<int>* lab,
            std::vector<int>* node_of, long long* energy) {
  std::vector<int>& node = *node_of;  // all -1 on entry and on exit
  std::vector<int> members;
  members.reserve(candidates.size());
  for (int i : candidates) {
    const int fp = (*lab)[i];
    if (fp == a) continue;
    // Dominance pruning (exact): switching can save at most w_sum in smoothness.
    if (static_cast<long long>(pb.D(i, a)) - pb.D(i, fp) >= pb.w_sum[i]) continue;
    node[i] = static_cast<int>(members.size());
    members.push_back(i);
  }
  const int nodes = static_cast<int>(members.size());
  if (nodes == 0) return false;
  Graph g(nodes, 2 * nodes);
  g.add_node(nodes);
  std::vector<long long> e0(nodes, 0), e1(nodes, 0);  // unary cost of x = 0 (keep) / 1 (take a)
  int nb[4], w[4];
  for (int k = 0; k < nodes; ++k) {
    const int p = members[k];
    const int fp = (*lab)[p];
    e0[k] += pb.D(p, fp);
    e1[k] += pb.D(p, a);
    neighbours(pb, p, nb, w);
    for (int d = 0; d < 4; ++d) {
      const int q = nb[d];
      if (q < 0) continue;
      const int fq = (*lab)[q];
      const int nq = node[q];
      if (nq < 0) {  // q keeps fq (fq may be a)
        e0[k] += static_cast<long long>(w[d]) * pb.V(fp, fq);
        e1[k] += static_cast<long long>(w[d]) * pb.V(a, fq);
        continue;
      }
      if (nq < k) continue;  // pair already added from q's side
      // Kolmogorov-Zabih: E00 = A, E01 = B, E10 = C, E11 = 0, decomposed exactly as
      // A + (C - A) x_p - C x_q + (B + C - A) (1 - x_p) x_q (+ the constant C).
      const int A = w[d] * pb.V(fp, fq), B = w[d] * pb.V(fp, a), C = w[d] * pb.V(a, fq);
      e0[k] += A;
      e1[k] += C;
      e0[nq] += C;
      const int cap = B + C - A;  // >= 0 for a metric
      if (cap > 0) g.add_edge(k, nq, cap, 0);
    }
  }
  for (int k = 0; k < nodes; ++k) {
    const long long m = std::min(e0[k], e1[k]);
    // cap_source is paid when the node ends in SINK (x = 1), cap_sink when in SOURCE (x = 0).
    g.add_tweights(k, static_cast<int>(e1[k] - m), static_cast<int>(e0[k] - m));
  }
  g.maxflow();
  std::vector<int> changed;
  for (int k = 0; k < nodes; ++k)
    if (g.what_segment(k) == Graph::SINK) changed.push_back(members[k]);
  // Energy change of the move, over the changed pixels and their edges (each edge once).
  long long delta = 0;
  for (int p : changed) node[p] = -2;  // marks "changed"
  for (int p : changed) {
    const int fp = (*lab)[p];
    delta += static_cast<long long>(pb.D(p, a)) - pb.D(p, fp);
    neighbours(pb, p, nb, w);
    for (int d = 0; d < 4; ++d) {
      const int q = nb[d];
      if (q < 0) continue;
      const bool q_changed = node[q] == -2;
      if (q_changed && q < p) continue;
      const int fq = (*lab)[q];
      const int fq_new = q_changed ? a : fq;
      delta += static_cast<long long>(w[d]) * (pb.V(a, fq_new) - pb.V(fp, fq));
    }
  }
  for (int i : members) node[i] = -1;
  if (changed.empty() || delta >= 0) return false;
  for (int p : changed) (*lab)[p] = a;
  *energy += delta;
  return true;
}

}  // namespace

DataTerm dataTermFromString(const std::string& name, bool* ok) {
  if (ok) *ok = true;
  if (name == "bt") return DataTerm::kBirchfieldTomasi;
  if (name == "census") return DataTerm::kCensus;
  if (name == "bt_census") return DataTerm::kBTCensus;
  if (ok) *ok = false;
  return DataTerm::kBTCensus;
}

std::string toString(DataTerm term) {
  switch (term) {
    case DataTerm::kBirchfieldTomasi: return "bt";
    case DataTerm::kCensus: return "census";
    case DataTerm::kBTCensus: return "bt_census";
  }
  return "?";
}

std::string GraphCutStereoParams::validate() const {
  std::ostringstream s;
  if (max_disparity < min_disparity) s << "max_disparity < min_disparity";
  else if (max_disparity - min_disparity > 1024) s << "more than 1025 disparity labels";
  else if (data_truncation <= 0 || data_truncation > 10000) s << "data_truncation must be in (0, 10000]";
  else if (census_window < 3 || census_window > 7 || census_window % 2 == 0) s << "census_window must be 3, 5 or 7";
  else if (census_weight < 0) s << "census_weight must be >= 0";
  else if (smoothness_lambda < 0 || smoothness_lambda > 10000) s << "smoothness_lambda must be in [0, 10000]";
  else if (smoothness_truncation < 1) s << "smoothness_truncation must be >= 1";
  else if (contrast_factor < 1) s << "contrast_factor must be >= 1";
  else if (contrast_threshold < 0) s << "contrast_threshold must be >= 0";
  else if (max_cycles < 0) s << "max_cycles must be >= 0";
  else if (coarse_radius < 0) s << "coarse_radius must be >= 0";
  else if (coarse_min_labels < 2) s << "coarse_min_labels must be >= 2";
  else if (filter_iterations < 0) s << "filter_iterations must be >= 0";
  else if (!(filter_max_diff > 0)) s << "filter_max_diff must be > 0";
  return s.str();
}

void discontinuityPreservingFilter(cv::Mat1f* disparity, int iterations, double max_diff) {
  cv::Mat1f& d = *disparity;
  static const float kW[3][3] = {{1, 2, 1}, {2, 4, 2}, {1, 2, 1}};
  cv::Mat1f next = d.clone();
  for (int it = 0; it < iterations; ++it) {
    for (int y = 0; y < d.rows; ++y) {
      for (int x = 0; x < d.cols; ++x) {
        const float c = d(y, x);
        if (!std::isfinite(c)) continue;
        float sw = 0, s = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= d.rows) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx;
            if (xx < 0 || xx >= d.cols) continue;
            const float q = d(yy, xx);
            if (!std::isfinite(q) || std::abs(q - c) >= max_diff) continue;
            sw += kW[dy + 1][dx + 1];
            s += kW[dy + 1][dx + 1] * q;
          }
        }
        next(y, x) = s / sw;
      }
    }
    next.copyTo(d);
  }
}

namespace {

StereoResult solve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                   const cv::Mat& min_disparity_map, int depth);

// Half-resolution solve; fills per-pixel label bounds lo/hi (absolute disparities) and an
// initial disparity (NaN = none) at full resolution.
bool coarseSolve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                 const cv::Mat& min_disparity_map, int depth, cv::Mat1i* lo, cv::Mat1i* hi, cv::Mat1i* init) {
  cv::Mat l2, r2;
  cv::pyrDown(left, l2);
  cv::pyrDown(right, r2);
  cv::Mat m2;
  if (!mask.empty()) {
    m2 = cv::Mat1b(l2.size(), 0);
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<std::uint8_t>(y, x) && y / 2 < m2.rows && x / 2 < m2.cols) m2.at<std::uint8_t>(y / 2, x / 2) = 255;
  }
  cv::Mat1f mm2;
  if (!min_disparity_map.empty()) {
    mm2 = cv::Mat1f(l2.size(), std::numeric_limits<float>::quiet_NaN());
    for (int y = 0; y < min_disparity_map.rows; ++y)
      for (int x = 0; x < min_disparity_map.cols; ++x) {
        const float v = min_disparity_map.at<float>(y, x);
        if (!std::isfinite(v) || y / 2 >= mm2.rows || x / 2 >= mm2.cols) continue;
        float& c = mm2(y / 2, x / 2);
        c = std::isfinite(c) ? std::min(c, v / 2) : v / 2;
      }
  }
  GraphCutStereoParams p2 = params;
  p2.min_disparity = static_cast<int>(std::floor(params.min_disparity / 2.0));
  p2.max_disparity = static_cast<int>(std::ceil(params.max_disparity / 2.0));
  p2.subpixel = false;
  p2.filter_iterations = 0;
  const StereoResult r2res = solve(l2, r2, m2, p2, mm2, depth + 1);
  if (!r2res.ok) return false;
  const cv::Mat1f& c = r2res.raw_disparity;
  *lo = cv::Mat1i(left.size(), params.min_disparity);
  *hi = cv::Mat1i(left.size(), params.max_disparity);
  *init = cv::Mat1i(left.size(), std::numeric_limits<int>::min());
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      const int cx = std::min(x / 2, c.cols - 1), cy = std::min(y / 2, c.rows - 1);
      float mn = std::numeric_limits<float>::infinity(), mx = -mn;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = cx + dx, yy = cy + dy;
          if (xx < 0 || yy < 0 || xx >= c.cols || yy >= c.rows) continue;
          const float v = c(yy, xx);
          if (!std::isfinite(v)) continue;
          mn = std::min(mn, v);
          mx = std::max(mx, v);
        }
      if (mn > mx) continue;  // no coarse label nearby: full range
      (*lo)(y, x) = std::max(params.min_disparity, static_cast<int>(2 * mn) - params.coarse_radius);
      (*hi)(y, x) = std::min(params.max_disparity, static_cast<int>(2 * mx) + params.coarse_radius);
      if (std::isfinite(c(cy, cx))) (*init)(y, x) = static_cast<int>(2 * c(cy, cx));
    }
  }
  return true;
}

// Sub-pixel offset in [-0.5, 0.5] by a parabola through the 5x5 colour SAD at d-1, d, d+1
// (over neighbours on the same surface: label within 1). BT/census costs are by design
// insensitive to half-pixel shifts, so the fit uses plain interpolation-free SAD instead.
float subpixelOffset(const cv::Mat& left, const cv::Mat& right, const cv::Mat1i& index, const std::vector<int>& lab,
                     int dmin, cv::Point p, int l) {
  const int d = dmin + l;
  const int ch = left.channels();
  double c[3] = {0, 0, 0};
  int used = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const int xx = p.x + dx, yy = p.y + dy;
      if (xx < 0 || yy < 0 || xx >= left.cols || yy >= left.rows) continue;
      const int j = index(yy, xx);
      if (j < 0 || std::abs(lab[j] - l) > 1) continue;
      if (xx - d - 1 < 0 || xx - d + 1 >= left.cols) continue;
      const std::uint8_t* pl = left.ptr<std::uint8_t>(yy) + xx * ch;
      for (int k = 0; k < 3; ++k) {
        const std::uint8_t* pr = right.ptr<std::uint8_t>(yy) + (xx - d + 1 - k) * ch;  // k = 0: d-1
        int s = 0;
        for (int q = 0; q < ch; ++q) s += std::abs(pl[q] - pr[q]);
        c[k] += s;
      }
      ++used;
    }
  }
  if (used < 5) return 0.f;
  const double den = c[0] - 2 * c[1] + c[2];
  if (den <= 0) return 0.f;
  return static_cast<float>(std::clamp((c[0] - c[2]) / (2 * den), -0.5, 0.5));
}

StereoResult solve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                   const cv::Mat& min_disparity_map, int depth) {
  StereoResult res;
  const std::string perr = params.validate();
  if (!perr.empty()) {
    res.error = "invalid parameters: " + perr;
    return res;
  }
  if (left.empty() || right.empty()) {
    res.error = "empty image";
    return res;
  }
  if (left.size() != right.size()) {
    res.error = "left and right images differ in size";
    return res;
  }
  if (left.type() != right.type() || (left.type() != CV_8UC3 && left.type() != CV_8UC1)) {
    res.error = "images must both be CV_8UC3 or both CV_8UC1";
    return res;
  }
  if (!mask.empty() && (mask.size() != left.size() || mask.type() != CV_8UC1)) {
    res.error = "mask must be CV_8UC1 of the image size";
    return res;
  }
  if (!min_disparity_map.empty() && (min_disparity_map.size() != left.size() || min_disparity_map.type() != CV_32FC1)) {
    res.error = "min_disparity_map must be CV_32FC1 of the image size";
    return res;
  }
  const auto t0 = Clock::now();
  cv::Mat1i lo, hi, init;
  const int nlabels = params.max_disparity - params.min_disparity + 1;
  if (params.coarse_to_fine && nlabels >= params.coarse_min_labels && depth < 4 && left.cols >= 64 && left.rows >= 64 &&
      (mask.empty() || cv::countNonZero(mask) > 0)) {
    if (!coarseSolve(left, right, mask, params, min_disparity_map, depth, &lo, &hi, &init)) {
      lo.release();
      hi.release();
      init.release();
    }
  }
  const double seconds_coarse = since(t0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  res.disparity = cv::Mat1f(left.size(), nan);
  res.raw_disparity = cv::Mat1f(left.size(), nan);
  res.wta_disparity = cv::Mat1f(left.size(), nan);
  res.ok = true;

  Problem pb;
  pb.width = left.cols;
  pb.height = left.rows;
  pb.dmin = params.min_disparity;
  pb.labels = params.max_disparity - params.min_disparity + 1;
  pb.trunc = params.smoothness_truncation;
  pb.index = cv::Mat1i(left.size(), -1);
  for (int y = 0; y < left.rows; ++y) {
    for (int x = 0; x < left.cols; ++x) {
      if (mask.empty() || mask.at<std::uint8_t>(y, x)) {
        pb.index(y, x) = static_cast<int>(pb.pixels.size());
        pb.pixels.emplace_back(x, y);
      }
    }
  }
  const int n = static_cast<int>(pb.pixels.size());
  res.active_pixels = n;
  if (n == 0) return res;

  // Data cost volume.
  const bool use_bt = params.data_term != DataTerm::kCensus;
  const bool use_census = params.data_term != DataTerm::kBirchfieldTomasi;
  BTImage bl, br;
  if (use_bt) {
    bl = makeBT(left);
    br = makeBT(right);
  }
  cv::Mat cl, cr;
  if (use_census) {
    cl = census(left, params.census_window);
    cr = census(right, params.census_window);
  }
  const int L = pb.labels;
  pb.cost.assign(static_cast<std::size_t>(n) * L, 0);
  const int trunc = params.data_truncation;
  const int ch = left.channels();
  for (int i = 0; i < n; ++i) {
    const int x = pb.pixels[i].x, y = pb.pixels[i].y;
    float lower = -std::numeric_limits<float>::infinity();
    if (!min_disparity_map.empty()) {
      const float m = min_disparity_map.at<float>(y, x);
      if (std::isfinite(m)) lower = m;
    }
    for (int l = 0; l < L; ++l) {
      const int d = params.min_disparity + l;
      std::uint16_t& c = pb.cost[static_cast<std::size_t>(i) * L + l];
      if (d < lower || (!lo.empty() && (d < lo(y, x) || d > hi(y, x)))) {
        c = kForbidden;
        continue;
      }
      const int xr = x - d;
      if (xr < 0 || xr >= left.cols) {
        c = static_cast<std::uint16_t>(trunc);  // no correspondence in view: constant cost
        continue;
      }
      float cost = 0;
      if (use_bt) {
        float s = 0;
        for (int k = 0; k < ch; ++k) {
          const float il = bl.value[k](y, x), ir = br.value[k](y, xr);
          const float dlr = std::max({0.f, il - br.hi[k](y, xr), br.lo[k](y, xr) - il});
          const float drl = std::max({0.f, ir - bl.hi[k](y, x), bl.lo[k](y, x) - ir});
          s += std::min(dlr, drl);
        }
        cost += s / ch;
      }
      if (use_census) {
        const std::uint64_t a = cl.ptr<std::uint64_t>(y)[x], b = cr.ptr<std::uint64_t>(y)[xr];
        cost += static_cast<float>(params.census_weight * __builtin_popcountll(a ^ b));
      }
      c = static_cast<std::uint16_t>(std::min<float>(std::lround(cost), trunc));
    }
  }

  // Neighbourhood and contrast weights.
  pb.right.assign(n, -1);
  pb.down.assign(n, -1);
  pb.w_right.assign(n, 0);
  pb.w_down.assign(n, 0);
  pb.w_sum.assign(n, 0);
  auto weight = [&](cv::Point p, cv::Point q) {
    int diff = 0;
    for (int k = 0; k < ch; ++k) {
      const int a = ch == 3 ? left.at<cv::Vec3b>(p)[k] : left.at<std::uint8_t>(p);
      const int b = ch == 3 ? left.at<cv::Vec3b>(q)[k] : left.at<std::uint8_t>(q);
      diff = std::max(diff, std::abs(a - b));
    }
    return params.smoothness_lambda * (diff < params.contrast_threshold ? params.contrast_factor : 1);
  };
  for (int i = 0; i < n; ++i) {
    const cv::Point p = pb.pixels[i];
    if (p.x + 1 < pb.width && pb.index(p.y, p.x + 1) >= 0) {
      const int j = pb.index(p.y, p.x + 1);
      pb.right[i] = j;
      pb.w_right[i] = weight(p, cv::Point(p.x + 1, p.y));
      pb.w_sum[i] += static_cast<long long>(pb.w_right[i]) * pb.trunc;
      pb.w_sum[j] += static_cast<long long>(pb.w_right[i]) * pb.trunc;
    }
    if (p.y + 1 < pb.height && pb.index(p.y + 1, p.x) >= 0) {
      const int j = pb.index(p.y + 1, p.x);
      pb.down[i] = j;
      pb.w_down[i] = weight(p, cv::Point(p.x, p.y + 1));
      pb.w_sum[i] += static_cast<long long>(pb.w_down[i]) * pb.trunc;
      pb.w_sum[j] += static_cast<long long>(pb.w_down[i]) * pb.trunc;
    }
  }
  res.seconds_cost = since(t0) - seconds_coarse;

  // Winner-take-all initialisation (over allowed labels), replaced by the coarse solution
  // where there is one.
  const auto t1 = Clock::now();
  std::vector<int> lab(n, 0);
  for (int i = 0; i < n; ++i) {
    int best = -1;
    int bc = std::numeric_limits<int>::max();
    for (int l = 0; l < L; ++l) {
      const int c = pb.D(i, l);
      if (pb.D(i, l) != kForbidden && c < bc) {
        bc = c;
        best = l;
      }
    }
    if (best < 0) {  // every label forbidden: the lower bound exceeds max_disparity; take the largest
      best = L - 1;
      for (int l = 0; l < L; ++l) pb.cost[static_cast<std::size_t>(i) * L + l] = static_cast<std::uint16_t>(trunc);
    }
    lab[i] = best;
    res.wta_disparity(pb.pixels[i]) = static_cast<float>(params.min_disparity + best);
    if (!init.empty()) {
      const int l0 = init(pb.pixels[i]) - params.min_disparity;
      if (l0 >= 0 && l0 < L && pb.D(i, l0) != kForbidden) lab[i] = l0;
    }
  }
  long long energy = pb.energy(lab);
  res.energy_initial = energy;
  std::vector<int> node(n, -1);
  std::vector<std::vector<int>> candidates(L);  // pixels that allow each label
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < L; ++l)
      if (pb.D(i, l) != kForbidden) candidates[l].push_back(i);
  for (int cycle = 0; cycle < params.max_cycles; ++cycle) {
    bool changed = false;
    for (int a = 0; a < L; ++a) changed |= expand(pb, a, candidates[a], &lab, &node, &energy);
    res.cycles = cycle + 1;
    if (!changed) break;
  }
  res.energy_final = pb.energy(lab);
  if (std::getenv("FIV_STEREO_CHECK_ENERGY") && res.energy_final != energy) std::fprintf(stderr, "energy mismatch %lld %lld\n", res.energy_final, energy);
  res.seconds_expansion = since(t1) + seconds_coarse;

  // Sub-pixel refinement and the filter.
  const auto t2 = Clock::now();
  for (int i = 0; i < n; ++i) {
    const cv::Point p = pb.pixels[i];
    const int l = lab[i];
    res.raw_disparity(p) = static_cast<float>(params.min_disparity + l);
    const float offset = params.subpixel ? subpixelOffset(left, right, pb.index, lab, params.min_disparity, p, l) : 0.f;
    res.disparity(p) = static_cast<float>(params.min_disparity + l) + offset;
  }
  if (params.filter_iterations > 0) {
    discontinuityPreservingFilter(&res.disparity, params.filter_iterations, params.filter_max_diff);
  }
  res.seconds_refine = since(t2);
  return res;
}

}  // namespace

StereoResult computeDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                              const GraphCutStereoParams& params, const cv::Mat& min_disparity_map) {
  return solve(left, right, mask, params, min_disparity_map, 0);
}

}  // namespace stereo
}  // namespace fiv
