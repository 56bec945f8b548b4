#include "fluid_in_video/eval_pipeline/shape_scores.h"

#include "fluid_in_video/eval_pipeline/closest_surface_point.h"
#include "fluid_in_video/eval_pipeline/solid_union.h"
#include "fluid_in_video/eval_pipeline/surface_samples.h"

#include <Eigen/Geometry>

#include <functional>
#include <limits>
#include <memory>
#include <sstream>

namespace fiv {
namespace eval_pipeline {

namespace {

// The truth's components grouped into objects (grown bounding boxes that touch), one mesh each.
std::vector<Mesh> trueObjects(const Mesh& truth, double margin) {
  std::vector<int> comp;
  const int nc = vertexComponents(truth, &comp);
  std::vector<Eigen::Vector3f> lo(nc, Eigen::Vector3f::Constant(std::numeric_limits<float>::max())),
      hi(nc, Eigen::Vector3f::Constant(-std::numeric_limits<float>::max()));
  for (std::size_t i = 0; i < truth.positions.size(); ++i) {
    lo[comp[i]] = lo[comp[i]].cwiseMin(truth.positions[i]);
    hi[comp[i]] = hi[comp[i]].cwiseMax(truth.positions[i]);
  }
  std::vector<int> parent(nc);
  for (int c = 0; c < nc; ++c) parent[c] = c;
  std::function<int(int)> root = [&](int c) { return parent[c] == c ? c : parent[c] = root(parent[c]); };
  const float m = static_cast<float>(margin);
  for (int a = 0; a < nc; ++a)
    for (int b = a + 1; b < nc; ++b)
      if (((lo[a].array() - m) <= (hi[b].array() + m)).all() && ((lo[b].array() - m) <= (hi[a].array() + m)).all())
        parent[root(a)] = root(b);
  std::vector<int> object_of(nc, -1);
  int no = 0;
  for (int c = 0; c < nc; ++c)
    if (object_of[root(c)] < 0) object_of[root(c)] = no++;
  std::vector<Mesh> objects(no);
  std::vector<int> remap(truth.positions.size());
  for (std::size_t i = 0; i < truth.positions.size(); ++i) {
    Mesh& o = objects[object_of[root(comp[i])]];
    remap[i] = static_cast<int>(o.positions.size());
    o.positions.push_back(truth.positions[i]);
  }
  for (const Eigen::Vector3i& t : truth.triangles)
    objects[object_of[root(comp[t[0]])]].triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  return objects;
}

}  // namespace

std::string ShapeParams::validate() const {
  std::ostringstream err;
  if (!(sample_spacing > 0)) err << "sample_spacing must be > 0 m";
  else if (!(voxel_size > 0)) err << "voxel_size must be > 0 m";
  else if (!(completeness_tolerance > 0)) err << "completeness_tolerance must be > 0";
  else if (!(object_margin >= 0)) err << "object_margin must be >= 0 m";
  else if (!(split_spacing > 0)) err << "split_spacing must be > 0 m";
  return err.str();
}

ShapeScore scoreShape(const Mesh& result, const Mesh& truth, const ShapeParams& params) {
  ShapeScore s;
  s.error = params.validate();
  if (!s.error.empty()) return s;
  const std::vector<Mesh> objects = trueObjects(truth, params.object_margin);
  const int no = static_cast<int>(objects.size());
  s.objects.resize(no);
  std::vector<std::unique_ptr<ClosestSurfacePoint>> to_object;
  std::vector<std::unique_ptr<SolidUnion>> solids;
  for (int o = 0; o < no; ++o) {
    solids.emplace_back(new SolidUnion(objects[o], params.voxel_size));
    if (!solids[o]->error().empty()) {
      s.error = "true object " + std::to_string(o) + ": " + solids[o]->error();
      return s;
    }
    ObjectShape& os = s.objects[o];
    os.truth_volume = solids[o]->volume();
    s.truth_volume += os.truth_volume;
    Eigen::Vector3f lo, hi;
    boundingBox(objects[o], &lo, &hi);
    os.size = (hi - lo).maxCoeff();
    to_object.emplace_back(new ClosestSurfacePoint(objects[o]));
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
  for (const SurfaceSample& smp : sampleSurface(result, params.sample_spacing)) {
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
    const std::vector<Eigen::Vector3f> pts = SolidUnion(result, params.voxel_size).insidePoints(params.split_spacing);
    std::vector<double> share(no, 0.0);
    for (const Eigen::Vector3f& p : pts) {
      double d;
      share[nearest(p, &d)] += 1.0;
    }
    for (int o = 0; o < no; ++o) s.objects[o].mesh_volume = pts.empty() ? 0.0 : s.mesh_volume * share[o] / pts.size();
  }

  // Truth -> result over each object's outer surface.
  const ClosestSurfacePoint to_result(result);
  for (int o = 0; o < no; ++o) {
    ObjectShape& os = s.objects[o];
    os.p95_mesh_to_truth = weightedQuantile(m2t[o], 0.95);
    os.max_mesh_to_truth = m2t[o].empty() ? std::numeric_limits<double>::quiet_NaN() : weightedQuantile(m2t[o], 1.0);
    const std::vector<int>& vcomp = solids[o]->vertexComponent();
    std::vector<std::pair<double, double>> t2m;
    double covered = 0, total = 0;
    const double tol = params.completeness_tolerance * os.size;
    for (const SurfaceSample& smp : sampleSurface(objects[o], params.sample_spacing)) {
      if (solids[o]->inside(smp.position, vcomp[objects[o].triangles[smp.triangle][0]])) continue;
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
