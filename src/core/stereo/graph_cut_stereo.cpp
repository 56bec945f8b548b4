// Alpha-expansion stereo (BVZ 2001) with libmaxflow; see the header for the model.
#include "fluid_in_video/stereo/graph_cut_stereo.h"

#include "fluid_in_video/stereo/grid_maxflow.h"

#include <maxflow.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <bitset>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

namespace fiv {
namespace stereo {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double threadCpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

constexpr std::uint16_t kForbidden = std::numeric_limits<std::uint16_t>::max();

// Set bits of a census difference. Without a popcnt instruction in the target (Debian's x86-64
// baseline) __builtin_popcountll is a call into libgcc's table loop; the bit-parallel sum is
// inline and branch-free (the call's share of the instructions: docs/stereo.md).
inline int bitCount(std::uint64_t x) {
#if defined(__POPCNT__) || !defined(__GNUC__)
  return static_cast<int>(std::bitset<64>(x).count());
#else
  x -= (x >> 1) & 0x5555555555555555ull;
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((x * 0x0101010101010101ull) >> 56);
#endif
}

// The rows a level reads: per row the first and last column of an active pixel (first > last:
// none). The per-pixel images below are made only on those rows (a foreground mask is on a part
// of them); the other rows keep stale values that nothing reads.
struct RowSpans {
  std::vector<int> first, last;
  bool used(int y) const { return first[y] <= last[y]; }
  // The columns row y needs in the view matched at disparities [d0, d1] (x - d of its pixels),
  // clamped to the image: [*a, *b], empty when *a > *b.
  void columns(int y, int d0, int d1, int cols, int* a, int* b) const {
    *a = std::max(0, first[y] - d1);
    *b = std::min(cols - 1, last[y] - d0);
  }
};

// Twice the image and twice the min / max of its half-pixel linear interpolants (BT
// sampling), interleaved like the image: integers, exact (the interpolants are multiples of 0.5).
struct BTImage {
  int channels = 0, cols = 0;
  std::vector<std::int16_t> value, lo, hi;  // index (y * cols + x) * channels + k
};

// Only on the columns the rows' pixels read at disparities [d0, d1] (0, 0: the reference view).
void makeBT(const cv::Mat& img, const RowSpans& rows, int d0, int d1, BTImage* bt_out) {
  BTImage& bt = *bt_out;
  const int ch = img.channels();
  bt.channels = ch;
  bt.cols = img.cols;
  const std::size_t total = img.total() * ch;
  bt.value.resize(total);
  bt.lo.resize(total);
  bt.hi.resize(total);
  for (int y = 0; y < img.rows; ++y) {
    if (!rows.used(y)) continue;
    int xa = 0, xb = 0;
    rows.columns(y, d0, d1, img.cols, &xa, &xb);
    const std::uint8_t* r = img.ptr<std::uint8_t>(y);
    const std::size_t row = static_cast<std::size_t>(y) * img.cols * ch;
    for (int x = xa; x <= xb; ++x) {
      const int xm = std::max(x - 1, 0), xp = std::min(x + 1, img.cols - 1);
      for (int k = 0; k < ch; ++k) {
        const int c = 2 * r[x * ch + k];
        const int minus = r[x * ch + k] + r[xm * ch + k], plus = r[x * ch + k] + r[xp * ch + k];
        const std::size_t o = row + static_cast<std::size_t>(x) * ch + k;
        bt.value[o] = static_cast<std::int16_t>(c);
        bt.lo[o] = static_cast<std::int16_t>(std::min({minus, c, plus}));
        bt.hi[o] = static_cast<std::int16_t>(std::max({minus, c, plus}));
      }
    }
  }
}

// Only on the columns the rows' pixels read at disparities [d0, d1], as makeBT.
void census(const cv::Mat& img, int window, const RowSpans& rows, int d0, int d1, cv::Mat* out_mat, cv::Mat* padded_buf) {
  cv::Mat grey;
  if (img.channels() == 3) {
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);  // channel order only changes the weights slightly
  } else {
    grey = img;
  }
  const int r = window / 2;
  cv::Mat& padded = *padded_buf;  // replicated border = the clamped coordinates
  cv::copyMakeBorder(grey, padded, r, r, r, r, cv::BORDER_REPLICATE);
  cv::Mat& out = *out_mat;
  out.create(grey.size(), CV_64FC1);  // bit pattern stored in 64 bits
  out.setTo(cv::Scalar(0));
  // One window offset at a time over a whole row, so that the compiler vectorises the inner
  // loop. Bit order: the first offset ends in the highest bit.
  for (int y = 0; y < grey.rows; ++y) {
    if (!rows.used(y)) continue;
    int xa = 0, xb = 0;
    rows.columns(y, d0, d1, grey.cols, &xa, &xb);
    auto* o = out.ptr<std::uint64_t>(y);
    const std::uint8_t* centre = padded.ptr<std::uint8_t>(y + r) + r;
    for (int dy = 0; dy < window; ++dy) {
      const std::uint8_t* row = padded.ptr<std::uint8_t>(y + dy);
      for (int dx = 0; dx < window; ++dx) {
        if (dx == r && dy == r) continue;
        const std::uint8_t* q = row + dx;
        for (int x = xa; x <= xb; ++x) o[x] = (o[x] << 1) | static_cast<std::uint64_t>(q[x] < centre[x]);
      }
    }
  }
}

// OpenCV SGBM's prefilter: the horizontal Sobel of the grey image clipped to [-cap, cap],
// shifted to [0, 2 cap] (CV_8UC1).
void gradientPrefilter(const cv::Mat& img, int cap, const RowSpans& rows, cv::Mat* out, cv::Mat* sobel) {
  cv::Mat grey;
  if (img.channels() == 3) cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  else grey = img;
  cv::Sobel(grey, *sobel, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REFLECT_101);
  out->create(grey.size(), CV_8UC1);
  for (int y = 0; y < grey.rows; ++y) {
    if (!rows.used(y)) continue;
    const std::int16_t* s = sobel->ptr<std::int16_t>(y);
    std::uint8_t* o = out->ptr<std::uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x) o[x] = static_cast<std::uint8_t>(std::clamp<int>(s[x], -cap, cap) + cap);
  }
}

// f(begin, end) over [0, n): in one call when threads <= 1, else on OpenCV's pool in `threads`
// ranges (per-pixel loops whose iterations write only their own pixel's entries).
template <class F>
void forRanges(int n, int threads, F f) {
  if (threads <= 1) {
    f(0, n);
    return;
  }
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& r) { f(r.start, r.end); }, threads);
}

// Images recycled between calls, per thread. A fresh 0.7 MB image pays its page faults again on
// every call (glibc gives the freed memory back to the system; its cost on teddy is in
// docs/stereo.md). An image is handed out again only once
// nobody but the pool holds it (reference count 1), so a result the caller keeps is never
// overwritten. Its contents are not initialised.
cv::Mat1f recycledImage(int rows, int cols) {
  constexpr std::size_t kPoolSize = 16;
  thread_local std::vector<cv::Mat1f> pool;
  cv::Mat1f* spare = nullptr;  // a free image of another size, to be replaced when the pool is full
  for (cv::Mat1f& m : pool) {
    if (m.u == nullptr || CV_XADD(&m.u->refcount, 0) != 1) continue;
    if (m.rows == rows && m.cols == cols) return m;
    spare = &m;
  }
  if (pool.size() < kPoolSize) {
    pool.emplace_back(rows, cols);
    return pool.back();
  }
  if (spare) {
    spare->create(rows, cols);  // the pool held its only reference: reallocated in place
    return *spare;
  }
  return cv::Mat1f(rows, cols);
}

