// Completion stage against the synthetic ground truth (stage synthetic): the walker, a few
// frames, ground-truth depth inside the ground-truth mask as "stereo" and ground-truth
// velocities as scene flow. Bounds from issue 5 / issue 4 (object size = largest extent of the
// true mesh; peak speed = fastest true vertex).
#include "../completion/depth_points.h"
#include "fluid_in_video/completion/mesh_distance.h"
#ifdef FIV_HAVE_CGAL_CHECKS
#include "fluid_in_video/completion/mesh_checks.h"
#endif
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

using namespace fiv;
using namespace fiv::completion;

namespace {
struct RunFigures {
  int frames = 0, watertight = 0;
  // CGAL's checks (mesh_checks.h) of every frame's mesh: frames passing all of them (two-manifold,
  // closed, no self-intersection, every component outward, bounds a volume), intersecting
  // triangle pairs in all, frames that could not be checked.
  int cgal_ok = 0, cgal_unchecked = 0;
  std::size_t cgal_pairs = 0;
  double worst_visible_rel = 0, worst_hidden_rel = 0, worst_velocity_rel = 0, mean_jitter = 0;
  // Per object (scoreObjects: walker = 1, two_objects = crate, ball), worst over frames, of the
  // object's size: visible median, hidden Hausdorff mesh -> truth, truth -> mesh.
  std::vector<double> obj_visible, obj_hidden, obj_truth_to_mesh;
};

RunFigures run(bool prediction, int frames, const std::string& scene_name = "walker") {
  synthetic::SceneParams sp;
  sp.scene = scene_name;
  sp.frames = frames;
  const synthetic::SceneRenderer scene(sp);
  ShapePredictionParams pp;
  pp.use_prediction = prediction;
  ShapePredictor predictor(pp);
  RunFigures fig;
  Mesh prev;
  double prev_t = 0;
  int jitter_frames = 0;
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const synthetic::Frame f = scene.render(i);
    const CompletionFrame in = completion_test::truthCompletionFrame(f, scene.camera());
    const CompletionOutput out = predictor.process(in);
    EXPECT_TRUE(out.error.empty()) << "frame " << i << ": " << out.error;
    if (!out.error.empty()) continue;
    ++fig.frames;
    fig.watertight += analyzeTopology(out.mesh).watertight();
#ifdef FIV_HAVE_CGAL_CHECKS
    {
      const CgalMeshCheck cg = checkMeshCgal(out.mesh);
      fig.cgal_ok += cg.ok();
      fig.cgal_unchecked += cg.error.empty() ? 0 : 1;
      fig.cgal_pairs += cg.intersecting_pairs;
      EXPECT_TRUE(cg.ok()) << scene_name << " frame " << i << ": " << describe(cg);
    }
#else
    ++fig.cgal_unchecked;
#endif
    Eigen::Vector3f lo, hi;
    boundingBox(f.object_mesh, &lo, &hi);
    const double size = (hi - lo).maxCoeff();
    double peak = 0;
    for (const auto& v : f.object_mesh.velocities) peak = std::max(peak, static_cast<double>(v.norm()));
    const MeshDistance gt(f.object_mesh), me(out.mesh);
    std::vector<double> dv, ve;
    double hidden_max = 0;
    for (std::size_t k = 0; k < out.mesh.numVertices(); ++k) {
      const double d = gt.distance(out.mesh.positions[k]);
      if (out.mesh.visible[k]) { dv.push_back(d); continue; }
      hidden_max = std::max(hidden_max, d);
      std::size_t best = 0;
      float bd = 1e30f;
      for (std::size_t g = 0; g < f.object_mesh.numVertices(); ++g) {
        const float dd = (f.object_mesh.positions[g] - out.mesh.positions[k]).squaredNorm();
        if (dd < bd) { bd = dd; best = g; }
      }
      ve.push_back((out.mesh.velocities[k] - f.object_mesh.velocities[best]).norm() / peak);
    }
    const std::vector<ObjectScore> objs = scoreObjects(out.mesh, f.object_mesh);
    if (fig.obj_visible.size() < objs.size()) {
      fig.obj_visible.resize(objs.size(), 0.0);
      fig.obj_hidden.resize(objs.size(), 0.0);
      fig.obj_truth_to_mesh.resize(objs.size(), 0.0);
    }
    for (std::size_t o = 0; o < objs.size(); ++o) {
      fig.obj_visible[o] = std::max(fig.obj_visible[o], objs[o].visible_median / objs[o].size);
      fig.obj_hidden[o] = std::max(fig.obj_hidden[o], objs[o].hidden_max / objs[o].size);
      fig.obj_truth_to_mesh[o] = std::max(fig.obj_truth_to_mesh[o], objs[o].truth_to_mesh_max / objs[o].size);
    }
    fig.worst_visible_rel = std::max(fig.worst_visible_rel, distanceStats(dv).median / size);
    fig.worst_hidden_rel = std::max(fig.worst_hidden_rel, hidden_max / size);
    fig.worst_velocity_rel = std::max(fig.worst_velocity_rel, distanceStats(ve).median);
    if (!prev.empty()) {
      std::vector<double> dj;
      for (std::size_t k = 0; k < prev.numVertices(); ++k)
        dj.push_back(me.distance(prev.positions[k] + static_cast<float>(f.time - prev_t) * prev.velocities[k]));
      fig.mean_jitter += distanceStats(dj).mean;
      ++jitter_frames;
    }
    prev = out.mesh;
    prev_t = f.time;
  }
  if (jitter_frames) fig.mean_jitter /= jitter_frames;
  for (std::size_t o = 0; o < fig.obj_visible.size(); ++o)
    std::printf("%s object %zu: visible median <= %.2f %%, hidden max (mesh -> truth) <= %.1f %%, truth -> mesh <= %.1f %% of its size\n",
                scene_name.c_str(), o, 100 * fig.obj_visible[o], 100 * fig.obj_hidden[o], 100 * fig.obj_truth_to_mesh[o]);
  std::printf("%s prediction %s: CGAL checks pass on %d/%d frames (%d unchecked), %zu self-intersecting triangle pairs\n",
              scene_name.c_str(), prediction ? "on" : "off", fig.cgal_ok, fig.frames, fig.cgal_unchecked, fig.cgal_pairs);
  std::printf("%s prediction %s: %d/%d watertight, visible median <= %.2f %% of size, hidden max <= %.1f %%, hidden velocity "
              "median <= %.1f %% of peak, jitter %.2f mm\n", scene_name.c_str(), prediction ? "on" : "off", fig.watertight, fig.frames,
              100 * fig.worst_visible_rel, 100 * fig.worst_hidden_rel, 100 * fig.worst_velocity_rel, 1e3 * fig.mean_jitter);
  return fig;
}
}  // namespace

