#include "completion_fixtures.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/shape_prediction.h"

#include <gtest/gtest.h>

using namespace fiv;
using namespace fiv::completion;
using completion_test::makeEllipsoidScene;
using completion_test::testCamera;

namespace {
// A frame of an ellipsoid translating with velocity v: stereo = camera-facing samples, scene
// flow = those samples with the exact velocity, masks = exact silhouettes.
CompletionFrame movingEllipsoidFrame(double t, const Eigen::Vector3f& v, completion_test::EllipsoidScene* scene = nullptr) {
  const Eigen::Vector3f c = Eigen::Vector3f(-0.1f, 0.f, 1.5f) + static_cast<float>(t) * v;
  const auto s = makeEllipsoidScene(c, Eigen::Vector3f(0.2f, 0.15f, 0.18f), 48);
  CompletionFrame f;
  f.stamp = t;
  f.camera = testCamera();
  f.stereo = s.visible;
  f.left_mask = s.left_mask;
  f.right_mask = s.right_mask;
  f.scene_flow.positions = s.visible.points;
  f.scene_flow.velocities.assign(s.visible.size(), v);
  f.scene_flow.visible.assign(s.visible.size(), 1);
  if (scene) *scene = s;
  return f;
}

ShapePredictionParams fastParams() {
  ShapePredictionParams p;
  p.poisson.resolution = 48;
  return p;
}
}  // namespace

// Every frame closed, on the true surface, and every vertex moving with the object.
TEST(ShapePrediction, TranslatingEllipsoidStaysClosedAndAccurate) {
  ShapePredictor sp(fastParams());
  const Eigen::Vector3f v(0.3f, 0.f, 0.05f);
  for (int k = 0; k < 3; ++k) {
    completion_test::EllipsoidScene s;
    const CompletionFrame f = movingEllipsoidFrame(k / 15.0, v, &s);
    const CompletionOutput out = sp.process(f);
    ASSERT_TRUE(out.error.empty()) << out.error;
    EXPECT_FALSE(out.predicted_only);
    EXPECT_EQ(out.used_prediction, k > 0);
    EXPECT_TRUE(analyzeTopology(out.mesh).watertight()) << "frame " << k;
    ASSERT_TRUE(out.mesh.hasVelocities() && out.mesh.hasVisibility());
    const MeshDistance md(s.truth);
    std::vector<double> dv, ve;
    for (std::size_t i = 0; i < out.mesh.numVertices(); ++i) {
      if (out.mesh.visible[i]) dv.push_back(md.distance(out.mesh.positions[i]));
      ve.push_back((out.mesh.velocities[i] - v).norm() / v.norm());
    }
    ASSERT_FALSE(dv.empty());
    const double size = 0.4;
    EXPECT_LT(distanceStats(dv).median, 0.01 * size) << "frame " << k;
    EXPECT_LT(distanceStats(ve).max, 1e-3) << "frame " << k;  // translation is rigid: exact up to CG tolerance
  }
}

// Stereo missing (or far off) with a previous shape: the advected prediction is published.
TEST(ShapePrediction, MissingStereoPublishesPrediction) {
  ShapePredictor sp(fastParams());
  const Eigen::Vector3f v(0.3f, 0.f, 0.f);
  const CompletionOutput first = sp.process(movingEllipsoidFrame(0.0, v));
  ASSERT_TRUE(first.error.empty());
  CompletionFrame empty = movingEllipsoidFrame(0.1, v);
  empty.stereo = OrientedPoints();
  const CompletionOutput pred = sp.process(empty);
  ASSERT_TRUE(pred.error.empty()) << pred.error;
  EXPECT_TRUE(pred.predicted_only);
  EXPECT_NE(pred.note.find("stereo missing"), std::string::npos) << pred.note;
  ASSERT_EQ(pred.mesh.numVertices(), first.mesh.numVertices());
  for (std::size_t i = 0; i < pred.mesh.numVertices(); ++i) {
    EXPECT_LT((pred.mesh.positions[i] - first.mesh.positions[i] - 0.1f * v).norm(), 1e-5f);
  }
  // Stereo of a far-away object: also the prediction.
  CompletionFrame far = movingEllipsoidFrame(0.2, v);
  for (auto& p : far.stereo.points) p.z() += 0.5f;
  const CompletionOutput out = sp.process(far);
  EXPECT_TRUE(out.predicted_only);
  EXPECT_NE(out.note.find("far from the prediction"), std::string::npos) << out.note;
}