// Problem on the active pixels. Each pixel allows a contiguous label range [first, first +
// count) (the coarse-to-fine window, the lower bound); data costs are stored for that range
// only (a dense volume of every label cost several SGBM runs, docs/stereo.md, while a
// pixel allows 3-6 labels after the coarse level).
struct Problem {
  int width = 0, height = 0, labels = 0, dmin = 0;
  std::vector<cv::Point> pixels;        // active pixel coordinates (row by row)
  cv::Mat1i index;                      // active index per pixel, -1 outside
  RowSpans rows;                        // their columns per row
  std::vector<int> first, count;        // allowed label range per pixel
  std::vector<std::size_t> offset;      // start of the pixel's costs in `cost`
  std::vector<std::uint16_t> cost;      // costs of the allowed labels
  std::vector<int> nb;                  // 4 neighbours per pixel (right, down, left, up), -1 = none
  std::vector<int> w;                   // their pair weights (cost units per label step)
  std::vector<long long> w_sum;         // sum of the pair weights around a pixel times truncation
  int trunc = 1;
  int max_cost = 0;                     // largest data cost of an allowed label (the data truncation)

  int V(int a, int b) const { return std::min(std::abs(a - b), trunc); }
  std::uint16_t D(int i, int l) const {
    const unsigned k = static_cast<unsigned>(l - first[i]);
    return k < static_cast<unsigned>(count[i]) ? cost[offset[i] + k] : kForbidden;
  }

  long long energy(const std::vector<int>& lab) const {
    long long e = 0;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      e += D(static_cast<int>(i), lab[i]);
      for (int d = 0; d < 2; ++d) {
        const int q = nb[4 * i + d];
        if (q >= 0) e += static_cast<long long>(w[4 * i + d]) * V(lab[i], lab[q]);
      }
    }
    return e;
  }
};

using Graph = maxflow::Graph<int, int, int>;

// Memory kept across the moves of one level: one graph reserved for every active pixel
// (reset, not reallocated, per move), the per-move scratch vectors and the bookkeeping that
// lets a move skip what cannot change (see expand()).
struct Workspace {
  Workspace(int n, int labels, int reserve, bool use_grid)
      : graph(use_grid ? 16 : std::max(reserve, 16), use_grid ? 16 : std::max(2 * reserve, 16)) {
    reinit(n, labels, use_grid);
  }
  // For the next solve of the same level (the kept vectors keep their memory).
  void reinit(int n, int labels, bool use_grid) {
    grid_maxflow = use_grid;
    node.assign(n, -1);
    visited.assign(n, 0);
    last_move.assign(labels, -1);
    dist.assign(n, 0);
    graph_nodes = 0;
    timed = false;
    seconds_maxflow = 0;
  }
  Graph graph;                         // libmaxflow (grid_maxflow = false)
  bool grid_maxflow = true;
  GridMaxflow grid;                    // our grid-specialised BK (grid_maxflow = true)
  std::vector<int> node;               // graph node per pixel, -1 = not in the move (all -1 between moves)
  std::vector<char> visited;           // component search marks (all 0 between moves)
  std::vector<int> members, kept, changed;
  std::vector<long long> e0, e1;
  std::vector<int> last_move;          // per label: stamp of its last expansion move here, -1 = none yet
  std::vector<int> dist;               // search steps from a changed pixel
  long long graph_nodes = 0;           // statistics: nodes of all the moves' graphs
  bool timed = false;                  // statistics: time the max-flow calls (GraphCutTrace)
  double seconds_maxflow = 0;          // their thread CPU time
};

// Buffers of one pyramid level, kept per thread between calls (thread_local below): first
// touches of freshly allocated memory (page faults, memset) were a large share of the CPU.
// Memory kept: ~100 bytes per pixel of each level.
struct LevelBuffers {
  Problem pb;
  BTImage bt_left, bt_right;
  cv::Mat census_left, census_right, padded;
  cv::Mat grad_left, grad_right, sobel;  // sub-pixel prefilter
  cv::Mat l2, r2, m2;
  cv::Mat1f mm2;
  cv::Mat1i lo, hi, init;
  std::vector<int> lab, cand_start, cand, row_first, last_change, lab_image;
  std::vector<std::int16_t> ad_image;
  std::vector<std::uint8_t> prune_drop;
  std::vector<float> offsets;
  std::vector<std::unique_ptr<Workspace>> ws;  // [0]: threads = 1; else one per strip, then the seam bands'
};

LevelBuffers& levelBuffers(int depth) {
  thread_local std::vector<std::unique_ptr<LevelBuffers>> levels;
  while (static_cast<int>(levels.size()) <= depth) levels.emplace_back(new LevelBuffers);
  return *levels[depth];
}

// One expansion move on label a over the pixels that allow it (candidates); returns true when
// the labelling changed (energy went down). The energy change is computed locally.
//
// Revisits: the move's graph falls into connected components (edges only join member pixels;
// a non-member neighbour is a constant). If no pixel of a component, nor a neighbour of one,
// changed label since the last move on the same label, that move already found "keep" optimal
// for the component under the same conditional energy. With radius < 0 such components are
// left out (exact). With radius >= 0 a move after the first only takes the members within
// `radius` steps of a pixel that changed (or whose neighbour changed) since: still a true
// expansion move, so the energy still only goes down, but not the optimal one over all pixels:
// the later cycles lower the energy little, and exact skipping saves little because a change
// anywhere makes the whole component dirty (docs/stereo.md).
using CandidateRanges = std::vector<std::pair<const int*, const int*>>;

