#include "fluid_in_video/eval_pipeline/shape_scores.h"

#include "fluid_in_video/eval_pipeline/closest_surface_point.h"
#include "fluid_in_video/eval_pipeline/solid_union.h"
#include "fluid_in_video/eval_pipeline/surface_samples.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace fiv {
namespace eval_pipeline {

namespace {

// Parts nearer than gap (a surface sample of one to the other's surface), transitively, as one
// object: the object of each part, numbered in the parts' order; *objects = their number.
std::vector<int> groupParts(const std::vector<Mesh>& part, double gap, double spacing, int* objects) {
  const int n = static_cast<int>(part.size());
  std::vector<Eigen::Vector3f> lo(n), hi(n);
  std::vector<std::unique_ptr<ClosestSurfacePoint>> surface;
  for (int c = 0; c < n; ++c) {
    boundingBox(part[c], &lo[c], &hi[c]);
    surface.emplace_back(new ClosestSurfacePoint(part[c]));
  }
  const auto near = [&](int a, int b) {
    const float g = static_cast<float>(gap);
    if (((lo[a].array() - g) > hi[b].array()).any() || ((lo[b].array() - g) > hi[a].array()).any()) return false;
    for (const SurfaceSample& smp : sampleSurface(part[a], spacing))
      if (surface[b]->distance(smp.position) < gap) return true;
    return false;
  };
  std::vector<int> object(n, -1);
  *objects = 0;
  for (int start = 0; start < n; ++start) {
    if (object[start] >= 0) continue;
    std::vector<int> todo{start};
    object[start] = *objects;
    while (!todo.empty()) {
      const int a = todo.back();
      todo.pop_back();
      for (int b = 0; b < n; ++b)
        if (object[b] < 0 && near(a, b)) {
          object[b] = *objects;
          todo.push_back(b);
        }
    }
    ++*objects;
  }
  return object;
}

// The objects' meshes, and the part of each object vertex.
std::vector<Mesh> objectMeshes(const std::vector<Mesh>& part, const std::vector<int>& object_of, int objects,
                               std::vector<std::vector<int>>* part_of_vertex) {
  std::vector<Mesh> out(objects);
  part_of_vertex->assign(objects, {});
  for (std::size_t c = 0; c < part.size(); ++c) {
    const int o = object_of[c];
    const int base = static_cast<int>(out[o].positions.size());
    out[o].positions.insert(out[o].positions.end(), part[c].positions.begin(), part[c].positions.end());
    for (const Eigen::Vector3i& t : part[c].triangles) out[o].triangles.push_back(t + Eigen::Vector3i::Constant(base));
    (*part_of_vertex)[o].insert((*part_of_vertex)[o].end(), part[c].positions.size(), static_cast<int>(c));
  }
  return out;
}

}  // namespace

std::string ShapeParams::validate() const {
  std::ostringstream err;
  if (!(sample_spacing > 0)) err << "sample_spacing must be > 0 m";
  else if (!(voxel_size > 0)) err << "voxel_size must be > 0 m";
  else if (!(completeness_tolerance > 0)) err << "completeness_tolerance must be > 0";
  else if (!(split_spacing > 0)) err << "split_spacing must be > 0 m";
  else if (!(object_gap >= 0)) err << "object_gap must be >= 0 m";
  else if (!(max_samples >= 1)) err << "max_samples must be >= 1";
  return err.str();
}

ShapeScore scoreShape(const Mesh& result, const Mesh& truth, const ShapeParams& params) {
  ShapeScore s;
  s.error = params.validate();
  if (!s.error.empty()) return s;
  const SolidUnion solid(truth, params.voxel_size);
  if (!solid.error().empty()) {
    s.error = "truth: " + solid.error();
    return s;
  }
  const std::vector<Mesh>& part = solid.parts();
  int no = 0;
  const std::vector<int> object_of = groupParts(part, params.object_gap, params.sample_spacing, &no);
  std::vector<std::vector<int>> part_of;  // per object: the truth part of each vertex
  const std::vector<Mesh> objects = objectMeshes(part, object_of, no, &part_of);
  s.objects.resize(no);
  std::vector<std::unique_ptr<ClosestSurfacePoint>> to_object;
  for (int o = 0; o < no; ++o) {
    Eigen::Vector3f lo, hi;
    boundingBox(objects[o], &lo, &hi);
    s.objects[o].size = (hi - lo).maxCoeff();
    to_object.emplace_back(new ClosestSurfacePoint(objects[o]));
  }
  // True volumes: the union's inside points, each in the object of the part that holds it.
  const double cell = std::pow(double(params.voxel_size), 3);
  for (const Eigen::Vector3f& p : solid.insidePoints(params.voxel_size)) {
    s.objects[object_of[solid.componentAt(p)]].truth_volume += cell;
    s.truth_volume += cell;
  }

  // Result -> truth: each result sample belongs to the nearest object.
  s.result_watertight = !result.empty() && analyzeTopology(result).watertight();
  s.mesh_volume = result.empty() ? 0.0 : signedVolume(result);
  std::vector<std::vector<std::pair<double, double>>> m2t(no);
  const auto nearest = [&](const Eigen::Vector3f& p, double* distance) {
    int best = 0;
    *distance = std::numeric_limits<double>::infinity();
    for (int o = 0; o < no; ++o) {
      const double d = to_object[o]->distance(p);
      if (d < *distance) { *distance = d; best = o; }
    }
    return best;
  };
  // A result that has blown up (metres of surface) is sampled more coarsely, to max_samples.
  double area = 0;
  for (const Eigen::Vector3i& t : result.triangles)
    area += 0.5 * (result.positions[t[1]] - result.positions[t[0]]).cross(result.positions[t[2]] - result.positions[t[0]]).norm();
  const double spacing = std::max(params.sample_spacing, std::sqrt(2.0 * area / params.max_samples));
  for (const SurfaceSample& smp : sampleSurface(result, spacing)) {
    double d;
    const int o = nearest(smp.position, &d);
    m2t[o].emplace_back(d, smp.area);
  }
  // The result's volume shared among the objects by which true surface its inside is nearest:
  // a blob that merges a ball with the crate behind it counts for both.
  if (!result.empty() && !s.result_watertight) {
    for (ObjectShape& os : s.objects) os.mesh_volume = std::numeric_limits<double>::quiet_NaN();
  } else if (no == 1) {
    s.objects[0].mesh_volume = s.mesh_volume;
  } else if (no > 1 && !result.empty()) {
    // The shares only: a lattice of at most ~64 cells along the result's longest side.
    Eigen::Vector3f lo, hi;
    boundingBox(result, &lo, &hi);
    const float cell = std::max(params.split_spacing, (hi - lo).maxCoeff() / 64.f);
    const SolidUnion inside(result, cell);
    const std::vector<Eigen::Vector3f> pts = inside.insidePoints(cell);
    std::vector<double> share(no, 0.0);
    for (const Eigen::Vector3f& p : pts) {
      double d;
      share[nearest(p, &d)] += 1.0;
    }
    for (int o = 0; o < no; ++o)
      s.objects[o].mesh_volume = !inside.error().empty() ? std::numeric_limits<double>::quiet_NaN()
                                 : pts.empty()           ? 0.0
                                                         : s.mesh_volume * share[o] / pts.size();
  }

  // Truth -> result over each object's outer surface.
  const ClosestSurfacePoint to_result(result);
  for (int o = 0; o < no; ++o) {
    ObjectShape& os = s.objects[o];
    os.p95_mesh_to_truth = weightedQuantile(m2t[o], 0.95);
    os.max_mesh_to_truth = m2t[o].empty() ? std::numeric_limits<double>::quiet_NaN() : weightedQuantile(m2t[o], 1.0);
    std::vector<std::pair<double, double>> t2m;
    double covered = 0, total = 0;
    const double tol = params.completeness_tolerance * os.size;
    for (const SurfaceSample& smp : sampleSurface(objects[o], params.sample_spacing)) {
      // On another part's inside (a joint): not the object's outer surface.
      if (solid.inside(smp.position, part_of[o][objects[o].triangles[smp.triangle][0]])) continue;
      const double d = to_result.distance(smp.position);
      t2m.emplace_back(d, smp.area);
      total += smp.area;
      if (d <= tol) covered += smp.area;
    }
    os.p95_truth_to_mesh = weightedQuantile(t2m, 0.95);
    os.max_truth_to_mesh = weightedQuantile(t2m, 1.0);
    os.completeness = total > 0 ? covered / total : 0.0;
  }
  return s;
}

}  // namespace eval_pipeline
}  // namespace fiv
