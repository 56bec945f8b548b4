#include "fluid_in_video/completion/shape_prediction.h"

#include "fluid_in_video/completion/mesh_distance.h"
#include "mesh_components.h"
#include "point_index.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace fiv {
namespace completion {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }


std::vector<int> allIds(std::size_t n) {
  std::vector<int> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<int>(i);
  return ids;
}

bool usableMask(const cv::Mat& m, const StereoCamera& cam) {
  return !m.empty() && m.type() == CV_8UC1 && m.cols == cam.width && m.rows == cam.height && cv::countNonZero(m) > 0;
}

// Why the frame cannot be processed, "" when it can.
std::string frameError(const ShapePredictionParams& P, const CompletionFrame& frame) {
  const std::string pe = P.validate();
  if (!pe.empty()) return "bad parameters: " + pe;
  if (!frame.camera.valid()) return "camera invalid: " + frame.camera.validate();
  if (frame.stereo.normals.size() != frame.stereo.points.size()) return "stereo normals and points differ in count";
  return "";
}

// Finite stereo points with unit normals facing the (left) camera; *bad counts the others.
OrientedPoints cleanStereo(const OrientedPoints& in, std::size_t* bad) {
  OrientedPoints stereo;
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    const Eigen::Vector3f& p = in.points[i];
    Eigen::Vector3f n = in.normals[i];
    if (!p.allFinite() || !n.allFinite() || n.norm() < 1e-6f || p.z() <= 0.f) { ++*bad; continue; }
    n.normalize();
    if (n.dot(p) > 0.f) n = -n;
    stereo.points.push_back(p);
    stereo.normals.push_back(n);
    stereo.weights.push_back(in.weights.empty() ? 1.f : in.weights[i]);
  }
  return stereo;
}

// The previous closed mesh advected by its velocities over dt, nothing marked visible.
Mesh advected(const Mesh& previous, double dt) {
  Mesh predicted = previous;
  for (std::size_t i = 0; i < predicted.positions.size(); ++i) predicted.positions[i] += static_cast<float>(dt) * predicted.velocities[i];
  computeVertexNormals(&predicted);
  predicted.visible.assign(predicted.positions.size(), 0);
  return predicted;
}

// Median distance of (at most ~400 of) the stereo points to the predicted surface.
double medianDistanceToPrediction(const Mesh& predicted, const OrientedPoints& stereo) {
  const MeshDistance md(predicted);
  std::vector<double> d;
  const std::size_t step = std::max<std::size_t>(1, stereo.size() / 400);
  for (std::size_t i = 0; i < stereo.size(); i += step) d.push_back(md.distance(stereo.points[i]));
  return distanceStats(d).median;
}

// The predicted vertices as Poisson samples, except those the left camera sees at or in front
// of a stereo depth (stereo wins there).
OrientedPoints predictionSamples(const Mesh& predicted, const OrientedPoints& stereo, const StereoCamera& cam,
                                 const ShapePredictionParams& P) {
  cv::Mat1f depth(cam.height, cam.width, std::numeric_limits<float>::infinity());
  for (const auto& p : stereo.points) {
    const Eigen::Vector2d uv = cam.project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u >= 0 && v >= 0 && u < cam.width && v < cam.height) depth(v, u) = std::min(depth(v, u), p.z());
  }
  if (P.stereo_override_px > 0) {
    cv::erode(depth, depth, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * P.stereo_override_px + 1, 2 * P.stereo_override_px + 1)));
  }
  OrientedPoints pred;
  for (std::size_t i = 0; i < predicted.positions.size(); ++i) {
    const Eigen::Vector3f& p = predicted.positions[i];
    if (!p.allFinite() || predicted.normals[i].norm() < 0.5f) continue;
    const Eigen::Vector2d uv = cam.project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u >= 0 && v >= 0 && u < cam.width && v < cam.height && std::isfinite(depth(v, u)) &&
        p.z() < depth(v, u) + P.stereo_override_depth) {
      continue;
    }
    pred.points.push_back(p);
    pred.normals.push_back(predicted.normals[i]);
    pred.weights.push_back(static_cast<float>(P.predicted_weight));
  }
  return pred;
}

// The surface of the indicator at its iso value, small components dropped; with
// preserve_volume, at the iso value that gives the reference volume when it is off by more
// than the tolerance (noted).
Mesh isoSurface(const PoissonResult& pr, const ShapePredictionParams& P, double reference_volume, float* iso,
                double* volume, std::ostringstream* note) {
  Mesh mesh = extractIsoSurface(pr.indicator, *iso);
  dropSmallComponents(P.min_component_vertices, &mesh);
  *volume = signedVolume(mesh);
  if (P.preserve_volume && reference_volume > 0.0 && std::abs(*volume - reference_volume) > P.volume_tolerance * reference_volume) {
    double achieved = 0.0;
    *iso = isoForVolume(pr.indicator, reference_volume, 0.02f * *iso, std::min(1.9f * *iso, 0.98f), 14, &achieved);
    mesh = extractIsoSurface(pr.indicator, *iso);
    dropSmallComponents(P.min_component_vertices, &mesh);
    *note << "volume " << *volume << " -> " << signedVolume(mesh) << " m^3 (reference " << reference_volume << ", iso " << pr.iso << " -> " << *iso << "); ";
    *volume = signedVolume(mesh);
  }
  return mesh;
}

