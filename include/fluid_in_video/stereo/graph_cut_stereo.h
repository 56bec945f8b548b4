// Graph-cut stereo of paper §3.3: alpha-expansion (Boykov, Veksler, Zabih, PAMI 2001) over
// integer disparity labels on the pixels of a mask, a robust data term, a contrast-weighted
// truncated-linear smoothness (Potts when smoothness_truncation = 1), sub-pixel refinement and
// the iterated 3x3 filter that never mixes disparities `filter_max_diff` levels or more apart.
// Max-flow: Boykov-Kolmogorov, our grid-specialised implementation (grid_maxflow.h, default) or
// Debian's libmaxflow (grid_maxflow = false; the same min cuts). ROS-free.
//
//   StereoResult computeDisparity(left, right, mask, params [, min_disparity_map])
//
// Images are rectified, same size, CV_8UC3 (any channel order, both the same) or CV_8UC1.
// The sub-pixel step fits a parabola to a window SAD of the clipped horizontal gradients by
// default: they ignore a gain / offset between the cameras, which biased the colour SAD.
// Disparity convention: u_right = u_left - d (left reference), as stereo_msgs/DisparityImage
// with zero principal-point offset. Degenerate input: an empty mask gives an all-NaN disparity
// and ok = true; bad sizes / types / params give ok = false with the reason in `error`.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <utility>
#include <vector>

