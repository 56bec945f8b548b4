// Segmentation stage (paper §3.1-3.2): one foreground segmenter per camera (the cameras are not
// photometrically calibrated), back end "background_cut" (default) or "mog2" (segmenter.h), over
// a StereoSegmenter (stereo_segmenter.h).
//
//   SegmentationStage stage(params);
//   SegmentationOutput out = stage.process({stamp, left_rgb, right_rgb});
//
// Policies over time (owned here, the same for every front end):
//  - Background (§3.1): the pairs stamped within the first `background_frames` frames of the
//    sequence (background_period.h: by header stamp, so pairs dropped in live mode are not
//    replaced by foreground pairs) train the models and get all-zero masks (status kBackground).
//    The model is built when `background_frames` of them arrived, or at the first later pair
//    from those received (a warning when fewer).
//  - Background geometry (§3.1, background_cut with use_geometry): when the model is built (also
//    restored or rebuilt), the graph-cut stereo (stereo/graph_cut_stereo.h, 0..geometry_max_disparity)
//    of the mean background pair is its disparity, computed once per background and given to the
//    StereoSegmenter: changed colour at the background's disparity (cast shadows, flicker) stays
//    background. When it cannot be computed, one warning and appearance only.
//  - Failure: when the model cannot be built, the stage never learns it again from the
//    following pairs (they are foreground): every later pair is dropped until reset().
//  - Restore: with setBackgroundStore(prefix, record), the background pairs are saved under
//    `prefix` once the model is built (output.record_written); a stage whose first pair is past
//    record.end and looks like record's input (its signature: the first background view)
//    restores the model from record.path instead (a respawned node mid-sequence); another
//    input learns its own.
//  - Live parameters: updateParams() (tuning values only; backend and the background period are
//    fixed) rebuilds both segmenters from the kept background pairs at the next pair.
// Degenerate input: empty or differently sized images are dropped with the reason.
#pragma once

#include "fluid_in_video/common/background_period.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/segmentation/stereo_segmenter.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace segmentation {

struct SegmentationStageParams {
  std::string backend = "background_cut";  // background_cut | mog2
  BackgroundPeriodParams background;       // background_frames, frame_period, background_duration
  bool restore_background = true;          // a stage started past its record's background restores it
  bool use_geometry = true;                // background_cut: the background's disparity as evidence (false = colour only)
  int geometry_max_disparity = 63;         // px: largest label of that stereo (the stereo stage's max_disparity)
  BackgroundCutParams bc;
  Mog2Params mog2;
  std::string validate() const;
};

// Keys: backend, background_frames, frame_period, background_duration, restore_background,
// use_geometry, geometry_max_disparity, bc_* (Background Cut), mog2_* (MOG2).
void describe(SegmentationStageParams* p, ParamList* list);
// The segmenters' keys (backend, bc_*, mog2_*), also the visual hull's (completion/visual_hull_stage.h).
void describeSegmenters(std::string* backend, BackgroundCutParams* bc, Mog2Params* mog2, ParamList* list);

struct SegmentationInput {
  double stamp = 0.0;  // s
  cv::Mat left, right;  // CV_8UC3 RGB, rectified
};

struct SegmentationOutput : StageReport {
  cv::Mat1b left_mask, right_mask;  // 255 = foreground; all zero on background pairs; empty when dropped
  bool background_built = false;    // the model was built (or restored) at this pair
  bool record_written = false;      // the background was saved: `record` is what to keep
  BackgroundRecord record;
};

class SegmentationStage {
 public:
  explicit SegmentationStage(const SegmentationStageParams& params = SegmentationStageParams());
  const SegmentationStageParams& params() const { return params_; }

  SegmentationOutput process(const SegmentationInput& in);
  // Another stamp of the sequence (camera_info of a dropped pair): sharpens the frame period.
  // Thread-safe; applied at the next process().
  void observeStamp(double stamp) { stamps_.push(stamp); }
  // Empty, or why refused (the previous values stay).
  std::string updateParams(const SegmentationStageParams& params);
  void reset();

  void setBackgroundStore(const std::string& prefix, const BackgroundRecord& saved);
  bool ready() const { return seg_ != nullptr; }
  // The background disparity in use (left view; empty without geometry).
  const cv::Mat1f& backgroundDisparity() const { return bg_disparity_; }

 private:
  bool buildModels(std::string* err, StageReport* out);
  bool backgroundGeometry(StageReport* out);
  void finishBackground(double t, SegmentationOutput* out);
  void restoreBackground(double t, SegmentationOutput* out);
  bool saveBackground(BackgroundRecord* record, std::string* err) const;

  SegmentationStageParams params_;
  BackgroundPeriod period_;
  CameraStampInbox stamps_;
  std::vector<cv::Mat> bg_left_, bg_right_;  // the background pairs (rgb8), kept for rebuilds
  double last_background_stamp_ = 0.0;
  std::unique_ptr<StereoSegmenter> seg_;
  cv::Mat1f bg_grey_;              // the left background pairs' mean grey image (view_correlation.h)
  cv::Mat1f bg_disparity_;         // of the kept background pairs, computed once for them
  int bg_disparity_max_ = -1;      // the geometry_max_disparity it was computed with
  bool geometry_failed_ = false;   // it could not be: logged once, appearance only
  bool rebuild_ = false;
  std::string store_prefix_;
  BackgroundRecord saved_;
};

}  // namespace segmentation
}  // namespace fiv