TEST(CompletionAccuracy, WalkerClosedAccurateAndSteadierWithPrediction) {
  const RunFigures with = run(true, 3);
  const RunFigures without = run(false, 3);
  ASSERT_EQ(with.frames, 3);
  EXPECT_EQ(with.watertight, with.frames);
  EXPECT_EQ(without.watertight, without.frames);
  // CGAL: each edge in exactly two triangles, no self-intersection, outward (issue 5), every frame.
  EXPECT_EQ(with.cgal_unchecked, 0) << "built without CGAL (fiv_core_completion_cgal)";
  EXPECT_EQ(with.cgal_ok, with.frames);
  EXPECT_EQ(without.cgal_ok, without.frames);
  EXPECT_EQ(with.cgal_pairs + without.cgal_pairs, 0u);
  EXPECT_LT(with.worst_visible_rel, 0.01);   // visible side within 1 % of the object's size
  EXPECT_LT(with.worst_hidden_rel, 0.15);    // hidden side within 15 % (Hausdorff, mesh -> truth)
  ASSERT_EQ(with.obj_hidden.size(), 1u);     // the walker's overlapping limbs are one object
  EXPECT_LT(with.obj_hidden[0], 0.15);
  EXPECT_LT(with.worst_velocity_rel, 0.15);  // hidden velocities: median within 15 % of peak speed
  EXPECT_LT(with.mean_jitter, without.mean_jitter);  // shape prediction is steadier
}

// Two separate objects, per object: every frame closed and passing CGAL's checks, visible side
// within 1 % of the object's size, hidden side (Hausdorff mesh -> truth) within the 15 %
// for the crate (a tilted box) and the ball (docs/completion.md: central-symmetry prior).
TEST(CompletionAccuracy, TwoObjectsPerObject) {
  const RunFigures fig = run(true, 3, "two_objects");
  ASSERT_EQ(fig.frames, 3);
  EXPECT_EQ(fig.watertight, fig.frames);
  EXPECT_EQ(fig.cgal_unchecked, 0) << "built without CGAL (fiv_core_completion_cgal)";
  EXPECT_EQ(fig.cgal_ok, fig.frames);
  EXPECT_EQ(fig.cgal_pairs, 0u);
  ASSERT_EQ(fig.obj_visible.size(), 2u);
  for (std::size_t o = 0; o < 2; ++o) EXPECT_LT(fig.obj_visible[o], 0.01) << "object " << o;
  EXPECT_LT(fig.obj_hidden[0], 0.15);  // crate
  EXPECT_LT(fig.obj_hidden[1], 0.15);  // ball
}