bool expand(const Problem& pb, int a, const CandidateRanges& ranges, int radius, int stamp, std::vector<int>* lab,
            std::vector<int>* last_change_of, Workspace* ws, long long* energy) {
  std::vector<int>& node = ws->node;
  std::vector<int>& last_change = *last_change_of;  // per pixel: stamp of its last label change
  const int since = ws->last_move[a];
  ws->last_move[a] = stamp;
  std::vector<int>& members = ws->members;
  members.clear();
  for (const auto& range : ranges)
  for (const int* c = range.first; c != range.second; ++c) {
    const int i = *c;
    const int fp = (*lab)[i];
    if (fp == a) continue;
    // Dominance pruning (exact): switching can save at most w_sum in smoothness, and the data
    // costs differ by at most the data truncation (teddy's defaults: never for a pixel with all
    // four neighbours, so the two cost look-ups are skipped there).
    if (pb.w_sum[i] <= pb.max_cost && static_cast<long long>(pb.D(i, a)) - pb.D(i, fp) >= pb.w_sum[i]) continue;
    node[i] = 0;
    members.push_back(i);
  }
  std::vector<int>& kept = ws->kept;
  kept.clear();
  if (since < 0) {
    kept.swap(members);
  } else {
    auto dirty = [&](int i) {
      if (last_change[i] > since) return true;
      for (int d = 0; d < 4; ++d) {
        const int q = pb.nb[4 * i + d];
        if (q >= 0 && last_change[q] > since) return true;
      }
      return false;
    };
    // Breadth-first search over the members from the dirty ones, up to `radius` steps (the
    // whole component when radius < 0); kept doubles as the queue, ws->dist holds the steps.
    for (int s : members)
      if (dirty(s)) {
        ws->visited[s] = 1;
        ws->dist[s] = 0;
        kept.push_back(s);
      }
    std::size_t head = 0;
    while (head < kept.size()) {
      const int i = kept[head++];
      if (radius >= 0 && ws->dist[i] >= radius) continue;
      for (int d = 0; d < 4; ++d) {
        const int q = pb.nb[4 * i + d];
        if (q >= 0 && node[q] == 0 && !ws->visited[q]) {
          ws->visited[q] = 1;
          ws->dist[q] = ws->dist[i] + 1;
          kept.push_back(q);
        }
      }
    }
    for (int i : members) {
      node[i] = -1;
      ws->visited[i] = 0;
    }
  }
  const int nodes = static_cast<int>(kept.size());
  for (int k = 0; k < nodes; ++k) node[kept[k]] = k;
  ws->graph_nodes += nodes;
  if (nodes == 0) return false;
  Graph& g = ws->graph;
  GridMaxflow& gg = ws->grid;
  const bool use_grid = ws->grid_maxflow;
  if (use_grid) {
    gg.reset(nodes);
  } else {
    g.reset();
    g.add_node(nodes);
  }
  std::vector<long long>& e0 = ws->e0;  // unary cost of x = 0 (keep) / 1 (take a)
  std::vector<long long>& e1 = ws->e1;
  e0.assign(nodes, 0);
  e1.assign(nodes, 0);
  for (int k = 0; k < nodes; ++k) {
    const int p = kept[k];
    const int fp = (*lab)[p];
    e0[k] += pb.D(p, fp);
    e1[k] += pb.D(p, a);
    for (int d = 0; d < 4; ++d) {
      const int q = pb.nb[4 * p + d];
      if (q < 0) continue;
      const int wd = pb.w[4 * p + d];
      const int fq = (*lab)[q];
      const int nq = node[q];
      if (nq < 0) {  // q keeps fq (fq may be a)
        e0[k] += static_cast<long long>(wd) * pb.V(fp, fq);
        e1[k] += static_cast<long long>(wd) * pb.V(a, fq);
        continue;
      }
      if (nq < k) continue;  // pair already added from q's side
      // Kolmogorov-Zabih: E00 = A, E01 = B, E10 = C, E11 = 0, decomposed exactly as
      // A + (C - A) x_p - C x_q + (B + C - A) (1 - x_p) x_q (+ the constant C).
      const int A = wd * pb.V(fp, fq), B = wd * pb.V(fp, a), C = wd * pb.V(a, fq);
      e0[k] += A;
      e1[k] += C;
      e0[nq] += C;
      const int cap = B + C - A;  // >= 0 for a metric
      if (use_grid) gg.setPair(k, d, nq, cap, 0);  // d: the same 4-neighbour order as GridMaxflow's slots
      else if (cap > 0) g.add_edge(k, nq, cap, 0);
    }
    // k's unary terms are complete: the pairs with lower nodes were added when those were built.
    const long long m = std::min(e0[k], e1[k]);
    // cap_source is paid when the node ends in SINK (x = 1), cap_sink when in SOURCE (x = 0).
    if (use_grid) gg.addTerminal(k, static_cast<int>(e1[k] - m), static_cast<int>(e0[k] - m));
    else g.add_tweights(k, static_cast<int>(e1[k] - m), static_cast<int>(e0[k] - m));
  }
  std::vector<int>& changed = ws->changed;
  changed.clear();
  const double tm = ws->timed ? threadCpu() : 0;
  if (use_grid) {
    gg.maxflow();
    for (int k = 0; k < nodes; ++k)
      if (gg.inSinkSet(k)) changed.push_back(kept[k]);
  } else {
    g.maxflow();
    for (int k = 0; k < nodes; ++k)
      if (g.what_segment(k) == Graph::SINK) changed.push_back(kept[k]);
  }
  if (ws->timed) ws->seconds_maxflow += threadCpu() - tm;
  // Energy change of the move, over the changed pixels and their edges (each edge once).
  long long delta = 0;
  for (int p : changed) node[p] = -2;  // marks "changed"
  for (int p : changed) {
    const int fp = (*lab)[p];
    delta += static_cast<long long>(pb.D(p, a)) - pb.D(p, fp);
    for (int d = 0; d < 4; ++d) {
      const int q = pb.nb[4 * p + d];
      if (q < 0) continue;
      const bool q_changed = node[q] == -2;
      if (q_changed && q < p) continue;
      const int fq = (*lab)[q];
      const int fq_new = q_changed ? a : fq;
      delta += static_cast<long long>(pb.w[4 * p + d]) * (pb.V(a, fq_new) - pb.V(fp, fq));
    }
  }
  for (int i : kept) node[i] = -1;
  if (changed.empty() || delta >= 0) return false;
  for (int p : changed) {
    (*lab)[p] = a;
    last_change[p] = stamp;
  }
  *energy += delta;
  return true;
}

// Expansion cycles over every label on the candidates range_of(a), until no move changes the
// labelling, a cycle lowers the energy by convergence_ratio * reference_energy or less, or
// max_cycles. Returns the cycles run. Stamps (for the revisits) are taken from *stamp.
// trace (may be null) gets one entry per cycle, named part.
template <class RangeOf>
int expansionCycles(const Problem& pb, RangeOf range_of, int max_cycles, int radius, double convergence_ratio,
                    double reference_energy, int* stamp, std::vector<int>* lab, std::vector<int>* last_change,
                    Workspace* ws, long long* energy, const std::string& part,
                    std::vector<GraphCutTrace::Cycle>* trace) {
  int cycles = 0;
  for (int cycle = 0; cycle < max_cycles; ++cycle) {
    const auto tc = Clock::now();
    const long long nodes_before = ws->graph_nodes, e_before = *energy;
    bool changed = false;
    for (int a = 0; a < pb.labels; ++a)
      changed |= expand(pb, a, range_of(a), radius, ++*stamp, lab, last_change, ws, energy);
    cycles = cycle + 1;
    if (trace) trace->push_back({part, cycle, ws->graph_nodes - nodes_before, *energy - e_before, since(tc)});
    if (!changed) break;
    if (static_cast<double>(e_before - *energy) <= convergence_ratio * reference_energy) break;
  }
  return cycles;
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
  else if (refined_max_cycles < 0) s << "refined_max_cycles must be >= 0";
  else if (threads < 0 || threads > 64) s << "threads must be in [0, 64]";
  else if (candidate_labels < 0) s << "candidate_labels must be >= 0";
  else if (candidate_window < 1 || candidate_window > 9 || candidate_window % 2 == 0) s << "candidate_window must be 1, 3, 5, 7 or 9";
  else if (!(convergence_ratio >= 0 && convergence_ratio < 1)) s << "convergence_ratio must be in [0, 1)";
  else if (coarse_radius < 0) s << "coarse_radius must be >= 0";
  else if (coarse_min_labels < 2) s << "coarse_min_labels must be >= 2";
  else if (coarse_level_min_labels < 2) s << "coarse_level_min_labels must be >= 2";
  else if (subpixel_prefilter_cap < 0 || subpixel_prefilter_cap > 127) s << "subpixel_prefilter_cap must be in [0, 127]";
  else if (filter_iterations < 0) s << "filter_iterations must be >= 0";
  else if (!(filter_max_diff > 0)) s << "filter_max_diff must be > 0";
  return s.str();
}

void discontinuityPreservingFilter(cv::Mat1f* disparity, int iterations, double max_diff, int threads) {
  cv::Mat1f& d = *disparity;
  if (iterations <= 0 || d.empty()) return;
  // Two copies with a NaN border, swapped between iterations: every pixel reads its 3x3 taps
  // without bounds checks, and |q - c| < limit is false for the border and NaN neighbours
  // alike. The taps are summed in the same order as in the bounds-checked loop this replaced
  // (row by row, left to right), so the output is bit-identical (faster: docs/stereo.md).
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat1f src = recycledImage(d.rows + 2, d.cols + 2);
  cv::Mat1f dst = recycledImage(d.rows + 2, d.cols + 2);
  cv::copyMakeBorder(d, src, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(nan));  // fills the pool image in place
  src.copyTo(dst);  // non-finite pixels never change: both copies keep them
  // The threshold as the float t with q < t exactly when double(q) < max_diff.
  float limit = static_cast<float>(max_diff);
  if (static_cast<double>(limit) < max_diff) limit = std::nextafter(limit, std::numeric_limits<float>::infinity());
  // Per row the span of its finite pixels (first > last: none); only those change.
  std::vector<int> span_first(d.rows, d.cols + 1), span_last(d.rows, 0);
  for (int y = 0; y < d.rows; ++y) {
    const float* row = d.ptr<float>(y);
    for (int x = 0; x < d.cols; ++x)
      if (std::isfinite(row[x])) {
        span_first[y] = std::min(span_first[y], x + 1);
        span_last[y] = x + 1;
      }
  }
  for (int it = 0; it < iterations; ++it) {
    forRanges(d.rows, d.total() >= 4096 ? threads : 1, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const float* up = src.ptr<float>(y);
      const float* mid = src.ptr<float>(y + 1);
      const float* down = src.ptr<float>(y + 2);
      float* out = dst.ptr<float>(y + 1);
      // Branch-free (selects instead of skips) so that the compiler vectorises over x.
      for (int x = span_first[y]; x <= span_last[y]; ++x) {
        const float c = mid[x];
        float sw = 0, sum = 0;
        const auto tap = [&](float q, float w) {
          const bool near = std::abs(q - c) < limit;  // false for NaN
          const float wq = w * q;
          sw += near ? w : 0.f;
          sum += near ? wq : 0.f;
        };
        tap(up[x - 1], 1);
        tap(up[x], 2);
        tap(up[x + 1], 1);
        tap(mid[x - 1], 2);
        tap(c, 4);
        tap(mid[x + 1], 2);
        tap(down[x - 1], 1);
        tap(down[x], 2);
        tap(down[x + 1], 1);
        out[x] = std::isfinite(c) ? sum / sw : c;
      }
    }
    });
    std::swap(src, dst);
  }
  src(cv::Rect(1, 1, d.cols, d.rows)).copyTo(d);
}

