#include "fluid_in_video/completion/completion_stage.h"

#include <cstdio>

namespace fiv {
namespace completion {

std::string CompletionStageParams::validate() const {
  std::string e = core.validate();
  if (!e.empty()) return e;
  e = implicit.validate();
  if (!e.empty()) return "implicit: " + e;
  if (!(max_frame_gap > 0)) return "max_frame_gap must be > 0 s";
  return std::string();
}

void describe(CompletionStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  const R nonneg = ParamList::atLeast(0.0);
  ShapePredictionParams& c = p->core;
  l->add("max_frame_gap", &p->max_frame_gap, "s", R{1e-6, 1e9},
         "a larger stamp gap (or a jump back) restarts from stereo only");
  PoissonParams& q = c.poisson;
  l->add("resolution", &q.resolution, "cells", R{8, 512}, "cells along the longest side of the solve domain");
  l->add("padding", &q.padding, "fraction", R{1e-6, 1e3}, "domain margin, fraction of the points' extent");
  l->add("hidden_depth", &q.hidden_depth, "fraction", nonneg, "extra domain depth behind the points");
  l->add("screening", &q.screening, "", nonneg, "screening weight alpha");
  l->add("cg_tolerance", &q.cg_tolerance, "", R{1e-15, 0.999999}, "relative CG residual per level");
  l->add("cg_max_iterations", &q.cg_max_iterations, "", ParamList::atLeast(1), "CG iterations per level");
  l->add("coarse_levels", &q.coarse_levels, "", R{0, 6}, "coarse-to-fine levels below the finest");
  l->add("min_points", &q.min_points, "", ParamList::atLeast(4), "fewer oriented points: error");
  ViewingLineParams& v = c.viewing_lines;
  l->add("viewing_line_step", &v.contour_step, "px", ParamList::atLeast(1), "pixels between sampled contour pixels");
  l->add("viewing_line_depth_fraction", &v.depth_fraction, "fraction", nonneg,
         "line length behind the contour, fraction of the local silhouette half-width");
  l->add("viewing_line_max_samples", &v.max_samples, "", ParamList::atLeast(1), "points per line at most");
  l->add("viewing_line_weight", &v.weight, "", nonneg, "relative to a stereo point");
  l->add("viewing_lines_every_frame", &c.viewing_lines_every_frame, "also when a prediction exists");
  l->add("crease_prior", &v.crease_prior, "hidden face at a right angle to a straight visible face (box edges)");
  l->add("crease_probe_fraction", &v.crease_probe_fraction, "fraction", R{1e-6, 0.499999},
         "probe distance inward, fraction of the local silhouette half-width");
  l->add("crease_max_bend_deg", &v.crease_max_bend_deg, "deg", nonneg, "median chord bend below this = a straight face");
  l->add("crease_min_angle_deg", &v.crease_min_angle_deg, "deg", R{0.0, 89.999}, "visible face at least this far off the ray");
  l->add("crease_length_factor", &v.crease_length_factor, "", R{1e-6, 1e6},
         "hidden face length, in units of the smooth viewing-line length");
  l->add("symmetry_prior", &v.symmetry_prior, "a point-symmetric silhouette's visible points reflected through the centre");
  l->add("symmetry_min_iou", &v.symmetry_min_iou, "", R{0.0, 1.0}, "silhouette IoU with its 180-degree rotation needed");
  l->add("symmetry_weight", &v.symmetry_weight, "", nonneg, "reflected point relative to a stereo point");
  l->add("symmetry_min_behind", &v.symmetry_min_behind, "m", nonneg,
         "a reflected point must lie this far behind the visible depth");
  l->add("symmetry_every_frame", &c.symmetry_every_frame, "also with a prediction (the hidden side does not drift)");
  l->add("use_prediction", &c.use_prediction, "shape prediction from the previous frame (§4.3)");
  l->add("carve", &c.carve, "carve by the left and right silhouettes");
  l->add("predicted_weight", &c.predicted_weight, "", nonneg, "advected vertex relative to a stereo point");
  l->add("stereo_override_depth", &c.stereo_override_depth, "m", nonneg,
         "predicted vertices in front of stereo depth + this are replaced by stereo");
  l->add("stereo_override_px", &c.stereo_override_px, "px", ParamList::atLeast(0),
         "stereo search window around a predicted vertex");
  l->add("visible_radius", &c.visible_radius, "m", R{1e-9, 1e3}, "vertices within this of a stereo point are visible");
  l->add("min_stereo_points", &c.min_stereo_points, "", ParamList::atLeast(0), "fewer: stereo missing, prediction published");
  l->add("max_prediction_distance", &c.max_prediction_distance, "m", R{1e-9, 1e3},
         "median stereo-to-prediction distance above this: prediction published");
  l->add("min_component_vertices", &c.min_component_vertices, "", ParamList::atLeast(0),
         "smaller components are dropped");
  l->add("preserve_volume", &c.preserve_volume, "keep the enclosed volume near the first frame's (paper §8)");
  l->add("volume_tolerance", &c.volume_tolerance, "fraction", nonneg, "relative volume error before correcting");
  l->add("velocity_match_radius", &c.velocity_match_radius, "m", R{1e-9, 1e3},
         "nearest measured scene-flow vertex within this gives the velocity");
  VelocityCompletionParams& w = c.velocity;
  l->add("velocity_laplacian_weight", &w.laplacian_weight, "", nonneg, "regulariser weight relative to rigidity");
  l->add("velocity_tolerance", &w.tolerance, "", R{1e-15, 0.999999}, "relative CG residual");
  l->add("velocity_max_iterations", &w.max_iterations, "", ParamList::atLeast(1), "CG iterations at most");
  ImplicitParams& i = p->implicit;
  l->add("implicit_convention", &i.convention, {"auto", "sdf", "indicator"},
         "field convention (auto: from the grid's quantity)");
  l->add("implicit_iso", &i.iso, "", ParamList::any(), "indicator level (sdf: 0)");
  l->add("implicit_icp_iterations", &i.icp_iterations, "", ParamList::atLeast(0),
         "rigid ICP iterations per component (velocities)");
  l->add("implicit_max_match_distance", &i.max_match_distance, "m", R{1e-9, 1e3},
         "ICP correspondences farther than this are ignored");
}

CompletionStage::CompletionStage(const CompletionStageParams& params) { setParams(params); }

void CompletionStage::setParams(const CompletionStageParams& params) {
  params_ = params;
  // One key each for both inputs.
  params_.implicit.min_component_vertices = params_.core.min_component_vertices;
  params_.implicit.max_frame_gap = params_.max_frame_gap;
  predictor_.setParams(params_.core);
  implicit_.setParams(params_.implicit);
}

std::string CompletionStage::updateParams(const CompletionStageParams& params) {
  const std::string e = params.validate();
  if (!e.empty()) return e;
  setParams(params);
  return std::string();
}

void CompletionStage::reset() {
  predictor_.reset();
  implicit_.reset();
  have_last_ = false;
  predicting_reason_.clear();
  said_nothing_in_view_ = false;
}

CompletionStageOutput CompletionStage::process(const CompletionInput& in) {
  CompletionStageOutput out;
  CompletionFrame frame;
  frame.camera = in.camera;
  frame.left_mask = in.left_mask;
  frame.right_mask = in.right_mask;
  frame.stamp = in.stamp;
  if (!in.error.empty()) {
    // Unusable geometry: the core sees no stereo points and gives the prediction if any.
    out.error(formatNote("frame %.3f: ", in.stamp) + in.error, true);
  } else if (!in.geometry.positions.empty()) {
    Mesh mesh = in.geometry;
    // A mesh without normals (a visible mesh from another stereo node): area-weighted ones,
    // oriented towards the camera by the core.
    if (!mesh.hasNormals()) computeVertexNormals(&mesh);
    frame.stereo.points = mesh.positions;
    frame.stereo.normals = mesh.normals;
    if (mesh.hasVelocities()) frame.scene_flow = std::move(mesh);
  } else {
    frame.stereo = in.points;
  }
  if (have_last_ && (in.stamp < last_stamp_ || in.stamp - last_stamp_ > params_.max_frame_gap)) {
    out.warn(formatNote("stamp jump %.3f -> %.3f s: restarting from stereo only", last_stamp_, in.stamp));
    predictor_.reset();
  }
  // Nothing in view (the background frames, an empty scene): no object, not a fault.
  const auto no_foreground = [](const cv::Mat& m) { return m.empty() || cv::countNonZero(m) == 0; };
  const bool nothing_in_view = in.error.empty() && frame.stereo.points.empty() && no_foreground(in.left_mask) &&
                               no_foreground(in.right_mask);
  out.details = predictor_.process(frame);
  const CompletionOutput& r = out.details;
  if (!r.error.empty() && nothing_in_view) {
    if (!said_nothing_in_view_)
      out.info(formatNote("frame %.3f: no object in view yet (no foreground, no stereo points): empty mesh", in.stamp));
    said_nothing_in_view_ = true;
    return out;
  }
  if (!r.error.empty()) {
    out.drop("not completed: " + r.error + (r.note.empty() ? "" : "; " + r.note));
    return out;
  }
  if (r.predicted_only) {
    // The first frame of a run without usable stereo, or of a new reason in such a run (e.g.
    // "stereo far from the prediction", then "stereo missing": the object left), is always
    // named; the rest are throttled.
    const std::string reason = r.note.substr(0, r.note.find('('));
    out.warn(formatNote("frame %.3f: ", in.stamp) + r.note, reason == predicting_reason_);
    predicting_reason_ = reason;
  } else {
    if (!r.note.empty()) out.debug(formatNote("frame %.3f: ", in.stamp) + r.note);
    predicting_reason_.clear();
  }
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%.3f: %zu vertices, %zu stereo + %zu viewing-line + %zu predicted points, %ld carved, %.1f L, %zu "
                "measured velocities, %.0f ms",
                in.stamp, r.mesh.numVertices(), r.stereo_points, r.viewing_line_points, r.predicted_points,
                r.carved_nodes, 1e3 * r.volume, r.measured_vertices, r.ms_total);
  out.debug(buf);
  have_last_ = true;
  last_stamp_ = in.stamp;
  out.mesh = r.mesh;
  return out;
}

CompletionStageOutput CompletionStage::processField(const VoxelGrid& grid, double stamp) {
  CompletionStageOutput out;
  const ImplicitResult r = implicit_.process(grid, stamp);
  if (!r.error.empty()) {
    out.drop("field not completed: " + r.error);
    return out;
  }
  if (!r.note.empty()) out.note(StageNote::Level::kInfo, formatNote("field %.3f: ", stamp) + r.note, true);
  out.mesh = r.mesh;
  return out;
}

}  // namespace completion
}  // namespace fiv