// Velocities measured by the scene flow at the mesh's vertices (its nearest visible, finite
// flow point within velocity_match_radius); returns how many vertices got one.
std::size_t measuredVelocities(const Mesh& mesh, const Mesh& sf, double match_radius, std::vector<std::uint8_t>* measured,
                               std::vector<Eigen::Vector3f>* measured_v) {
  const std::size_t n = mesh.positions.size();
  measured->assign(n, 0);
  measured_v->assign(n, Eigen::Vector3f::Zero());
  std::vector<int> ids;
  for (std::size_t i = 0; i < sf.positions.size(); ++i) {
    if ((sf.hasVisibility() && !sf.visible[i]) || !sf.velocities[i].allFinite() || !sf.positions[i].allFinite()) continue;
    ids.push_back(static_cast<int>(i));
  }
  const PointIndex flow_index(sf.positions, ids, static_cast<float>(match_radius));
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int j = flow_index.nearest(mesh.positions[i]);
    if (j < 0) continue;
    (*measured)[i] = 1;
    (*measured_v)[i] = sf.velocities[j];
    ++count;
  }
  return count;
}

// The predicted mesh's velocity at each vertex (its nearest predicted vertex within 4 voxels,
// zero beyond): what a vertex gets where the velocity completion has nothing better.
std::vector<Eigen::Vector3f> predictedVelocities(const Mesh& mesh, const Mesh& predicted, float voxel_size) {
  const std::size_t n = mesh.positions.size();
  std::vector<Eigen::Vector3f> fallback(n, Eigen::Vector3f::Zero());
  const PointIndex prev_index(predicted.positions, allIds(predicted.positions.size()), 4.f * voxel_size, voxel_size);
  for (std::size_t i = 0; i < n; ++i) {
    const int j = prev_index.nearest(mesh.positions[i]);
    if (j >= 0) fallback[i] = predicted.velocities[j];
  }
  return fallback;
}

}  // namespace

std::string ShapePredictionParams::validate() const {
  std::ostringstream err;
  std::string e;
  if (!(e = viewing_lines.validate()).empty()) err << "viewing_lines: " << e;
  else if (!(e = poisson.validate()).empty()) err << "poisson: " << e;
  else if (!(e = velocity.validate()).empty()) err << "velocity: " << e;
  else if (!(predicted_weight >= 0)) err << "predicted_weight must be >= 0";
  else if (!(stereo_override_depth >= 0)) err << "stereo_override_depth must be >= 0";
  else if (stereo_override_px < 0) err << "stereo_override_px must be >= 0";
  else if (!(velocity_match_radius > 0)) err << "velocity_match_radius must be > 0";
  else if (!(visible_radius > 0)) err << "visible_radius must be > 0";
  else if (!(max_prediction_distance > 0)) err << "max_prediction_distance must be > 0";
  else if (!(volume_tolerance >= 0)) err << "volume_tolerance must be >= 0";
  return err.str();
}

ShapePredictor::ShapePredictor(const ShapePredictionParams& params) : params_(params) {}

void ShapePredictor::reset() {
  has_previous_ = false;
  previous_ = Mesh();
  reference_volume_ = 0.0;
}