namespace fiv {
namespace stereo {

enum class DataTerm {
  kBirchfieldTomasi,  // colour BT dissimilarity (mean over channels), truncated
  kCensus,            // Hamming distance of census_window^2 census transforms (grey), truncated
  kBTCensus,          // BT + census_weight * Hamming, truncated (default: best measured)
};
DataTerm dataTermFromString(const std::string& name, bool* ok = nullptr);  // "bt", "census", "bt_census"
std::string toString(DataTerm term);

struct GraphCutStereoParams {
  int min_disparity = 0;            // pixels, smallest label
  int max_disparity = 63;           // pixels, largest label (inclusive)
  DataTerm data_term = DataTerm::kBTCensus;
  int data_truncation = 30;         // cost units (grey levels for BT), truncation of the data cost
  int census_window = 5;            // pixels, odd, census transform window side
  int census_weight = 3;            // cost units per differing census bit (kCensus / kBTCensus)
  int smoothness_lambda = 8;        // cost units, smoothness weight per neighbour pair and label step (with the
                                    // data truncation, chosen on the three Middlebury scenes: docs/stereo.md)
  int smoothness_truncation = 2;    // labels, V = lambda * min(|dp - dq|, truncation)
  int contrast_threshold = 8;       // grey levels: neighbours closer than this in colour ...
  int contrast_factor = 3;          // ... get lambda * contrast_factor (BVZ's contrast weighting)
  int max_cycles = 4;               // expansion cycles over all labels (stops earlier at convergence)
  int refined_max_cycles = 1;       // cycles at a level initialised by the coarser level (0 = max_cycles): it
                                    // starts near a minimum, more cycles cost more than they gain (docs/stereo.md)
  int revisit_radius = 2;           // px: after the first cycle a move only revisits pixels this close to a label change
                                    // since the last move on the same label (< 0: their whole components, exact)
  double convergence_ratio = 0.0;   // stop when a cycle lowers the energy by this fraction or less (0 = only at convergence)
  bool coarse_to_fine = true;       // solve at half resolution first (when >= coarse_min_labels), then
  int coarse_radius = 1;            // labels: allow [2 min, 2 max] +- this around the coarse 3x3 labels
  int coarse_min_labels = 20;       // labels: fewer are searched in full (a pyramid costs small ranges accuracy)
  int coarse_level_min_labels = 16; // labels: a coarse level with this many or more gets a coarser one too (its +-1
                                    // errors are corrected by the finer levels' windows; faster, a little less
                                    // accurate: docs/stereo.md)
  int candidate_labels = 0;         // labels: below the coarsest level of a coarse-to-fine solve keep this many best
                                    // per pixel (0 = all in the window) ...
  double candidate_margin = 5;      // cost units: ... and drop labels whose window-averaged data cost exceeds the
                                    // best by more (0 = off); the pixel's initial label stays. Smaller move graphs
                                    // for a little accuracy (docs/stereo.md)
  int candidate_window = 3;         // px, odd: window of the averaged data cost that ranks them
  bool grid_maxflow = true;         // max-flow: our grid-specialised BK (grid_maxflow.h) instead of libmaxflow's
  int threads = 1;                  // horizontal strips solved in parallel, and threads of the per-pixel phases (cost,
                                    // neighbours, sub-pixel, filter); 0 = OpenCV's thread count (docs/stereo.md)
  bool subpixel = true;             // parabola fit of a 5x5 SAD at d-1, d, d+1 ...
  int subpixel_prefilter_cap = 31;  // grey levels: ... of the horizontal Sobel clipped to +-cap (OpenCV SGBM's
                                    // prefilter; 31 is stereo_image_proc's default cap), 0 = of the colours
  int filter_iterations = 4;        // iterations of the 3x3 discontinuity-preserving filter (0 = off)
  double filter_max_diff = 3.0;     // labels: neighbours this far apart or more never mix
  std::string validate() const;     // empty when usable
};

struct StereoResult {
  bool ok = false;
  std::string error;                // reason when !ok
  cv::Mat1f disparity;              // pixels, NaN where not computed (outside the mask)
  cv::Mat1f raw_disparity;          // integer graph-cut labels as float, NaN outside
  cv::Mat1f wta_disparity;          // winner-take-all of the data term (Fig. 3b), NaN outside
  long long energy_initial = 0;     // energy of the winner-take-all labelling
  long long energy_final = 0;       // energy after the expansion moves
  int cycles = 0;                   // expansion cycles run
  int active_pixels = 0;            // pixels labelled
  double seconds_cost = 0, seconds_expansion = 0, seconds_refine = 0;  // wall time per phase
};

// Where one solve spends its time and what its moves did, per pyramid level (fiv_eval_stereo
// trace=1 prints it). Asking for it times every max-flow call and recomputes each level's
// energy once at the end; the labels and disparities are the same.
struct GraphCutTrace {
  struct Cycle {
    std::string part;             // "strip k of n (rows a-b)", "seam bands" or "whole level"
    int cycle = 0;                // 0-based within its part
    long long graph_nodes = 0;    // nodes of the cycle's move graphs
    long long energy_change = 0;  // <= 0: every move lowers the energy or keeps it
    double seconds = 0;           // wall
  };
  struct Level {
    int depth = 0;                  // 0 = full resolution, 1 = half, ...
    int pixels = 0, labels = 0;     // active pixels, labels of the level
    double allowed_per_pixel = 0;   // candidate labels per pixel after the ranges and pruning
    std::vector<std::pair<std::string, double>> phase_cpu_seconds;  // thread CPU per phase, in order
    std::vector<Cycle> cycles;
    double maxflow_cpu_seconds = 0;   // thread CPU of the max-flow calls, all strips together
    long long energy_tracked = 0;     // the energy updated move by move (StereoResult::energy_final) ...
    long long energy_recomputed = 0;  // ... and recomputed from the level's final labels
  };
  std::vector<Level> levels;  // coarsest first
  std::string format() const;  // one "[gc] level ..." line per phase, cycle and level
};

// mask: CV_8UC1, non-zero = compute there (empty Mat = whole image). min_disparity_map:
// optional CV_32FC1, per-pixel lower bound on the disparity (e.g. the background disparity
// minus a margin: a foreground object occludes the background); NaN = no bound.
StereoResult computeDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                              const GraphCutStereoParams& params,
                              const cv::Mat& min_disparity_map = cv::Mat());
// The same, filling *trace (cleared first) when it is not null.
StereoResult computeDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                              const GraphCutStereoParams& params, const cv::Mat& min_disparity_map,
                              GraphCutTrace* trace);

// The iterated filter of §3.3 alone (used by computeDisparity): `iterations` passes of a 3x3
// weighted mean (centre 4, edges 2, corners 1) over valid (finite) neighbours whose disparity
// differs from the centre's by less than max_diff. NaN pixels stay NaN. threads > 1: rows on
// OpenCV's pool (the same result).
void discontinuityPreservingFilter(cv::Mat1f* disparity, int iterations, double max_diff, int threads = 1);

}  // namespace stereo
}  // namespace fiv