namespace {

StereoResult solve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                   const cv::Mat& min_disparity_map, int depth, GraphCutTrace* trace);

// Half-resolution solve; fills per-pixel label bounds lo/hi (absolute disparities) and an
// initial disparity (NaN = none) at full resolution.
bool coarseSolve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                 const cv::Mat& min_disparity_map, int depth, GraphCutTrace* trace, cv::Mat1i* lo, cv::Mat1i* hi,
                 cv::Mat1i* init) {
  LevelBuffers& buf = levelBuffers(depth);
  cv::Mat& l2 = buf.l2;
  cv::Mat& r2 = buf.r2;
  cv::pyrDown(left, l2);
  cv::pyrDown(right, r2);
  cv::Mat m2;
  if (!mask.empty()) {
    buf.m2.create(l2.size(), CV_8UC1);
    buf.m2.setTo(0);
    m2 = buf.m2;
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<std::uint8_t>(y, x) && y / 2 < m2.rows && x / 2 < m2.cols) m2.at<std::uint8_t>(y / 2, x / 2) = 255;
  }
  cv::Mat1f mm2;
  if (!min_disparity_map.empty()) {
    buf.mm2.create(l2.size());
    buf.mm2.setTo(std::numeric_limits<float>::quiet_NaN());
    mm2 = buf.mm2;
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
  const StereoResult r2res = solve(l2, r2, m2, p2, mm2, depth + 1, trace);
  if (!r2res.ok) return false;
  const cv::Mat1f& c = r2res.raw_disparity;
  buf.lo.create(left.size());
  buf.hi.create(left.size());
  buf.init.create(left.size());
  buf.lo.setTo(params.min_disparity);
  buf.hi.setTo(params.max_disparity);
  buf.init.setTo(std::numeric_limits<int>::min());
  *lo = buf.lo;
  *hi = buf.hi;
  *init = buf.init;
  for (int y = 0; y < left.rows; ++y) {
    const std::uint8_t* active = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < left.cols; ++x) {
      if (active && !active[x]) continue;  // read only at the active pixels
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

// Sub-pixel offsets in [-0.5, 0.5] by a parabola through the 5x5 SAD at d-1, d, d+1 of the
// given images (the prefiltered gradients or the colours; over neighbours on the same surface:
// label within 1). BT/census costs are by design insensitive to half-pixel shifts, so the fit
// uses plain interpolation-free SAD instead. Each pixel's AD at its own disparity + m, m in
// [-2, 2], is computed once (-1 = right pixel out of view) and the windows sum those. Labels and
// the five AD planes are images with a 2-pixel border (label kNoLabel there and outside the
// problem); each row adds up its 25 window offsets one at a time over the whole row with masks
// instead of branches, so that the compiler vectorises it.
void subpixelOffsets(const cv::Mat& left, const cv::Mat& right, const Problem& pb, const std::vector<int>& lab,
                     int threads, std::vector<int>* lab_image, std::vector<std::int16_t>* ad_image,
                     std::vector<float>* offsets) {
  constexpr int kNoLabel = std::numeric_limits<int>::min() / 2;  // never within 1 of a label
  const int n = static_cast<int>(pb.pixels.size());
  const int ch = left.channels();
  const int stride = pb.width + 4;
  const std::size_t cells = static_cast<std::size_t>(stride) * (pb.height + 4);
  std::vector<int>& lab2 = *lab_image;
  std::vector<std::int16_t>& ad2 = *ad_image;  // plane m (shift m - 2) at m * cells
  lab2.assign(cells, kNoLabel);
  ad2.assign(5 * cells, -1);
  const auto cell = [stride](cv::Point p) { return static_cast<std::size_t>(p.y + 2) * stride + p.x + 2; };
  forRanges(n, threads, [&](int i0, int i1) {
  for (int i = i0; i < i1; ++i) {
    const cv::Point p = pb.pixels[i];
    const int d = pb.dmin + lab[i];
    const std::uint8_t* pl = left.ptr<std::uint8_t>(p.y) + p.x * ch;
    const std::uint8_t* rr = right.ptr<std::uint8_t>(p.y);
    const std::size_t c = cell(p);
    lab2[c] = lab[i];
    for (int m = -2; m <= 2; ++m) {
      const int xr = p.x - d - m;
      if (xr < 0 || xr >= left.cols) continue;  // stays -1
      int s = 0;
      for (int q = 0; q < ch; ++q) s += std::abs(pl[q] - rr[xr * ch + q]);
      ad2[(m + 2) * cells + c] = static_cast<std::int16_t>(s);
    }
  }
  });
  offsets->assign(n, 0.f);
  forRanges(pb.height, threads, [&](int y0, int y1) {
  const int w = pb.width;
  std::vector<int> c0(w), c1(w), c2(w), used(w);  // SAD at d-1, d, d+1 and the window pixels used
  for (int y = y0; y < y1; ++y) {
    if (!pb.rows.used(y)) continue;
    const int xa = pb.rows.first[y], xb = pb.rows.last[y] + 1;  // the row's active columns
    std::fill(c0.begin() + xa, c0.begin() + xb, 0);
    std::fill(c1.begin() + xa, c1.begin() + xb, 0);
    std::fill(c2.begin() + xa, c2.begin() + xb, 0);
    std::fill(used.begin() + xa, used.begin() + xb, 0);
    const int* centre = lab2.data() + static_cast<std::size_t>(y + 2) * stride + 2;
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const std::size_t o = static_cast<std::size_t>(y + 2 + dy) * stride + 2 + dx;
        const int* lq = lab2.data() + o;
        const std::int16_t* a[5];
        for (int m = 0; m < 5; ++m) a[m] = ad2.data() + m * cells + o;
        for (int x = xa; x < xb; ++x) {
          // Shift d + s (s = -1, 0, 1) is q's own disparity + delta + s, delta = l - lab[q].
          const int delta = centre[x] - lq[x];
          // Masks (all ones or zero) pick the ADs without branches.
          const int v0 = a[0][x], v1 = a[1][x], v2 = a[2][x], v3 = a[3][x], v4 = a[4][x];
          const int neg = -static_cast<int>(delta == -1), zero = -static_cast<int>(delta == 0),
                    pos = -static_cast<int>(delta == 1);
          const int lo = (v0 & neg) | (v1 & zero) | (v2 & pos);
          const int mi = (v1 & neg) | (v2 & zero) | (v3 & pos);
          const int hi = (v2 & neg) | (v3 & zero) | (v4 & pos);
          const int ok = -static_cast<int>(((neg | zero | pos) & ~(lo | mi | hi)) < 0);  // in range, all >= 0
          c0[x] += lo & ok;
          c1[x] += mi & ok;
          c2[x] += hi & ok;
          used[x] -= ok;
        }
      }
    const int* row_index = pb.index.ptr<int>(y);
    for (int x = xa; x < xb; ++x) {
      const int i = row_index[x];
      if (i < 0 || used[x] < 5) continue;
      const double den = static_cast<double>(c0[x] - 2 * c1[x] + c2[x]);
      if (den <= 0) continue;
      (*offsets)[i] = static_cast<float>(std::clamp((c0[x] - c2[x]) / (2 * den), -0.5, 0.5));
    }
  }
  });
}

// The reason the inputs cannot be solved, "" when they can.
std::string inputError(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                       const cv::Mat& min_disparity_map) {
  const std::string perr = params.validate();
  if (!perr.empty())
    return "invalid parameters: " + perr;
  if (left.empty() || right.empty())
    return "empty image";
  if (left.size() != right.size())
    return "left and right images differ in size";
  if (left.type() != right.type() || (left.type() != CV_8UC3 && left.type() != CV_8UC1))
    return "images must both be CV_8UC3 or both CV_8UC1";
  if (!mask.empty() && (mask.size() != left.size() || mask.type() != CV_8UC1))
    return "mask must be CV_8UC1 of the image size";
  if (!min_disparity_map.empty() && (min_disparity_map.size() != left.size() || min_disparity_map.type() != CV_32FC1))
    return "min_disparity_map must be CV_32FC1 of the image size";
  return "";
}

// The active pixels (the mask's, or all) and the problem's constants.
void collectPixels(const cv::Mat& left, const cv::Mat& mask, const GraphCutStereoParams& params, Problem* pb_out) {
  Problem& pb = *pb_out;
  const int nlabels = params.max_disparity - params.min_disparity + 1;
  pb.pixels.clear();
  pb.width = left.cols;
  pb.height = left.rows;
  pb.dmin = params.min_disparity;
  pb.labels = nlabels;
  pb.trunc = params.smoothness_truncation;
  pb.max_cost = params.data_truncation;
  pb.index.create(left.size());
  pb.index.setTo(-1);
  pb.rows.first.assign(left.rows, left.cols);
  pb.rows.last.assign(left.rows, -1);
  for (int y = 0; y < left.rows; ++y) {
    const std::uint8_t* m = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < left.cols; ++x) {
      if (!m || m[x]) {
        pb.index(y, x) = static_cast<int>(pb.pixels.size());
        pb.pixels.emplace_back(x, y);
        pb.rows.first[y] = std::min(pb.rows.first[y], x);
        pb.rows.last[y] = x;
      }
    }
  }
}

