// Segmentation stage (paper §3.1-3.2): one foreground segmenter per camera (the cameras are not
// photometrically calibrated), back end "background_cut" (default) or "mog2" (segmenter.h).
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
//  - Failure: when the model cannot be built, the stage never learns it again from the
//    following pairs (they are foreground): every later pair is dropped until reset().
//  - Restore: with setBackgroundStore(prefix, record), the background pairs are saved under
//    `prefix` once the model is built (output.record_written); a stage whose first pair is past
//    record.end restores the model from record.path instead (a respawned node mid-sequence).
//  - Live parameters: updateParams() (tuning values only; backend and the background period are
//    fixed) rebuilds both segmenters from the kept background pairs at the next pair.
// Degenerate input: empty or differently sized images are dropped with the reason.
#pragma once

#include "fluid_in_video/common/background_period.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/segmentation/segmenter.h"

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
  BackgroundCutParams bc;
  Mog2Params mog2;
  std::string validate() const;
};

// Keys: backend, background_frames, frame_period, background_duration, restore_background,
// bc_* (Background Cut), mog2_* (MOG2).
void describe(SegmentationStageParams* p, ParamList* list);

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
  bool ready() const { return left_ != nullptr; }

 private:
  bool buildModels(std::string* err);
  void finishBackground(double t, SegmentationOutput* out);
  void restoreBackground(double t, SegmentationOutput* out);
  bool saveBackground(BackgroundRecord* record, std::string* err) const;

  SegmentationStageParams params_;
  BackgroundPeriod period_;
  CameraStampInbox stamps_;
  std::vector<cv::Mat> bg_left_, bg_right_;  // the background pairs (rgb8), kept for rebuilds
  double last_background_stamp_ = 0.0;
  std::unique_ptr<Segmenter> left_, right_;
  bool rebuild_ = false;
  std::string store_prefix_;
  BackgroundRecord saved_;
};

}  // namespace segmentation
}  // namespace fiv
