// Scene-flow and boundary-flow scoring against the synthetic ground truth
// (fiv::synthetic::SceneRenderer). Shared by the fiv_eval_scene_flow CLI and the accuracy test.
//
// The visible mesh of each frame is built from the ground-truth left depth on the ground-truth
// left mask (a vertex at every vertex_stride-th foreground pixel centre), so the score isolates
// the flow + lifting of §4.1 from stereo errors. Ground-truth velocity of a vertex: the
// renderer's left_velocity at its pixel.
#pragma once

#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"
#include "fluid_in_video/synthetic/scene.h"

#include <map>
#include <string>
#include <vector>

namespace fiv {
namespace flow {

struct SyntheticEvalOptions {
  synthetic::SceneParams scene;   // renderer parameters (scene name, size, frames, speed, ...)
  FlowParams flow;                // back end and mask mode used for the scene flow
  SceneFlowParams scene_flow;
  int vertex_stride = 2;          // pixels between vertices of the visible mesh
  int frame_step = 1;             // evaluate every n-th object frame
  double disparity_noise = 0.0;   // pixels: Gaussian noise added to the GT disparity of every depth map used
                                  // (vertex positions and depth of b), to mimic stereo errors
  int boundary_band = 3;          // pixels: boundary EPE over foreground pixels this close to the mask boundary
  std::vector<std::string> mask_modes = {"none", "fill", "weight"};  // compared at the boundary
};

struct VelocityScore {
  double median_error = 0;   // m/s over measured vertices
  double mean_error = 0;     // m/s
  double p99_error = 0, max_error = 0;  // m/s: the gross outliers (a wrong surface at the other frame)
  double median_relative = 0;  // median |v - v_gt| / |v_gt| over measured vertices with |v_gt| > 0.05 m/s
  double measured_fraction = 0;  // measured / vertices
  long measured = 0, vertices = 0;
};

struct SyntheticEvalResult {
  double peak_speed = 0;                        // m/s, max ground-truth vertex speed of the object meshes
  int frames = 0;                               // frames evaluated
  VelocityScore forward, backward;              // t->t+1 and t->t-1 differences (mask mode of options.flow)
  std::map<std::string, double> boundary_epe;   // mask mode -> left flow EPE (px) in the boundary band
  std::map<std::string, double> boundary_epe_weighted;  // same, confidence-weighted
  std::map<std::string, double> interior_epe;   // mask mode -> left flow EPE (px) on the rest of the foreground
  double flow_ms = 0;                           // mean computeFlow time (ms) per camera and frame pair
};

SyntheticEvalResult evaluateSyntheticSceneFlow(const SyntheticEvalOptions& options);

// A left-camera pair of a synthetic scene (the middle of a 12-frame sequence) with the motion
// sped up so that the 99th percentile of the objects' flow is p99_flow pixels: the images, the
// ground-truth masks and the exact flow on the object pixels (elsewhere unknown, 1e10 as in .flo).
// `history`: the kLargeMotionHistory frames before prev at the same speed (oldest first), for
// the temporal prior.
constexpr int kLargeMotionHistory = 3;
struct LargeMotionPair {
  std::string name;            // "scene@speed"
  double speed = 1, p99 = 0, max_flow = 0;  // speed factor; 99th percentile and largest object flow (px)
  cv::Mat prev, next, mask_prev, mask_next, truth;
  std::vector<cv::Mat> history, history_masks;
};
LargeMotionPair largeMotionPair(const std::string& scene, double p99_flow);

// EPE (px) of the flow as the pipeline computes it (computeFlow with the ground-truth masks,
// mask_mode fill, the backward flow only where params.fb_fill needs it) over the pair's object pixels. With params.temporal_prior the
// history's pairs are run first, as the scene-flow stage runs a sequence: the oldest without a
// prior, each later one from the previous flow extrapolated (extrapolate_flow.h).
double largeMotionEpe(const LargeMotionPair& pair, const FlowParams& params);

}  // namespace flow
}  // namespace fiv