// Allowed label range per pixel: the coarse window, then the lower bound (d >= bound).
void allowedRanges(const cv::Mat1i& lo, const cv::Mat1i& hi, const cv::Mat& min_disparity_map,
                   const GraphCutStereoParams& params, Problem* pb_out) {
  Problem& pb = *pb_out;
  const int n = static_cast<int>(pb.pixels.size());
  const int L = pb.labels;
  pb.first.resize(n);
  pb.count.resize(n);
  pb.offset.resize(n);
  std::size_t total = 0;
  for (int i = 0; i < n; ++i) {
    const int x = pb.pixels[i].x, y = pb.pixels[i].y;
    int a = 0, b = L - 1;
    if (!lo.empty()) {
      a = std::max(a, lo(y, x) - params.min_disparity);
      b = std::min(b, hi(y, x) - params.min_disparity);
    }
    if (!min_disparity_map.empty()) {
      const float m = min_disparity_map.at<float>(y, x);
      if (std::isfinite(m)) {
        const int lb = static_cast<int>(std::ceil(m)) - params.min_disparity;
        if (lb > L - 1) {  // the bound exceeds max_disparity: only the largest label is left
          a = b = L - 1;
        } else if (lb > b) {  // the coarse window lies below the bound: the window just above it
          a = std::max(lb, 0);
          b = std::min(L - 1, a + 2 * params.coarse_radius);
        } else {
          a = std::max(a, lb);
        }
      }
    }
    pb.first[i] = a;
    pb.count[i] = b - a + 1;
    pb.offset[i] = total;
    total += static_cast<std::size_t>(b - a + 1);
  }
}

// The images the data term reads: BT's per-pixel intervals and the census codes.
void matchingImages(const cv::Mat& left, const cv::Mat& right, const GraphCutStereoParams& params, LevelBuffers* buf_out) {
  const RowSpans& rows = buf_out->pb.rows;
  LevelBuffers& buf = *buf_out;
  const bool use_bt = params.data_term != DataTerm::kCensus;
  const bool use_census = params.data_term != DataTerm::kBirchfieldTomasi;
  BTImage& bl = buf.bt_left;
  BTImage& br = buf.bt_right;
  if (use_bt) {
    makeBT(left, rows, 0, 0, &bl);
    makeBT(right, rows, params.min_disparity, params.max_disparity, &br);
  }
  cv::Mat& cl = buf.census_left;
  cv::Mat& cr = buf.census_right;
  if (use_census) {
    census(left, params.census_window, rows, 0, 0, &cl, &buf.padded);
    census(right, params.census_window, rows, params.min_disparity, params.max_disparity, &cr, &buf.padded);
  }
}

// Data costs of the allowed labels (matchingImages first).
void dataCosts(const cv::Mat& left, const GraphCutStereoParams& params, int par, LevelBuffers* buf_out) {
  LevelBuffers& buf = *buf_out;
  Problem& pb = buf.pb;
  const int n = static_cast<int>(pb.pixels.size());
  const int trunc = params.data_truncation;
  const int ch = left.channels();
  const bool use_bt = params.data_term != DataTerm::kCensus;
  const bool use_census = params.data_term != DataTerm::kBirchfieldTomasi;
  const BTImage& bl = buf.bt_left;
  const BTImage& br = buf.bt_right;
  const cv::Mat& cl = buf.census_left;
  const cv::Mat& cr = buf.census_right;
  const std::size_t total = n > 0 ? pb.offset[n - 1] + pb.count[n - 1] : 0;
  pb.cost.resize(total);
  forRanges(n, par, [&](int i0, int i1) {
  for (int i = i0; i < i1; ++i) {
    const int x = pb.pixels[i].x, y = pb.pixels[i].y;
    std::uint16_t* out = pb.cost.data() + pb.offset[i];
    const std::uint64_t cen_l = use_census ? cl.ptr<std::uint64_t>(y)[x] : 0;
    const std::uint64_t* cen_r = use_census ? cr.ptr<std::uint64_t>(y) : nullptr;
    const std::size_t lrow = static_cast<std::size_t>(y) * left.cols * ch;
    const std::int16_t* lv = use_bt ? bl.value.data() + lrow + static_cast<std::size_t>(x) * ch : nullptr;
    const std::int16_t* ll = use_bt ? bl.lo.data() + lrow + static_cast<std::size_t>(x) * ch : nullptr;
    const std::int16_t* lh = use_bt ? bl.hi.data() + lrow + static_cast<std::size_t>(x) * ch : nullptr;
    const std::int16_t* rv = use_bt ? br.value.data() + lrow : nullptr;
    const std::int16_t* rl = use_bt ? br.lo.data() + lrow : nullptr;
    const std::int16_t* rh = use_bt ? br.hi.data() + lrow : nullptr;
    for (int j = 0; j < pb.count[i]; ++j) {
      const int d = params.min_disparity + pb.first[i] + j;
      const int xr = x - d;
      if (xr < 0 || xr >= left.cols) {
        out[j] = static_cast<std::uint16_t>(trunc);  // no correspondence in view: constant cost
        continue;
      }
      // cost = round(s2 / (2 ch)) + census_weight * Hamming, in integers: the same value as
      // the float lround of before (s2 / 2 / ch is exact at the ties), without libm's lroundf.
      int cost = 0;
      if (use_bt) {
        int s2 = 0;  // twice the sum over channels of the BT dissimilarity
        const int o = xr * ch;
        for (int k = 0; k < ch; ++k) {
          const int il = lv[k], ir = rv[o + k];
          const int dlr = std::max({0, il - rh[o + k], rl[o + k] - il});
          const int drl = std::max({0, ir - lh[k], ll[k] - ir});
          s2 += std::min(dlr, drl);
        }
        cost += (s2 + ch) / (2 * ch);
      }
      if (use_census) cost += params.census_weight * bitCount(cen_l ^ cen_r[xr]);
      out[j] = static_cast<std::uint16_t>(std::min(cost, trunc));
    }
  }
  });
}

