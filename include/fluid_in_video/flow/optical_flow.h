// Dense optical flow between two frames of one camera (paper §4.1), on segmented images, with
// selectable OpenCV / opencv_contrib back ends and a forward-backward consistency confidence.
// ROS-free.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace flow {

// How the foreground masks restrict the flow.
//  "none":   flow on the full frames, masks ignored.
//  "fill":   background pixels of each frame replaced by the mean foreground colour of that
//            frame before the flow (the segmented images of the paper: the background's own
//            motion or texture no longer pulls the object's boundary), flow kept everywhere.
//  "weight": flow on the full frames (not restricted), then the confidence of foreground
//            pixels is scaled by min(1, distance to the mask boundary / weight_radius), and is
//            zero on the background: the boundary pixels, where background motion leaks in,
//            count less downstream.
struct FlowParams {
  std::string method = "dis";      // back end, see flowMethods(); chosen leave-one-out (docs/flow.md)
  std::string mask_mode = "fill";  // "none", "fill" or "weight" (see above)
  int mask_dilate = 2;             // pixels: foreground masks are dilated by this before use
  int weight_radius = 4;           // pixels: confidence ramp width of the "weight" mode
  bool forward_backward = true;    // compute the backward flow too and a confidence per pixel
  double fb_sigma = 0.5;           // pixels: confidence = exp(-e^2 / (2 sigma^2)), e = |f + b(x+f)|
  double fb_max_error = 1.5;       // pixels: confidence 0 beyond this forward-backward error
  // "dis_ultrafast/fast/medium": the DIS presets; "dis_fine": DIS-medium refined down to full
  // resolution (finest scale 0); "dis_vr": dis_fine followed by an extra
  // cv::VariationalRefinement pass at full resolution.
  int vr_iterations = 5;           // outer fixed-point iterations of the extra refinement (dis_vr)
  // "dis": DIS with the settings below (the dis_* names above are fixed). DIS-medium is
  // finest 1, patch 8, stride 3, 25 descent and 5 refinement iterations.
  int dis_finest_scale = 0;           // pyramid level of the output (0 = full resolution)
  int dis_patch_size = 12;            // px
  int dis_patch_stride = 4;           // px
  int dis_gradient_iterations = 25;   // patch inverse-search iterations per scale
  int dis_refinement_iterations = 5;  // variational refinement iterations per scale (0 = none)
  // Callers with a previous pair (the scene-flow stage, largeMotionEpe) pass its flow
  // extrapolated (extrapolate_flow.h) as the initial flow: DIS tries it at every patch and scale
  // beside its own coarse-to-fine estimate. DIS back ends only (others ignore it). Chosen
  // leave-one-out, on by default since it is not worse end to end (docs/flow.md).
  bool temporal_prior = true;
  // With forward_backward: the forward flow's inconsistent pixels on the (dilated) mask are
  // interpolated from the consistent ones (fill_inconsistent_flow.h); the confidence stays that
  // of the flow before the fill, so filled pixels are not measured downstream. Their use is the
  // published flow and the next pair's prior.
  bool fb_fill = false;
  double fb_fill_min_fraction = 0.3;  // fill only where at least this share of the mask is consistent
  double fb_fill_scale = 1.0;         // the fill's interpolation on the image resized by this, (0, 1]
  std::string validate() const;    // empty when usable, else the reason
};

// Names accepted by FlowParams::method: dis_ultrafast, dis_fast, dis_medium, dis_fine, dis_vr,
// dis (the dis_* fields), sparse_to_dense (cv::optflow's PyrLK on a grid + edge-aware interpolation),
// rlof (cv::optflow dense RLOF), deepflow, tvl1, farneback.
std::vector<std::string> flowMethods();

struct FlowResult {
  cv::Mat flow;        // CV_32FC2, pixels, prev -> next
  cv::Mat backward;    // CV_32FC2, next -> prev (empty without forward_backward)
  cv::Mat confidence;  // CV_32FC1 in [0,1] per prev pixel (1 everywhere without forward_backward)
  double milliseconds = 0.0;  // wall time of the whole call
};

// Flow from `prev` to `next` (CV_8UC3 RGB/BGR or CV_8UC1, same size). Masks are CV_8UC1
// (nonzero = foreground) or empty (= everything foreground). An empty foreground in both masks
// in "fill" mode gives zero flow with zero confidence. Throws std::invalid_argument for
// mismatched sizes/types or invalid params (callers validate first). `initial` (CV_32FC2 of the
// image size, or empty) is the DIS back ends' initial prev -> next flow; the backward flow starts
// from its reverse (not from the forward result, so that the two stay independent).
FlowResult computeFlow(const cv::Mat& prev, const cv::Mat& next, const cv::Mat& mask_prev,
                       const cv::Mat& mask_next, const FlowParams& params, const cv::Mat& initial = cv::Mat());

// Raw back end on grey images (CV_8UC1), no masks, no confidence; `initial` as above.
cv::Mat computeRawFlow(const cv::Mat& prev_gray, const cv::Mat& next_gray, const FlowParams& params,
                       const cv::Mat& initial = cv::Mat());

// The DIS back ends (the ones that take an initial flow).
bool isDisMethod(const std::string& method);

// Forward-backward error e(x) = |f(x) + b(x + f(x))| (pixels, bilinear lookup of b; +inf
// where x + f(x) leaves the image), as CV_32FC1.
cv::Mat forwardBackwardError(const cv::Mat& forward, const cv::Mat& backward);

// Confidence exp(-e^2/(2 sigma^2)), zero where e > max_error.
cv::Mat confidenceFromError(const cv::Mat& fb_error, double sigma, double max_error);

// Bilinear sample of a CV_32FC2 / CV_32FC1 image at (x, y); false outside or when a used
// neighbour is not finite.
bool sampleBilinear(const cv::Mat& image, double x, double y, float* out);

}  // namespace flow
}  // namespace fiv
