// What only the nodelets read (queues, synchronisation, topics, markers, files), one struct per
// nodelet beside its stage's Params, described the same way (common/param_list.h). The keys
// are in config/<stage>.yaml next to the stage's.
#pragma once

#include "fluid_in_video/common/param_list.h"

#include <string>

namespace fiv {

struct SegmentationNodeOptions {
  int queue_size = 10;                 // synchroniser queue (pairs)
  bool approximate_sync = false;       // a pair has identical stamps
  std::string background_cache_dir;    // "" = this run's ROS log folder (background_record.h)
};
void describe(SegmentationNodeOptions* o, ParamList* list);

struct StereoNodeOptions {
  int queue_size = 50;                 // subscriber + synchroniser queue (pairs): the background stereo blocks for seconds
  bool approximate_sync = false;
  bool publish_markers = true;         // markers/stereo
  std::string background_cache_dir;
};
void describe(StereoNodeOptions* o, ParamList* list);

struct SceneFlowNodeOptions {
  int queue_size = 60;                 // synchroniser queue (pairs)
  double flush_timeout = 1.0;          // s (wall), forward mode: the last frame flushed unmeasured after this
  int marker_stride = 10;              // every n-th measured vertex gets an arrow
  double marker_scale = 0.1;           // s: arrow length = velocity * scale
};
void describe(SceneFlowNodeOptions* o, ParamList* list);

struct CompletionNodeOptions {
  std::string input = "scene_flow";    // scene_flow | visible_mesh | points | implicit
  int queue_size = 60;                 // synchroniser queue (frames)
  int marker_stride = 20;
  double marker_scale = 0.2;           // s
  std::string implicit_topic = "object_field";   // input implicit: the VoxelGrid topic
};
void describe(CompletionNodeOptions* o, ParamList* list);

struct VisualHullNodeOptions {
  std::string world_frame = "fiv_world";  // tf frame of the output mesh (z up)
  std::string camera_namespace;        // where <camera>/image_raw live: "" = the nodelet's namespace, "/" = the root
  int max_pending = 20;                // stamps waiting for all cameras before the oldest is dropped
  int marker_stride = 20;
  double marker_scale = 0.2;           // s
};
void describe(VisualHullNodeOptions* o, ParamList* list);

struct FluidNodeOptions {
  std::string surface_frame;           // frame of fluid/surface; "" = the object mesh's
  std::string output_dir;              // .vdb (+ .ply) per frame there when set
  double tf_timeout = 0.5;             // s
  int queue_size = 30;                 // object meshes buffered (offline: every one is simulated)
};
void describe(FluidNodeOptions* o, ParamList* list);

struct CompositorNodeOptions {
  std::string camera_frame = "stereo_left_optical";  // when camera_info has no frame_id
  bool wait_for_fluid = true;          // a frame waits for the fluid volume with its stamp (once it has delivered)
  bool wait_for_depth = true;          // ... and for the depth with its stamp
  double sync_timeout = 5.0;           // s (wall) longest wait
  int queue_size = 10;
  // Stages at the head of the chain (space-separated): a frame one of them reports dropped on
  // fiv/stats gets no depth and no fluid, so it stops waiting at once.
  std::string chain_stages = "segmentation stereo stereo_sgbm";
};
void describe(CompositorNodeOptions* o, ParamList* list);

// The stock stereo_image_proc/disparity nodelet's own keys in config/sgbm.yaml.
struct SgbmNodeOptions {
  int queue_size = 10;
};
void describe(SgbmNodeOptions* o, ParamList* list);

}  // namespace fiv