// Neighbourhood and contrast weights.
void neighbourWeights(const cv::Mat& left, const GraphCutStereoParams& params, int par, Problem* pb_out) {
  Problem& pb = *pb_out;
  const int n = static_cast<int>(pb.pixels.size());
  const int ch = left.channels();
  pb.nb.assign(4 * static_cast<std::size_t>(n), -1);
  pb.w.assign(4 * static_cast<std::size_t>(n), 0);
  pb.w_sum.resize(n);  // every entry is set below
  const int w_smooth = params.smoothness_lambda, w_flat = params.smoothness_lambda * params.contrast_factor;
  // Each pixel fills its right and down slots and the mirrored left / up slots of those
  // neighbours (the weight is symmetric; every slot has one writer), then its own sum.
  forRanges(n, par, [&](int i0, int i1) {
    const std::size_t img_step = left.step[0];
    for (int i = i0; i < i1; ++i) {
      const cv::Point p = pb.pixels[i];
      const std::uint8_t* a = left.ptr<std::uint8_t>(p.y) + p.x * ch;
      const int* idx = pb.index.ptr<int>(p.y) + p.x;
      const int js[2] = {p.x + 1 < pb.width ? idx[1] : -1, p.y + 1 < pb.height ? idx[pb.width] : -1};
      const std::uint8_t* bs[2] = {a + ch, a + img_step};
      for (int dir = 0; dir < 2; ++dir) {  // right, down
        const int j = js[dir];
        if (j < 0) continue;
        int diff = 0;
        for (int k = 0; k < ch; ++k) diff = std::max(diff, std::abs(a[k] - bs[dir][k]));
        const int wt = diff < params.contrast_threshold ? w_flat : w_smooth;
        pb.nb[4 * i + dir] = j;
        pb.w[4 * i + dir] = wt;
        pb.nb[4 * j + dir + 2] = i;
        pb.w[4 * j + dir + 2] = wt;
      }
    }
  });
  forRanges(n, par, [&](int i0, int i1) {
    for (int i = i0; i < i1; ++i)
      pb.w_sum[i] = static_cast<long long>(pb.w[4 * i] + pb.w[4 * i + 1] + pb.w[4 * i + 2] + pb.w[4 * i + 3]) * pb.trunc;
  });
}

// Winner-take-all initialisation (over the allowed labels), replaced by the coarse solution
// where there is one.
void initialLabels(const Problem& pb, const cv::Mat1i& init, const GraphCutStereoParams& params, std::vector<int>* lab_out,
                   cv::Mat1f* wta_disparity) {
  std::vector<int>& lab = *lab_out;
  const int n = static_cast<int>(pb.pixels.size());
  const int L = pb.labels;
  lab.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const std::uint16_t* c = pb.cost.data() + pb.offset[i];
    int best = 0;
    for (int j = 1; j < pb.count[i]; ++j)
      if (c[j] < c[best]) best = j;
    lab[i] = pb.first[i] + best;
    (*wta_disparity)(pb.pixels[i]) = static_cast<float>(params.min_disparity + lab[i]);
    if (!init.empty()) {
      const int l0 = init(pb.pixels[i]) - params.min_disparity;
      if (l0 >= 0 && l0 < L && pb.D(i, l0) != kForbidden) lab[i] = l0;
    }
  }
}

// Candidate-label pruning (not exact; measured in docs/stereo.md), for the levels below the
// coarsest of a coarse-to-fine solve: a pixel keeps only its `candidate_labels` best labels by
// the data cost averaged over a candidate_window^2 window, and / or those within
// `candidate_margin` of the best, plus its initial label.
void pruneCandidates(const GraphCutStereoParams& params, int par, const std::vector<int>& lab, LevelBuffers* buf_out) {
  LevelBuffers& buf = *buf_out;
  Problem& pb = buf.pb;
  const int k_best = params.candidate_labels;
  const float margin = static_cast<float>(params.candidate_margin);
  const int r = params.candidate_window / 2;
  // Scores read the neighbours' unpruned costs, so the drops are flagged first, applied after.
  std::vector<std::uint8_t>& drop = buf.prune_drop;
  drop.assign(pb.cost.size(), 0);
  const auto needs_score = [&](int j) { return j >= 0 && pb.count[j] > 1 && (margin > 0 || pb.count[j] > k_best); };
  forRanges(pb.height, par, [&](int y0, int y1) {
  // Row by row: first each column's sums over the window's rows, for the labels of the
  // centres that will read the column (the union of their windows), then each centre adds up
  // its window's columns (cheaper than each centre summing its window's pixels: docs/stereo.md).
  std::vector<int> col_first(pb.width), col_count(pb.width), col_offset(pb.width), sum, used, csum, cused;
  std::vector<std::pair<float, int>> score;
  std::vector<float> mean;
  for (int y = y0; y < y1; ++y) {
    const int* centre_row = pb.index.ptr<int>(y);
    const int ya = std::max(0, y - r), yb = std::min(pb.height - 1, y + r);
    int total = 0;
    for (int x = 0; x < pb.width; ++x) {
      int lo_label = std::numeric_limits<int>::max(), hi_label = std::numeric_limits<int>::min();
      for (int xc = std::max(0, x - r); xc <= std::min(pb.width - 1, x + r); ++xc) {
        const int j = centre_row[xc];
        if (!needs_score(j)) continue;
        lo_label = std::min(lo_label, pb.first[j]);
        hi_label = std::max(hi_label, pb.first[j] + pb.count[j]);
      }
      col_first[x] = lo_label;
      col_count[x] = lo_label < hi_label ? hi_label - lo_label : 0;
      col_offset[x] = total;
      total += col_count[x];
    }
    csum.assign(total, 0);
    cused.assign(total, 0);
    for (int x = 0; x < pb.width; ++x) {
      if (col_count[x] == 0) continue;
      int* cs = csum.data() + col_offset[x] - col_first[x];
      int* cu = cused.data() + col_offset[x] - col_first[x];
      for (int yy = ya; yy <= yb; ++yy) {
        const int j = pb.index(yy, x);
        if (j < 0) continue;
        const int l0 = std::max(col_first[x], pb.first[j]);
        const int l1 = std::min(col_first[x] + col_count[x], pb.first[j] + pb.count[j]);
        const std::uint16_t* c = pb.cost.data() + pb.offset[j] - pb.first[j];
        for (int l = l0; l < l1; ++l)
          if (c[l] != kForbidden) {
            cs[l] += c[l];
            ++cu[l];
          }
      }
    }
    for (int x = 0; x < pb.width; ++x) {
      const int i = centre_row[x];
      if (!needs_score(i)) continue;
      const int count = pb.count[i];
      const int first = pb.first[i];
      sum.assign(count, 0);
      used.assign(count, 0);
      for (int xx = std::max(0, x - r); xx <= std::min(pb.width - 1, x + r); ++xx) {
        const int* cs = csum.data() + col_offset[xx] - col_first[xx];  // covers [first, first + count)
        const int* cu = cused.data() + col_offset[xx] - col_first[xx];
        for (int j = 0; j < count; ++j) {
          sum[j] += cs[first + j];
          used[j] += cu[first + j];
        }
      }
      constexpr float kOut = std::numeric_limits<float>::max();
      float best = kOut;
      const std::uint16_t* own = pb.cost.data() + pb.offset[i];
      std::uint8_t* out = drop.data() + pb.offset[i];
      mean.resize(count);
      for (int j = 0; j < count; ++j) {
        // A label the lower bound forbids stays out of the ranking (used >= 1 otherwise).
        mean[j] = own[j] == kForbidden ? kOut : static_cast<float>(sum[j]) / used[j];
        best = std::min(best, mean[j]);
      }
      if (k_best > 0 && count > k_best) {
        score.clear();
        for (int j = 0; j < count; ++j)
          if (mean[j] != kOut) score.emplace_back(mean[j], j);
        if (static_cast<int>(score.size()) > k_best) {
          std::nth_element(score.begin(), score.begin() + k_best, score.end());
          for (std::size_t k = k_best; k < score.size(); ++k) out[score[k].second] = 1;
        }
      }
      if (margin > 0)
        for (int j = 0; j < count; ++j)
          if (mean[j] != kOut && mean[j] > best + margin) out[j] = 1;
      const int keep = lab[i] - first;  // the initial label always stays
      if (keep >= 0 && keep < count) out[keep] = 0;
    }
  }
  });
  for (std::size_t e = 0; e < drop.size(); ++e)
    if (drop[e]) pb.cost[e] = kForbidden;
}

