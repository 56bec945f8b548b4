// Visual-hull stage (paper §7 "other inputs"): N calibrated cameras -> one foreground segmenter
// per camera (the segmentation core, segmentation/segmenter.h: background_cut or mog2, learned
// on the empty frames) -> voxel carving (visual_hull.h: a coarse pass over the box of the camera
// centres finds the object, a fine pass carves around it) -> closed mesh in the world frame, with
// velocities (hull_velocity.h: per-camera optic flow back to the previous frame and its hull,
// dt < 0; velocity completion for the rest; visible = measured).
//
//   VisualHullStage stage(params);
//   VisualHullOutput out = stage.process({stamp, images, cameras});
//
// Policies over time (owned here, the same for every front end):
//  - Background: the frames stamped within the first `background_frames` frames of the
//    sequence (background_period.h, by stamp) train the segmenters (status kBackground, no mesh).
//    The models are built when all arrived, or at the first later frame from those received (a
//    warning when fewer). When they cannot be built, every later frame is dropped until reset().
//  - No foreground in any camera: no object (an empty mesh, status ok; the shape and velocity
//    history forgotten).
//  - Bad input after the background period (a camera's image or calibration unusable, its
//    silhouette empty while others see the object, a hull carved to nothing): dropped with the
//    reason; the previous hull is kept (its positions and velocities, visible = 0) while it is at
//    most max_hold_gap old, else an empty mesh. The velocity history stays with the last good frame.
//  - Velocities: zero on the first frame and after a gap above max_velocity_gap.
#pragma once

#include "fluid_in_video/common/background_period.h"
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/completion/hull_velocity.h"
#include "fluid_in_video/completion/visual_hull.h"
#include "fluid_in_video/segmentation/segmenter.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace completion {

struct VisualHullStageParams {
  std::vector<std::string> cameras = {"cam1", "cam2", "cam3", "cam4"};  // names, in the input's order
  BackgroundPeriodParams background = {30, 0.0, 0.0};  // background_frames, frame_period, background_duration
  std::string backend = "background_cut";  // silhouettes: background_cut | mog2 (segmenter.h)
  segmentation::BackgroundCutParams bc;
  segmentation::Mog2Params mog2;
  int min_area = 400;              // px: smaller silhouette components dropped
  double voxel_size = 0.03;        // m, fine pass
  double coarse_voxel_size = 0.08; // m, coarse pass
  double margin = 0.2;             // m around the coarse result
  double floor_z = 0.0;            // m, lowest world z carved (floor shadows would extend the hull below it)
  int max_misses = 0;              // cameras allowed to see background at an occupied voxel
  bool estimate_velocities = true;
  double max_velocity_gap = 1.0;   // s: a larger gap to the previous frame gives zero velocities
  double max_hold_gap = 1.0;       // s: a bad frame keeps the previous shape while it is at most this old
  HullVelocityParams velocity;     // defaults (not listed as keys)
  std::string validate() const;
};

// Keys: cameras, background_frames, frame_period, background_duration, backend, bc_*, mog2_*,
// min_area, voxel_size, coarse_voxel_size, margin, floor_z, max_misses, estimate_velocities,
// max_velocity_gap, max_hold_gap.
void describe(VisualHullStageParams* p, ParamList* list);

struct VisualHullInput {
  double stamp = 0.0;                     // s
  std::vector<cv::Mat> images;            // CV_8UC3 RGB per camera (params.cameras order); empty = unusable
  std::vector<CalibratedCamera> cameras;  // world -> camera; width 0 = unusable
  std::vector<std::string> errors;        // per camera: why its image or calibration is unusable ("" = fine)
};

struct VisualHullOutput : StageReport {
  Mesh mesh;                         // world frame: closed, normals, velocities, visible; empty = no object
  bool held = false;                 // the previous hull, kept for a dropped frame
  bool background_period = false;    // a frame of the empty scene (also when dropped): no mesh to publish
  std::vector<cv::Mat> silhouettes;  // CV_8UC1 per camera (255 = foreground), when segmented
};

class VisualHullStage {
 public:
  explicit VisualHullStage(const VisualHullStageParams& params = VisualHullStageParams());
  const VisualHullStageParams& params() const { return params_; }

  VisualHullOutput process(const VisualHullInput& in);
  // Another stamp of the sequence (a camera_info): sharpens the frame period. Thread-safe.
  void observeStamp(double stamp) { stamps_.push(stamp); }
  // Carving, velocity and hold values apply at the next frame; the cameras, the background
  // period and the segmenters are fixed once started (refused: the reason).
  std::string updateParams(const VisualHullStageParams& params);
  void reset();

 private:
  void finishBackground(double t, VisualHullOutput* out);
  void fail(double t, const std::string& why, VisualHullOutput* out);
  void velocities(double t, const std::vector<CalibratedCamera>& cams, const std::vector<cv::Mat>& images,
                  const std::vector<cv::Mat>& masks, VisualHullResult* hull, VisualHullOutput* out);

  VisualHullStageParams params_;
  BackgroundPeriod period_;
  CameraStampInbox stamps_;
  std::vector<std::unique_ptr<segmentation::Segmenter>> segmenters_;
  bool failed_ = false;              // the models could not be built: every frame dropped
  bool have_last_ = false;           // the last hull, kept for bad frames
  double last_stamp_ = 0.0;
  Mesh last_mesh_;
  bool have_prev_ = false;           // the previous good frame, for velocities
  double prev_stamp_ = 0.0;
  std::vector<cv::Mat> prev_images_, prev_masks_;
  VoxelGrid prev_occupancy_;
};

}  // namespace completion
}  // namespace fiv
