#include "fiv_ros/node_options.h"

namespace fiv {

namespace {

const ParamList::Range kQueue{1, 100000};

}  // namespace

void describe(SegmentationNodeOptions* o, ParamList* l) {
  l->add("queue_size", &o->queue_size, "pairs", kQueue, "synchroniser queue");
  l->add("approximate_sync", &o->approximate_sync, "approximate-time pairing (a pair has identical stamps)");
  l->add("background_cache_dir", &o->background_cache_dir, {}, "where the background is saved, \"\" = the run's log folder");
}

void describe(StereoNodeOptions* o, ParamList* l) {
  l->add("queue_size", &o->queue_size, "pairs", kQueue, "subscriber and synchroniser queue");
  l->add("approximate_sync", &o->approximate_sync, "approximate-time pairing (graph cut only)");
  l->add("publish_markers", &o->publish_markers, "the visible mesh as an rviz marker");
  l->add("background_cache_dir", &o->background_cache_dir, {}, "where the background is saved, \"\" = the run's log folder");
}

void describe(SceneFlowNodeOptions* o, ParamList* l) {
  l->add("queue_size", &o->queue_size, "pairs", kQueue, "synchroniser queue");
  l->add("flush_timeout", &o->flush_timeout, "s", ParamList::Range{1e-3, 1e6},
         "forward difference: the last frame is flushed unmeasured after this (wall time)");
  l->add("marker_stride", &o->marker_stride, "", ParamList::atLeast(1), "every n-th measured vertex gets an arrow");
  l->add("marker_scale", &o->marker_scale, "s", ParamList::atLeast(0), "arrow length = velocity * this");
}

void describe(CompletionNodeOptions* o, ParamList* l) {
  l->add("input", &o->input, {"scene_flow", "visible_mesh", "points", "implicit"}, "geometry input topic");
  l->add("queue_size", &o->queue_size, "frames", kQueue, "synchroniser queue");
  l->add("marker_stride", &o->marker_stride, "", ParamList::atLeast(1), "every n-th vertex gets a velocity arrow");
  l->add("marker_scale", &o->marker_scale, "s", ParamList::atLeast(0), "arrow length = velocity * this");
  l->add("implicit_topic", &o->implicit_topic, {}, "input implicit: the fluid_in_video/VoxelGrid topic");
}

void describe(VisualHullNodeOptions* o, ParamList* l) {
  l->add("world_frame", &o->world_frame, {}, "tf frame of the output mesh (z up)");
  l->add("camera_namespace", &o->camera_namespace, {},
         "namespace of the <camera>/image_raw and camera_info topics: \"\" = the nodelet's, / = the root");
  l->add("max_pending", &o->max_pending, "stamps", kQueue, "stamps waiting for all cameras before the oldest is dropped");
  l->add("marker_stride", &o->marker_stride, "", ParamList::atLeast(1), "every n-th vertex gets a velocity arrow");
  l->add("marker_scale", &o->marker_scale, "s", ParamList::atLeast(0), "arrow length = velocity * this");
}

void describe(FluidNodeOptions* o, ParamList* l) {
  l->add("surface_frame", &o->surface_frame, {}, "frame of fluid/surface, \"\" = the object mesh's");
  l->add("output_dir", &o->output_dir, {}, "fluid_NNNNNN.vdb (+ .ply) per frame there when set");
  l->add("tf_timeout", &o->tf_timeout, "s", ParamList::atLeast(0), "wait for the world <- mesh transform");
  l->add("queue_size", &o->queue_size, "meshes", kQueue, "object meshes buffered");
}

void describe(CompositorNodeOptions* o, ParamList* l) {
  l->add("camera_frame", &o->camera_frame, {}, "used when camera_info has no frame_id");
  l->add("wait_for_fluid", &o->wait_for_fluid, "a frame waits for the fluid volume with its stamp");
  l->add("wait_for_depth", &o->wait_for_depth, "a frame waits for the depth with its stamp");
  l->add("sync_timeout", &o->sync_timeout, "s", ParamList::atLeast(0), "longest wait (wall), then older inputs");
  l->add("queue_size", &o->queue_size, "frames", kQueue, "subscriber queues");
  l->add("chain_stages", &o->chain_stages, {},
         "stages (space-separated) whose dropped frames get nothing downstream: no wait for them");
}

void describe(SgbmNodeOptions* o, ParamList* l) {
  l->add("queue_size", &o->queue_size, "pairs", kQueue, "stereo_image_proc/disparity's synchroniser queue");
}

}  // namespace fiv
