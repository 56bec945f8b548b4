// Closed object meshes over time (paper §3.4 + §4.2 + §4.3): the completion stage's state.
//
// First frame: screened Poisson completion of the stereo points plus the silhouette's
// viewing-line points. Each later frame (shape prediction, §4.3): the previous closed mesh is
// advected by its completed velocities to the new stamp, its vertices join the new stereo points
// (stereo wins: a predicted vertex that the left camera would see in front of, or at, a stereo
// depth is dropped), completion runs again, the implicit function is carved by the silhouettes
// of both cameras (nodes projecting onto background are set outside, so the mesh stays closed),
// and velocity completion runs on the new mesh with the scene-flow velocities of the visible
// vertices (nearest scene-flow vertex within a radius) as measured values.
// Several separate objects come out as several connected components of one mesh.
// Frames whose stereo is missing or far from the prediction publish the prediction instead.
// Optional volume preservation (beyond the paper, §8): the iso-value is moved so that the
// enclosed volume stays within a tolerance of the first frame's.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/completion/surface_completion.h"
#include "fluid_in_video/completion/velocity_completion.h"

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace completion {

struct ShapePredictionParams {
  ViewingLineParams viewing_lines;
  PoissonParams poisson;
  VelocityCompletionParams velocity;
  bool use_prediction = true;              // false: every frame completed from its own stereo only
  bool carve = true;                       // carve by the left and right silhouettes
  bool viewing_lines_every_frame = false;  // also add viewing-line points when a prediction exists
  bool symmetry_every_frame = true;        // central-symmetry points (viewing_lines.symmetry_prior) every frame, not only the first
  double predicted_weight = 0.5;           // weight of an advected vertex relative to a stereo point
  double stereo_override_depth = 0.03;     // m: a predicted vertex closer than stereo depth + this is replaced by stereo
  int stereo_override_px = 2;              // pixels: window around a predicted vertex's pixel searched for stereo
  double velocity_match_radius = 0.02;     // m: a vertex takes the velocity of the nearest measured scene-flow vertex within this
  double visible_radius = 0.02;            // m: a vertex within this of a stereo point is flagged visible
  std::size_t min_stereo_points = 50;      // fewer: stereo "missing" for this frame
  double max_prediction_distance = 0.08;   // m: median stereo-to-prediction distance above this: stereo "far", prediction published
  std::size_t min_component_vertices = 30; // smaller connected components of the result are dropped (noise blobs)
  bool preserve_volume = false;            // keep the enclosed volume near the first frame's
  double volume_tolerance = 0.02;          // relative: iso-value moved only when the volume is off by more
  std::string validate() const;
};

struct CompletionFrame {
  double stamp = 0.0;          // seconds
  StereoCamera camera;         // rectified pair, left frame
  OrientedPoints stereo;       // visible surface points + outward normals (left frame)
  Mesh scene_flow;             // vertices with velocities; visible = velocity measured (may be empty)
  cv::Mat left_mask, right_mask;  // CV_8UC1, 255 = foreground (right may be empty)
};

struct CompletionOutput {
  Mesh mesh;                          // closed, outward, normals, velocities, visible flags
  bool predicted_only = false;        // stereo missing / far: this is the advected previous shape
  bool used_prediction = false;       // advected vertices took part in the completion
  std::size_t stereo_points = 0, viewing_line_points = 0, predicted_points = 0, symmetry_points = 0;
  long carved_nodes = 0;
  double volume = 0.0;                // m^3 enclosed
  double iso = 0.0;
  int poisson_iterations = 0;
  VelocityCompletionResult velocity;  // stats of the velocity completion (velocities moved to mesh)
  std::size_t measured_vertices = 0;  // vertices with a scene-flow velocity
  std::string note;                   // what happened, for the log (prediction used, carving skipped ...)
  std::string error;                  // non-empty: nothing usable; mesh empty (the caller keeps the previous)
  double ms_total = 0.0, ms_poisson = 0.0, ms_velocity = 0.0;
};

class ShapePredictor {
 public:
  explicit ShapePredictor(const ShapePredictionParams& params = ShapePredictionParams());
  void setParams(const ShapePredictionParams& params) { params_ = params; }
  const ShapePredictionParams& params() const { return params_; }
  // One frame. On error the state is kept (the previous shape stays the prediction source).
  CompletionOutput process(const CompletionFrame& frame);
  void reset();
  bool hasPrevious() const { return has_previous_; }
  const Mesh& previous() const { return previous_; }

 private:
  ShapePredictionParams params_;
  bool has_previous_ = false;
  Mesh previous_;            // last published mesh, with velocities
  double previous_stamp_ = 0.0;
  double reference_volume_ = 0.0;
};

}  // namespace completion
}  // namespace fiv