// Bad input: no crash, a clear error, the previous shape kept for the next prediction.
TEST(ShapePrediction, BadInputKeepsPreviousShape) {
  ShapePredictor sp(fastParams());
  CompletionFrame none = movingEllipsoidFrame(0.0, Eigen::Vector3f::Zero());
  none.stereo = OrientedPoints();
  CompletionOutput out = sp.process(none);
  EXPECT_NE(out.error.find("stereo missing"), std::string::npos) << out.error;
  EXPECT_FALSE(sp.hasPrevious());

  ASSERT_TRUE(sp.process(movingEllipsoidFrame(0.0, Eigen::Vector3f::Zero())).error.empty());
  const std::size_t nv = sp.previous().numVertices();
  // NaN normals everywhere: every point is dropped, the prediction is published.
  CompletionFrame nan = movingEllipsoidFrame(0.1, Eigen::Vector3f::Zero());
  for (auto& n : nan.stereo.normals) n.x() = std::nanf("");
  out = sp.process(nan);
  EXPECT_TRUE(out.error.empty());
  EXPECT_TRUE(out.predicted_only);
  EXPECT_EQ(sp.previous().numVertices(), nv);
  // Empty silhouettes: no carving (it would delete the object), still a closed mesh.
  CompletionFrame nomask = movingEllipsoidFrame(0.2, Eigen::Vector3f::Zero());
  nomask.left_mask.setTo(0);
  nomask.right_mask = cv::Mat();
  out = sp.process(nomask);
  ASSERT_TRUE(out.error.empty()) << out.error;
  EXPECT_NE(out.note.find("left mask missing/empty"), std::string::npos) << out.note;
  EXPECT_EQ(out.carved_nodes, 0);
  EXPECT_TRUE(analyzeTopology(out.mesh).watertight());
  // Coplanar stereo (and no silhouette for viewing lines): error, previous shape kept.
  ShapePredictionParams p = fastParams();
  p.use_prediction = false;
  ShapePredictor flat(p);
  CompletionFrame plane = movingEllipsoidFrame(0.0, Eigen::Vector3f::Zero());
  plane.left_mask = cv::Mat();
  for (auto& q : plane.stereo.points) q.z() = 1.4f;
  out = flat.process(plane);
  EXPECT_NE(out.error.find("coplanar"), std::string::npos) << out.error;
  EXPECT_TRUE(out.mesh.empty());
  // Invalid camera.
  CompletionFrame nocam = movingEllipsoidFrame(0.3, Eigen::Vector3f::Zero());
  nocam.camera = StereoCamera();
  EXPECT_NE(sp.process(nocam).error.find("camera"), std::string::npos);
}

// Volume preservation: with a shrinking silhouette-carved input the volume stays within the
// tolerance of the first frame's when the option is on.
TEST(ShapePrediction, VolumePreservationHoldsTheFirstVolume) {
  ShapePredictionParams p = fastParams();
  p.preserve_volume = true;
  p.volume_tolerance = 0.02;
  ShapePredictor sp(p);
  const CompletionOutput first = sp.process(movingEllipsoidFrame(0.0, Eigen::Vector3f::Zero()));
  ASSERT_TRUE(first.error.empty());
  // Second frame: a smaller object (radii 0.85x, volume 0.61x) at the same place.
  const auto s = makeEllipsoidScene(Eigen::Vector3f(-0.1f, 0.f, 1.5f), Eigen::Vector3f(0.17f, 0.1275f, 0.153f), 48);
  CompletionFrame f;
  f.stamp = 0.1;
  f.camera = testCamera();
  f.stereo = s.visible;
  f.left_mask = s.left_mask;
  f.right_mask = s.right_mask;
  p.use_prediction = false;  // complete this frame from its own stereo only
  sp.setParams(p);
  const CompletionOutput out = sp.process(f);
  ASSERT_TRUE(out.error.empty()) << out.error;
  EXPECT_NEAR(out.volume / first.volume, 1.0, 0.03) << out.note;
  EXPECT_TRUE(analyzeTopology(out.mesh).watertight());
}
