#include "fluid_in_video/fluid/scene_anchors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace fiv {
namespace fluid {

namespace {

double quantile(std::vector<double> v, double q) {
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Median per component of the finite velocities; zero when there are none.
Eigen::Vector3d medianVelocity(const Mesh& m) {
  if (!m.hasVelocities()) return Eigen::Vector3d::Zero();
  std::vector<double> c[3];
  for (const Eigen::Vector3f& v : m.velocities)
    if (v.allFinite())
      for (int a = 0; a < 3; ++a) c[a].push_back(v[a]);
  if (c[0].empty()) return Eigen::Vector3d::Zero();
  return Eigen::Vector3d(quantile(c[0], 0.5), quantile(c[1], 0.5), quantile(c[2], 0.5));
}

Eigen::AlignedBox3d shifted(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& d) {
  return Eigen::AlignedBox3d(b.min() + d, b.max() + d);
}

// The largest connected part of a mesh: its box and the x, y where it is highest.
void largestPart(const Mesh& m, Eigen::AlignedBox3d* box, Eigen::Vector2d* top_xy) {
  std::vector<int> label;
  const int n = vertexComponents(m, &label);
  std::vector<Eigen::AlignedBox3d> boxes(n);
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (m.positions[i].allFinite()) boxes[label[i]].extend(m.positions[i].cast<double>());
  int best = 0;
  for (int c = 1; c < n; ++c)
    if (!boxes[c].isEmpty() && (boxes[best].isEmpty() || boxes[c].volume() > boxes[best].volume())) best = c;
  *box = boxes[best];
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int k = 0;
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (label[i] == best && m.positions[i].allFinite() && m.positions[i].z() >= box->max().z() - 0.05) {
      sum += m.positions[i].head<2>().cast<double>();
      ++k;
    }
  *top_xy = k > 0 ? Eigen::Vector2d(sum / k) : Eigen::Vector2d(box->center().head<2>());
}

}  // namespace

double SceneAnchors::floorHeightAt(double x, double y) const {
  if (!have_floor || std::abs(floor_up.z()) < 1e-9) return 0.0;
  return -(floor_up.x() * x + floor_up.y() * y + floor_offset) / floor_up.z();
}

Eigen::Vector3d SceneAnchors::objectTop(bool newest) const {
  const Eigen::Vector2d& xy = newest ? main_last_top_xy : main_top_xy;
  return Eigen::Vector3d(xy.x(), xy.y(), (newest ? main_last : main_box).max().z());
}

Eigen::Vector3d SceneAnchors::objectCentre(bool newest) const { return (newest ? main_last : main_box).center(); }

Eigen::Vector3d SceneAnchors::objectBottom(bool newest) const {
  const Eigen::AlignedBox3d& b = newest ? main_last : main_box;
  const Eigen::Vector3d c = b.center();
  return Eigen::Vector3d(c.x(), c.y(), b.min().z());
}

std::string SceneAnchors::describe() const {
  char buf[600];
  std::string s;
  if (have_floor) {
    const double tilt = std::acos(std::clamp(floor_up.z(), -1.0, 1.0)) * 180.0 / M_PI;
    const Eigen::Vector3d c = have_object ? objectCentre() : Eigen::Vector3d::Zero();
    std::snprintf(buf, sizeof(buf), "floor at z %.3f m (%.1f deg from level)", floorHeightAt(c.x(), c.y()), tilt);
    s += buf;
  } else {
    s += "no floor";
  }
  if (have_object) {
    const Eigen::Vector3d lo = object_box.min(), hi = object_box.max();
    const Eigen::Vector3d plo = object_path.min(), phi = object_path.max();
    std::snprintf(buf, sizeof(buf),
                  "; object over %d frames x %.2f..%.2f y %.2f..%.2f z %.2f..%.2f m, moving %.2f %.2f m/s, path x "
                  "%.2f..%.2f y %.2f..%.2f",
                  object_frames, lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z(), object_velocity.x(),
                  object_velocity.y(), plo.x(), phi.x(), plo.y(), phi.y());
    s += buf;
  } else {
    s += "; no object yet";
  }
  if (have_background) {
    const Eigen::Vector3d lo = background_box.min(), hi = background_box.max();
    std::snprintf(buf, sizeof(buf), "; background x %.2f..%.2f y %.2f..%.2f z %.2f..%.2f m", lo.x(), hi.x(), lo.y(),
                  hi.y(), lo.z(), hi.z());
    s += buf;
  }
  return s;
}

std::string AnchorParams::validate() const {
  if (!(path_horizon >= 0)) return "path_horizon must be >= 0 s";
  if (min_object_frames < 1) return "min_object_frames must be >= 1";
  if (!(background_quantile >= 0 && background_quantile < 0.5)) return "background_quantile must be in [0, 0.5)";
  if (!(max_floor_angle_deg > 0 && max_floor_angle_deg <= 90)) return "max_floor_angle_deg must be in (0, 90]";
  FloorPlaneParams f = floor;
  f.max_angle_deg = max_floor_angle_deg;
  return f.validate();
}

AnchorTracker::AnchorTracker(const AnchorParams& params) : params_(params) {}

std::string AnchorTracker::setBackground(const Mesh& mesh, const Eigen::Isometry3d& world_from_mesh) {
  a_.have_background = false;
  a_.have_floor = false;
  const std::string bad = params_.validate();
  if (!bad.empty()) return bad;
  std::vector<double> c[3];
  for (const Eigen::Vector3f& p : mesh.positions) {
    const Eigen::Vector3d w = world_from_mesh * p.cast<double>();
    if (!w.allFinite()) continue;
    for (int a = 0; a < 3; ++a) c[a].push_back(w[a]);
  }
  if (c[0].empty()) return "the background mesh has no vertices";
  Eigen::Vector3d lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = quantile(c[a], params_.background_quantile);
    hi[a] = quantile(c[a], 1.0 - params_.background_quantile);
  }
  a_.background_box = Eigen::AlignedBox3d(lo, hi);
  a_.have_background = true;

