// Partial scene flow stage (paper §4.1): optical flow per camera on the segmented images
// (optical_flow.h), lifted to 3D velocities of the visible mesh with the depth maps
// (scene_flow.h).
//
//   SceneFlowStage stage(params);
//   SceneFlowOutput out = stage.process(in);   // in: one frame's images, masks, depth, mesh
//
// Velocity difference (params.difference):
//   "backward" (default): frame t comes out of its own process() call, with velocities from the
//     t -> t-1 flow and the depth of t-1 (dt < 0). No latency.
//   "forward": frame t comes out of the next call (t+1 arrived), velocities from t -> t+1; the
//     last frame comes out of flush().
// Policies over time: a stamp not after the previous one, or more than max_frame_gap after it,
// starts a new sequence; the first frame of a sequence (and a frame whose predecessor was
// unusable) comes out unmeasured: every vertex velocity zero, visible = 0 (status kOk, with a
// note). An unusable input frame (in.error set, size mismatch) also comes out unmeasured.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace fiv {
namespace flow {

struct SceneFlowStageParams {
  FlowParams flow;
  SceneFlowParams scene;
  std::string difference = "backward";  // backward (no latency) | forward (one frame latency)
  double max_frame_gap = 1.0;           // s: a larger stamp gap starts a new sequence
  std::string validate() const;
};

// Keys: flow_method, mask_mode, mask_dilate, weight_radius, fb_sigma, fb_max_error,
// vr_iterations, temporal_prior, use_left ... max_speed, difference, max_frame_gap.
void describe(SceneFlowStageParams* p, ParamList* list);

struct SceneFlowInput {
  double stamp = 0.0;                // s
  cv::Mat left, right;               // 8-bit, grey or colour (the same for both)
  cv::Mat left_mask, right_mask;     // CV_8UC1
  cv::Mat depth;                     // CV_32FC1 m, left reference
  Mesh mesh;                         // visible mesh of this frame (left camera frame)
  StereoCamera camera;
  std::string error;                 // non-empty: the inputs are unusable (why); the mesh comes out unmeasured
};

struct SceneFlowOutput : StageReport {
  bool emitted = false;     // a frame came out (forward mode: not on the first call)
  double stamp = 0.0;       // s, of the frame that came out
  Mesh mesh;                // its visible mesh, velocities (m/s), visible = measured
  bool measured = false;    // velocities were computed (false: all zero, unmeasured)
  SceneFlowStats stats;
  // The t -> t+1 optical flows (CV_32FC2 px) of the earlier frame of the pair, stamped flow_stamp;
  // empty when no pair was measured.
  cv::Mat left_flow, right_flow;
  double flow_stamp = 0.0;
};

class SceneFlowStage {
 public:
  explicit SceneFlowStage(const SceneFlowStageParams& params = SceneFlowStageParams());
  const SceneFlowStageParams& params() const { return params_; }

  SceneFlowOutput process(const SceneFlowInput& in);
  // Forward mode: the pending last frame, unmeasured (end of the input); nothing otherwise.
  SceneFlowOutput flush(const std::string& why);
  // Empty, or why refused; the difference mode is fixed at start.
  std::string updateParams(const SceneFlowStageParams& params);
  void reset();
  bool pending() const;  // forward mode: a frame waits for its successor

 private:
  struct Frame;
  void measure(const Frame& a, const Frame& b, bool earlier_is_b, SceneFlowOutput* out, Frame* later) const;
  static void unmeasured(const Frame& f, const std::string& why, SceneFlowOutput* out);

  SceneFlowStageParams params_;
  std::shared_ptr<Frame> prev_;     // the last frame received
  std::shared_ptr<Frame> pending_;  // forward mode: waiting for its successor
};

}  // namespace flow
}  // namespace fiv
