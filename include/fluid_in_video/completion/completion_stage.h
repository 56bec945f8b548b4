// Completion stage (paper §3.4 surface completion, §4.2 velocity completion, §4.3 shape
// prediction): closed object meshes with a velocity at every vertex, one per frame
// (shape_prediction.h), or from an implicit field (implicit_input.h).
//
//   CompletionStage stage(params);
//   CompletionOutput out = stage.process(in);   // in: visible mesh / points, masks, camera
//
// Policies over time: a stamp jump back, or a gap above max_frame_gap since the last completed
// frame, restarts from stereo only (the prediction is dropped). Unusable geometry (in.error) is
// completed from the prediction alone when there is one. A frame with nothing in view (no
// foreground in the masks, no points, no shape to predict: the background frames) gives an empty
// mesh, status ok, said once. Any other frame that cannot be completed is
// dropped with the reason and an empty mesh ("no object this frame": the front ends still
// publish it, so that nothing downstream waits for it).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/completion/implicit_input.h"
#include "fluid_in_video/completion/shape_prediction.h"

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace completion {

struct CompletionStageParams {
  ShapePredictionParams core;
  ImplicitParams implicit;     // input from a field (processField)
  double max_frame_gap = 2.0;  // s: a larger stamp gap (or a jump back) restarts from stereo only
  std::string validate() const;
};

// Keys: max_frame_gap, Poisson (resolution ... min_points), viewing_line_*, crease_*,
// symmetry_*, prediction (use_prediction ... volume_tolerance), velocity_*, implicit_*.
void describe(CompletionStageParams* p, ParamList* list);

struct CompletionInput {
  double stamp = 0.0;           // s
  StereoCamera camera;
  Mesh geometry;                // visible mesh (normals computed when absent; velocities = scene flow), or
  OrientedPoints points;        // oriented points (used when geometry is empty)
  cv::Mat left_mask, right_mask;  // CV_8UC1 (right may be empty)
  std::string error;            // non-empty: the geometry is unusable (why)
};

struct CompletionStageOutput : StageReport {
  Mesh mesh;                    // closed, outward, velocities, visible flags; empty when dropped
  CompletionOutput details;     // the core's statistics
};

class CompletionStage {
 public:
  explicit CompletionStage(const CompletionStageParams& params = CompletionStageParams());
  const CompletionStageParams& params() const { return params_; }

  CompletionStageOutput process(const CompletionInput& in);
  // Implicit input: an indicator or signed-distance field (no masks, no camera).
  CompletionStageOutput processField(const VoxelGrid& grid, double stamp);
  std::string updateParams(const CompletionStageParams& params);
  void reset();

 private:
  void setParams(const CompletionStageParams& params);
  CompletionStageParams params_;
  ShapePredictor predictor_;
  ImplicitCompleter implicit_;
  bool have_last_ = false;
  double last_stamp_ = 0.0;
  std::string predicting_reason_;  // why the last frame had no usable stereo ("" = it had)
  bool said_nothing_in_view_ = false;
};

}  // namespace completion
}  // namespace fiv