// Pixels that allow each label, grouped by label (counting sort): cand[cand_start[l] ..
// cand_start[l + 1]) in pixel order.
void groupCandidates(const Problem& pb, std::vector<int>* cand_start_out, std::vector<int>* cand_out) {
  const int n = static_cast<int>(pb.pixels.size());
  const int L = pb.labels;
  std::vector<int>& cand_start = *cand_start_out;
  cand_start.assign(L + 1, 0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < pb.count[i]; ++j)
      if (pb.cost[pb.offset[i] + j] != kForbidden) ++cand_start[pb.first[i] + j + 1];
  for (int l = 0; l < L; ++l) cand_start[l + 1] += cand_start[l];
  const std::size_t allowed = static_cast<std::size_t>(cand_start[L]);
  std::vector<int>& cand = *cand_out;
  cand.resize(allowed);
  {
    std::vector<int> fill(cand_start.begin(), cand_start.end() - 1);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < pb.count[i]; ++j)
        if (pb.cost[pb.offset[i] + j] != kForbidden) cand[fill[pb.first[i] + j]++] = i;
  }
}

// The expansion cycles of one level on the grouped candidates; returns the cycles run and
// updates *energy (tracked move by move). trace (may be null): the cycles and max-flow time.
int expansionMoves(const GraphCutStereoParams& params, int threads, int max_cycles, std::vector<int>* lab_out,
                   long long* energy_out, LevelBuffers* buf_out, GraphCutTrace::Level* trace) {
  LevelBuffers& buf = *buf_out;
  const Problem& pb = buf.pb;
  std::vector<int>& lab = *lab_out;
  long long& energy = *energy_out;
  const int n = static_cast<int>(pb.pixels.size());
  const int L = pb.labels;
  const std::vector<int>& cand_start = buf.cand_start;
  const std::vector<int>& cand = buf.cand;
  const std::size_t allowed = cand.size();
  int cycles = 0;
  // Parallel moves (threads > 1): the image is cut into horizontal strips separated by one
  // seam row. Each strip runs all its expansion cycles on its own thread with the seam rows held
  // fixed (strips are never adjacent, so every strip move is an exact expansion move of the whole
  // labelling restricted to that strip); then one sequential pass of cycles re-optimises the bands
  // of kBandRows rows around the seams. Every move lowers the energy, so the result is a local
  // minimum of the same kind (not the same labels as threads = 1). One synchronisation per level:
  // strips synchronised per label sat idle, because a label's pixels cluster in one part of the
  // image (teddy: far labels at the top, near ones at the bottom).
  const int strips = std::max(1, std::min(threads, pb.height / 32));
  constexpr int kBandRows = 4;
  std::vector<int>& row_first = buf.row_first;
  row_first.assign(pb.height + 1, n);  // first active pixel index at or after each row
  for (int i = n - 1; i >= 0; --i) row_first[pb.pixels[i].y] = i;
  for (int y = pb.height - 1; y >= 0; --y) row_first[y] = std::min(row_first[y], row_first[y + 1]);
  std::vector<int> seams;
  for (int k = 1; k < strips; ++k) seams.push_back(k * pb.height / strips);
  auto rowsRange = [&](int a, int y0, int y1) {  // candidates of label a in rows [y0, y1)
    const int* b = cand.data() + cand_start[a];
    const int* e = cand.data() + cand_start[a + 1];
    y0 = std::clamp(y0, 0, pb.height);
    y1 = std::clamp(y1, y0, pb.height);
    return std::make_pair(std::lower_bound(b, e, row_first[y0]), std::lower_bound(b, e, row_first[y1]));
  };
  auto stripRows = [&](int k) {
    return std::make_pair(k == 0 ? 0 : seams[k - 1] + 1, k + 1 < strips ? seams[k] : pb.height);
  };
  // Workspaces kept with the level's buffers (fresh ones cost page faults on every call).
  std::vector<std::unique_ptr<Workspace>>& ws = buf.ws;
  const int n_ws = strips == 1 ? 1 : strips + 1;
  ws.resize(std::max<std::size_t>(ws.size(), n_ws));
  for (int k = 0; k < n_ws; ++k) {
    if (!ws[k]) ws[k].reset(new Workspace(n, L, n, params.grid_maxflow));
    else ws[k]->reinit(n, L, params.grid_maxflow);
  }
  std::vector<int>& last_change = buf.last_change;
  last_change.assign(n, 0);
  int stamp = 0;
  for (int k = 0; k < n_ws; ++k) ws[k]->timed = trace != nullptr;
  if (trace) trace->allowed_per_pixel = static_cast<double>(allowed) / n;
  std::vector<GraphCutTrace::Cycle>* cycles_trace = trace ? &trace->cycles : nullptr;
  if (strips == 1) {
    cycles = expansionCycles(pb, [&](int a) { return CandidateRanges{rowsRange(a, 0, pb.height)}; }, max_cycles,
                                 params.revisit_radius, params.convergence_ratio, static_cast<double>(energy), &stamp,
                                 &lab, &last_change, ws[0].get(), &energy, "whole level", cycles_trace);
  } else {
    std::vector<long long> delta(strips, 0);
    std::vector<int> strip_stamp(strips, 0), strip_cycles(strips, 0);
    std::vector<std::vector<GraphCutTrace::Cycle>> strip_trace(strips);
    cv::parallel_for_(cv::Range(0, strips), [&](const cv::Range& r) {
      for (int k = r.start; k < r.end; ++k) {
        const auto rows = stripRows(k);
        const std::string part = trace ? "strip " + std::to_string(k) + " of " + std::to_string(strips) + " (rows " +
                                             std::to_string(rows.first) + "-" + std::to_string(rows.second - 1) + ")"
                                       : std::string();
        strip_cycles[k] = expansionCycles(
            pb, [&](int a) { return CandidateRanges{rowsRange(a, rows.first, rows.second)}; }, max_cycles,
            params.revisit_radius, params.convergence_ratio,
            static_cast<double>(energy) * (row_first[rows.second] - row_first[rows.first]) / n, &strip_stamp[k], &lab,
            &last_change, ws[k].get(), &delta[k], part, trace ? &strip_trace[k] : nullptr);
      }
    }, strips);
    for (int k = 0; k < strips; ++k) {
      energy += delta[k];
      stamp = std::max(stamp, strip_stamp[k]);
      cycles = std::max(cycles, strip_cycles[k]);
      if (trace) trace->cycles.insert(trace->cycles.end(), strip_trace[k].begin(), strip_trace[k].end());
    }
    expansionCycles(pb, [&](int a) {
                      CandidateRanges bands;
                      for (int y : seams) bands.push_back(rowsRange(a, y - kBandRows, y + kBandRows + 1));
                      return bands;
                    },
                    max_cycles, params.revisit_radius, params.convergence_ratio, static_cast<double>(energy), &stamp,
                    &lab, &last_change, ws[strips].get(), &energy, "seam bands", cycles_trace);
  }
  if (trace)
    for (int k = 0; k < n_ws; ++k) trace->maxflow_cpu_seconds += ws[k]->seconds_maxflow;
  return cycles;
}

