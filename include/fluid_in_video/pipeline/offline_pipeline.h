// The offline pipeline: the six stages composed for a recorded sequence (fiv_batch), the same
// stage objects the nodelets call, the same order and policies, without ROS:
//
//   segmentation -> stereo -> scene_flow (backward) -> completion -> fluid -> compositor
//
//   OfflinePipeline pipe(params, world_from_camera, options, [](FrameResult&& r) { write(r); });
//   for (each rectified pair) pipe.push(frame);   // blocks while the pipeline is full
//   pipe.finish();                                // waits for the last frame
//
// Threads (options.threads): each stage runs on its own thread, frame k+1 in segmentation
// while frame k is in the fluid; bounded queues between them; every frame goes through every
// stage in order, none is dropped or reordered, and the results are the same as the one-thread
// run (each stage sees the same frames in the same order). The sink is called in frame order,
// from the compositor's thread (or the caller's when options.threads is false).
//
// What passes between stages per frame is what the ROS topics carry: masks, disparity, depth,
// visible mesh, scene-flow mesh, object mesh, fluid grid; the background geometry goes from the
// stereo stage to the fluid and the compositor inside the frame (the latched topics in ROS).
// A stage that drops a frame (no mask, no disparity) stops it there, as the exact-time
// synchronisers downstream never fire for it in ROS; the compositor still renders that frame
// with the newest fluid. The fluid runs in the world frame (world_from_camera, /tf_static).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/completion/completion_stage.h"
#include "fluid_in_video/flow/scene_flow_stage.h"
#include "fluid_in_video/fluid/fluid_stage.h"
#include "fluid_in_video/render/compositor_stage.h"
#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "fluid_in_video/stereo/stereo_stage.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace pipeline {

struct PipelineParams {
  segmentation::SegmentationStageParams segmentation;
  stereo::StereoStageParams stereo;
  flow::SceneFlowStageParams scene_flow;
  completion::CompletionStageParams completion;
  fluid::FluidStageParams fluid;
  render::CompositorStageParams compositor;
  std::string validate() const;  // each stage's, and what this pipeline supports
};

struct PipelineOptions {
  bool threads = true;       // one thread per stage
  int queue_frames = 2;      // frames waiting between two stages at most
  // false: the input has no world frame (world_from_camera is ignored): it is estimated from the
  // background's floor plane once the stereo stage has its background (decideWorldFrame, one
  // note on that frame's fluid record); until then, and for good when no floor is found (an
  // error note naming the frame), the fluid does not run and the frames get no fluid.
  bool world_given = true;
  std::string how_to_give_world = "a fiv_world -> stereo_left_optical transform in the bag's /tf_static";
  bool fluid_surface = false;  // the fluid also meshes the liquid's surface (FrameResult::fluid_surface)
};

// One rectified stereo pair in.
struct PipelineFrame {
  double stamp = 0.0;          // s
  cv::Mat left, right;         // CV_8UC3 RGB, rectified
  StereoCamera camera;
  std::string error;           // non-empty: unusable input (why); every stage drops it, the video gets `left` (or black)
};

// What one stage did with one frame.
struct StageRecord {
  std::string stage;           // segmentation, stereo, scene_flow, completion, fluid, compositor
  StageStatus status = StageStatus::kOk;
  bool ran = false;            // false: not reached (an earlier stage dropped the frame)
  std::string reason;
  std::vector<StageNote> notes;
  double ms = 0.0;             // wall time in the stage
  double cpu_ms = 0.0;         // the process's CPU time meanwhile (all its threads: only the stage's own with threads off)
};

struct FrameResult {
  double stamp = 0.0;
  std::size_t index = 0;       // frame number, from 0
  cv::Mat composite;           // CV_8UC3 RGB, always set
  cv::Mat1b left_mask;         // empty when segmentation dropped the frame
  cv::Mat1f disparity;         // empty when stereo did not run
  Mesh object_mesh;            // the completion's mesh (camera frame); empty when none
  bool have_object = false;    // completion ran and completed the frame
  cv::Mat left;                // the input left image (CV_8UC3 RGB, rectified)
  StereoCamera camera;         // its camera
  bool have_world = false;     // world_from_camera is known at this frame (given, or estimated by now)
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::shared_ptr<const VoxelGrid> fluid_volume;  // the fluid after this frame (world frame); null: it did not step
  Mesh fluid_surface;          // the liquid's surface (world frame) with options.fluid_surface; empty for smoke
  std::vector<StageRecord> stages;  // in pipeline order
};

using FrameSink = std::function<void(FrameResult&&)>;

class OfflinePipeline {
 public:
  // The stages are built here (the compositor opens its EGL display).
  OfflinePipeline(const PipelineParams& params, const Eigen::Isometry3d& world_from_camera,
                  const PipelineOptions& options, FrameSink sink);
  ~OfflinePipeline();  // finish()es
  OfflinePipeline(const OfflinePipeline&) = delete;
  OfflinePipeline& operator=(const OfflinePipeline&) = delete;

  // Empty when every stage is usable, else why (the fluid's scene, ...): push() then still
  // passes frames through, each stage dropping them with that reason.
  std::string error() const;
  std::string compositorBackend() const;  // "" = no EGL display (frames pass through, counted dropped)
  const std::string& compositorError() const;

  void push(PipelineFrame frame);
  void finish();  // no more frames: waits until the sink has had every one

  static const std::vector<std::string>& stageNames();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pipeline
}  // namespace fiv