CompletionOutput ShapePredictor::process(const CompletionFrame& frame) {
  const Clock::time_point t0 = Clock::now();
  CompletionOutput out;
  std::ostringstream note;
  const ShapePredictionParams& P = params_;
  out.error = frameError(P, frame);
  if (!out.error.empty()) return out;
  std::size_t bad = 0;
  const OrientedPoints stereo = cleanStereo(frame.stereo, &bad);
  if (bad) note << bad << " stereo points with NaN/zero normal dropped; ";
  out.stereo_points = stereo.size();

  // Prediction: the previous closed mesh advected to this stamp.
  Mesh predicted;
  bool have_prediction = false;
  if (has_previous_) {
    const double dt = frame.stamp - previous_stamp_;
    if (!(dt > 0.0)) {
      note << "stamp " << frame.stamp << " not after the previous " << previous_stamp_ << ": prediction reset; ";
      reset();
    } else if (P.use_prediction || stereo.size() < P.min_stereo_points) {
      predicted = advected(previous_, dt);
      have_prediction = true;
    }
  }
  auto publishPrediction = [&](const std::string& why) {
    out.mesh = predicted;
    out.predicted_only = true;
    out.volume = signedVolume(out.mesh);
    note << why << ": published the prediction";
    out.note = note.str();
    previous_ = predicted;
    previous_stamp_ = frame.stamp;
    out.ms_total = msSince(t0);
    return out;
  };
  if (stereo.size() < P.min_stereo_points) {
    std::ostringstream why;
    why << "stereo missing (" << stereo.size() << " points, need " << P.min_stereo_points << ")";
    if (have_prediction) return publishPrediction(why.str());
    out.error = why.str() + " and no previous shape to predict from";
    return out;
  }
  if (have_prediction && P.use_prediction) {
    const double med = medianDistanceToPrediction(predicted, stereo);
    if (med > P.max_prediction_distance) {
      std::ostringstream why;
      why << "stereo far from the prediction (median " << med << " m > " << P.max_prediction_distance << " m)";
      return publishPrediction(why.str());
    }
  }

  const bool left_ok = usableMask(frame.left_mask, frame.camera);
  const bool right_ok = usableMask(frame.right_mask, frame.camera);
  if (!left_ok) note << "left mask missing/empty/wrong size: no viewing lines, no left carving; ";
  if (!right_ok && P.carve) note << "right mask missing/empty: no right carving; ";

  OrientedPoints points = stereo;
  if (left_ok && (!have_prediction || P.viewing_lines_every_frame)) {
    const OrientedPoints vl = viewingLinePoints(frame.left_mask, frame.camera, false, stereo.points, P.viewing_lines);
    out.viewing_line_points = vl.size();
    points.append(vl);
  }
  if (left_ok && P.viewing_lines.symmetry_prior && (!have_prediction || P.symmetry_every_frame)) {
    const OrientedPoints sym = symmetryPoints(frame.left_mask, frame.camera, stereo, P.viewing_lines);
    out.symmetry_points = sym.size();
    points.append(sym);
  }
  if (have_prediction) {
    const OrientedPoints pred = predictionSamples(predicted, stereo, frame.camera, P);
    out.predicted_points = pred.size();
    out.used_prediction = true;
    points.append(pred);
  }

  const Clock::time_point tp = Clock::now();
  PoissonResult pr = solvePoissonIndicator(points, Eigen::Vector3f::Zero(), P.poisson);
  out.poisson_iterations = pr.iterations;
  if (!pr.error.empty()) {
    out.error = "surface completion failed: " + pr.error;
    out.note = note.str();
    return out;
  }
  if (P.carve) {
    if (left_ok) out.carved_nodes += std::max(0L, carveBySilhouette(frame.left_mask, frame.camera, false, 0.f, &pr.indicator));
    if (right_ok) out.carved_nodes += std::max(0L, carveBySilhouette(frame.right_mask, frame.camera, true, 0.f, &pr.indicator));
  }
  float iso = pr.iso;
  double volume = 0.0;
  Mesh mesh = isoSurface(pr, P, reference_volume_, &iso, &volume, &note);
  out.ms_poisson = msSince(tp);
  if (mesh.empty()) {
    out.error = "completion gave an empty surface (carved away?)";
    out.note = note.str();
    return out;
  }
  out.iso = iso;
  out.volume = volume;

  // Visible flags and measured velocities.
  const std::size_t n = mesh.positions.size();
  mesh.visible.assign(n, 0);
  {
    const PointIndex stereo_index(stereo.points, allIds(stereo.size()), static_cast<float>(P.visible_radius));
    for (std::size_t i = 0; i < n; ++i) mesh.visible[i] = stereo_index.nearest(mesh.positions[i]) >= 0;
  }
  std::vector<std::uint8_t> measured(n, 0);
  std::vector<Eigen::Vector3f> measured_v(n, Eigen::Vector3f::Zero());
  if (frame.scene_flow.hasVelocities()) {
    out.measured_vertices = measuredVelocities(mesh, frame.scene_flow, P.velocity_match_radius, &measured, &measured_v);
  } else {
    note << "no scene-flow velocities this frame; ";
  }
  std::vector<Eigen::Vector3f> fallback;
  if (have_prediction) fallback = predictedVelocities(mesh, predicted, pr.indicator.voxel_size);
  const Clock::time_point tv = Clock::now();
  out.velocity = completeVelocities(mesh, measured, measured_v, fallback, P.velocity);
  out.ms_velocity = msSince(tv);
  if (!out.velocity.error.empty()) {
    note << "velocity completion failed (" << out.velocity.error << "): fallback velocities; ";
    mesh.velocities = fallback.empty() ? std::vector<Eigen::Vector3f>(n, Eigen::Vector3f::Zero()) : fallback;
  } else {
    mesh.velocities = std::move(out.velocity.velocities);
    out.velocity.velocities.clear();
  }
  if (out.velocity.components_without_measurement > 0) {
    note << out.velocity.components_without_measurement << " of " << out.velocity.components
         << " components without measured velocity: " << (out.velocity.used_fallback ? "previous prediction" : "zero") << "; ";
  }
  out.mesh = std::move(mesh);
  if (reference_volume_ <= 0.0) reference_volume_ = out.volume;
  previous_ = out.mesh;
  previous_stamp_ = frame.stamp;
  has_previous_ = true;
  out.note = note.str();
  out.ms_total = msSince(t0);
  return out;
}

}  // namespace completion
}  // namespace fiv