// The published disparities of the labels: sub-pixel offsets (a parabola through the window
// SAD), then the paper's filter; raw_disparity keeps the integer labels.
void refine(const cv::Mat& left, const cv::Mat& right, const GraphCutStereoParams& params, int par,
            const std::vector<int>& lab, LevelBuffers* buf_out, StereoResult* res_out) {
  LevelBuffers& buf = *buf_out;
  const Problem& pb = buf.pb;
  StereoResult& res = *res_out;
  const int n = static_cast<int>(pb.pixels.size());
  std::vector<float>& offsets = buf.offsets;
  if (params.subpixel) {
    if (params.subpixel_prefilter_cap > 0) {
      gradientPrefilter(left, params.subpixel_prefilter_cap, pb.rows, &buf.grad_left, &buf.sobel);
      gradientPrefilter(right, params.subpixel_prefilter_cap, pb.rows, &buf.grad_right, &buf.sobel);
      subpixelOffsets(buf.grad_left, buf.grad_right, pb, lab, par, &buf.lab_image, &buf.ad_image, &offsets);
    } else {
      subpixelOffsets(left, right, pb, lab, par, &buf.lab_image, &buf.ad_image, &offsets);
    }
  }
  for (int i = 0; i < n; ++i) {
    const cv::Point p = pb.pixels[i];
    const float d = static_cast<float>(params.min_disparity + lab[i]);
    res.raw_disparity(p) = d;
    res.disparity(p) = params.subpixel ? d + offsets[i] : d;
  }
  if (params.filter_iterations > 0) {
    discontinuityPreservingFilter(&res.disparity, params.filter_iterations, params.filter_max_diff, par);
  }
}

// trace (may be null): this level is appended after the coarser ones.
StereoResult solve(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const GraphCutStereoParams& params,
                   const cv::Mat& min_disparity_map, int depth, GraphCutTrace* trace) {
  StereoResult res;
  res.error = inputError(left, right, mask, params, min_disparity_map);
  if (!res.error.empty()) return res;
  const auto t0 = Clock::now();
  // Threads of the per-pixel phases and strips of the moves (below).
  const int threads = std::max(1, params.threads == 0 ? cv::getNumThreads() : params.threads);
  GraphCutTrace::Level level;
  level.depth = depth;
  double tp = trace ? threadCpu() : 0;
  auto phase = [&](const char* name) {
    if (!trace) return;
    const double now = threadCpu();
    level.phase_cpu_seconds.emplace_back(name, now - tp);
    tp = now;
  };
  cv::Mat1i lo, hi, init;
  const int nlabels = params.max_disparity - params.min_disparity + 1;
  const int min_labels = depth == 0 ? params.coarse_min_labels : params.coarse_level_min_labels;
  if (params.coarse_to_fine && nlabels >= min_labels && depth < 4 && left.cols >= 64 && left.rows >= 64 &&
      (mask.empty() || cv::countNonZero(mask) > 0)) {
    if (!coarseSolve(left, right, mask, params, min_disparity_map, depth, trace, &lo, &hi, &init)) {
      lo.release();
      hi.release();
      init.release();
    }
  }
  const double seconds_coarse = since(t0);
  phase("coarse");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  res.disparity = recycledImage(left.rows, left.cols);
  res.raw_disparity = recycledImage(left.rows, left.cols);
  res.wta_disparity = recycledImage(left.rows, left.cols);
  res.disparity.setTo(nan);
  res.raw_disparity.setTo(nan);
  res.wta_disparity.setTo(nan);
  res.ok = true;

  LevelBuffers& buf = levelBuffers(depth);
  Problem& pb = buf.pb;
  collectPixels(left, mask, params, &pb);
  const int n = static_cast<int>(pb.pixels.size());
  const int par = n >= 4096 ? threads : 1;  // threads of the per-pixel loops (small levels: not worth the pool)
  res.active_pixels = n;
  level.pixels = n;
  level.labels = pb.labels;
  if (n == 0) {
    if (trace) trace->levels.push_back(level);
    return res;
  }
  phase("setup");
  allowedRanges(lo, hi, min_disparity_map, params, &pb);
  phase("ranges");
  matchingImages(left, right, params, &buf);
  phase("bt_census_prep");
  dataCosts(left, params, par, &buf);
  phase("cost");
  neighbourWeights(left, params, par, &pb);
  res.seconds_cost = since(t0) - seconds_coarse;
  phase("neighbours");
  const auto t1 = Clock::now();
  std::vector<int>& lab = buf.lab;
  initialLabels(pb, init, params, &lab, &res.wta_disparity);
  phase("wta");
  if ((params.candidate_labels > 0 || params.candidate_margin > 0) && !lo.empty()) pruneCandidates(params, par, lab, &buf);
  phase("prune");
  long long energy = pb.energy(lab);
  res.energy_initial = energy;
  groupCandidates(pb, &buf.cand_start, &buf.cand);
  // Levels initialised by a coarser solution start near a minimum: at most
  // refined_max_cycles cycles there (see the header for the measured cost).
  const int max_cycles = !lo.empty() && params.refined_max_cycles > 0
                             ? std::min(params.max_cycles, params.refined_max_cycles)
                             : params.max_cycles;
  res.cycles = expansionMoves(params, threads, max_cycles, &lab, &energy, &buf, trace ? &level : nullptr);
  phase("cycles");
  res.energy_final = energy;  // tracked move by move
  if (trace) {
    level.energy_tracked = energy;
    level.energy_recomputed = pb.energy(lab);
    tp = threadCpu();  // the recomputation is not a phase of the solve
  }
  res.seconds_expansion = since(t1) + seconds_coarse;

  // Sub-pixel refinement and the filter.
  const auto t2 = Clock::now();
  refine(left, right, params, par, lab, &buf, &res);
  phase("refine");
  res.seconds_refine = since(t2);
  if (trace) trace->levels.push_back(std::move(level));
  return res;
}

}  // namespace

StereoResult computeDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                              const GraphCutStereoParams& params, const cv::Mat& min_disparity_map) {
  return solve(left, right, mask, params, min_disparity_map, 0, nullptr);
}

StereoResult computeDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                              const GraphCutStereoParams& params, const cv::Mat& min_disparity_map,
                              GraphCutTrace* trace) {
  if (trace) trace->levels.clear();
  return solve(left, right, mask, params, min_disparity_map, 0, trace);
}

std::string GraphCutTrace::format() const {
  std::string out;
  char line[192];
  for (const Level& l : levels) {
    for (const auto& ph : l.phase_cpu_seconds) {
      std::snprintf(line, sizeof(line), "[gc] level %d phase %-15s %.4f cpu s\n", l.depth, ph.first.c_str(), ph.second);
      out += line;
    }
    for (const Cycle& c : l.cycles) {
      std::snprintf(line, sizeof(line), "[gc] level %d: %s cycle %d: %lld graph nodes, energy change %lld, %.3f s\n",
                    l.depth, c.part.c_str(), c.cycle, c.graph_nodes, c.energy_change, c.seconds);
      out += line;
    }
    std::snprintf(line, sizeof(line),
                  "[gc] level %d: %d px, %d labels, %.2f allowed/px, max-flow %.4f thread-cpu s, energy %lld "
                  "(recomputed %lld)\n",
                  l.depth, l.pixels, l.labels, l.allowed_per_pixel, l.maxflow_cpu_seconds, l.energy_tracked,
                  l.energy_recomputed);
    out += line;
  }
  return out;
}

}  // namespace stereo
}  // namespace fiv