  // The fit runs in the mesh's own frame, where the camera is at the origin (camera-facing
  // triangles); the world's down is the hint.
  FloorPlaneParams fp = params_.floor;
  fp.max_angle_deg = params_.max_floor_angle_deg;
  fp.down_hint = world_from_mesh.rotation().transpose() * Eigen::Vector3d(0, 0, -1);
  const FloorPlaneResult r = estimateFloorPlane(mesh, fp);
  updatePath();
  if (!r.ok) return "no floor in the background: " + r.error;
  // up_c . p_c + d = 0 with p_c = R^T (p_w - t): (R up_c) . p_w + d - (R up_c) . t = 0.
  const Eigen::Vector3d up = world_from_mesh.rotation() * r.up;
  a_.floor_up = up;
  a_.floor_offset = r.offset - up.dot(world_from_mesh.translation());
  a_.have_floor = true;
  return std::string();
}

void AnchorTracker::addObject(const Mesh& world_mesh, double stamp) {
  if (!world_mesh.empty()) {
    Eigen::Vector3f lo, hi;
    boundingBox(world_mesh, &lo, &hi);
    const Eigen::AlignedBox3d box(lo.cast<double>(), hi.cast<double>());
    if (box.min().allFinite() && box.max().allFinite()) {
      if (!a_.have_object) {
        a_.object_box = box;
        first_centre_ = box.center();
        first_stamp_ = stamp;
      } else {
        a_.object_box.extend(box);
      }
      a_.object_last = box;
      largestPart(world_mesh, &a_.main_last, &a_.main_last_top_xy);
      if (!a_.have_object || a_.main_last.max().z() >= a_.main_box.max().z()) a_.main_top_xy = a_.main_last_top_xy;
      if (!a_.have_object) a_.main_box = a_.main_last;
      else a_.main_box.extend(a_.main_last);
      a_.have_object = true;
      ++a_.object_frames;
      last_stamp_ = stamp;
      last_vertex_velocity_ = medianVelocity(world_mesh);
    }
  }
  updatePath();
}

void AnchorTracker::updatePath() {
  if (!a_.have_object) return;
  // Box centres over at least a frame gap give the heading; one frame: the vertices' median.
  const double dt = last_stamp_ - first_stamp_;
  Eigen::Vector3d v = dt > 1e-3 ? Eigen::Vector3d((a_.object_last.center() - first_centre_) / dt)
                                : last_vertex_velocity_;
  v.z() = 0.0;
  a_.object_velocity = v;
  a_.object_path = a_.object_box;
  a_.object_path.extend(shifted(a_.object_last, v * params_.path_horizon));
  if (a_.have_background) {
    // The object does not walk through the walls: the path stays inside the room's extent.
    for (int a = 0; a < 2; ++a) {
      const double lo = std::min(a_.background_box.min()[a], a_.object_box.min()[a]);
      const double hi = std::max(a_.background_box.max()[a], a_.object_box.max()[a]);
      a_.object_path.min()[a] = std::clamp(a_.object_path.min()[a], lo, hi);
      a_.object_path.max()[a] = std::clamp(a_.object_path.max()[a], lo, hi);
    }
  }
}

SceneAnchors AnchorTracker::anchors() const { return a_; }

void AnchorTracker::reset() {
  a_.have_object = false;
  a_.object_frames = 0;
  a_.object_velocity.setZero();
}

}  // namespace fluid
}  // namespace fiv
