// The fluid stage with a scene placed in the footage (fluid_stage.h, scene_placement.h): a
// pitched camera sees a floor slab and a back wall (the background geometry, camera frame) and a
// box walking +x. The stage waits for anchor_frames object meshes (empty outputs, one note), then
// places the pool and the following pour, and the pour stays above the box.
#include "fluid_in_video/fluid/fluid_stage.h"
#include "fluid_in_video/fluid/fluid_solver.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fiv;
using namespace fiv::fluid;

namespace {

Eigen::Isometry3d worldFromCamera() {
  const double pitch = 18 * M_PI / 180;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(1) = Eigen::Vector3d(0, -std::sin(pitch), -std::cos(pitch));
  R.col(2) = Eigen::Vector3d(0, std::cos(pitch), -std::sin(pitch));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0, 0, 1.4);
  return T;
}

Mesh inCamera(Mesh m) {
  const Eigen::Isometry3d T = worldFromCamera().inverse();
  transformMesh(T.rotation().cast<float>(), T.translation().cast<float>(), &m);
  return m;
}

BackgroundGeometryPtr room() {
  auto g = std::make_shared<BackgroundGeometry>();
  Mesh m = makeBox(Eigen::Vector3f(-2.0f, 0.5f, -0.1f), Eigen::Vector3f(2.0f, 4.0f, 0.0f));
  appendMesh(makeBox(Eigen::Vector3f(-2.0f, 4.0f, 0.0f), Eigen::Vector3f(2.0f, 4.2f, 2.5f)), &m);
  g->mesh = inCamera(m);
  return g;
}

// The box at frame k (15 fps), 0.3 m/s along x, in the camera frame as completion gives it.
FluidInput frame(int k, const BackgroundGeometryPtr& bg) {
  const float x = float(-0.4 + 0.3 * k / 15.0);
  FluidInput in;
  in.stamp = 100.0 + k / 15.0;
  in.object = inCamera(makeBox(Eigen::Vector3f(x - 0.2f, 1.9f, 0.0f), Eigen::Vector3f(x + 0.2f, 2.2f, 1.0f)));
  in.object.velocities.assign(in.object.positions.size(), Eigen::Vector3f(0.3f, 0.0f, 0.0f));
  const Eigen::Matrix3f Rc = worldFromCamera().rotation().cast<float>().transpose();
  for (auto& v : in.object.velocities) v = Rc * v;  // camera-frame velocities
  in.world_from_object = worldFromCamera();
  in.background = bg;
  in.world_from_background = worldFromCamera();
  in.want_surface = false;
  return in;
}

FluidStageParams anchoredParams() {
  FluidStageParams p;
  p.fluid.voxel_size = 0.1;
  p.anchored.domain.fit = true;
  p.anchored.domain.margin = 0.3;
  p.anchored.pool.enabled = true;
  p.anchored.pool.depth = 0.25;
  AnchoredEmitter pour;
  pour.anchor = Anchor::kObjectTop;
  pour.follow = true;
  pour.emitter.position = Eigen::Vector3d(0, 0, 0.4);
  pour.emitter.direction = Eigen::Vector3d(0, 0, -1);
  pour.emitter.radius = 0.08;
  pour.emitter.speed = 1.0;
  pour.emitter.rate = 0.02;
  p.anchored.emitters.push_back(pour);
  p.anchors.min_object_frames = 3;
  return p;
}

bool saysIt(const FluidOutput& o, const std::string& text) {
  for (const StageNote& n : o.notes)
    if (n.text.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(FluidStageAnchored, WaitsForTheAnchorsThenPlacesPoolAndPour) {
  FluidStage stage(anchoredParams());
  ASSERT_TRUE(stage.ok()) << stage.error();
  EXPECT_FALSE(stage.placed());
  const BackgroundGeometryPtr bg = room();
  FluidOutput o = stage.process(frame(0, bg));
  EXPECT_FALSE(o.dropped());
  EXPECT_TRUE(o.volume.data.empty());
  EXPECT_TRUE(saysIt(o, "waits for 2 more object meshes")) << (o.notes.empty() ? "" : o.notes.back().text);
  o = stage.process(frame(1, bg));
  EXPECT_TRUE(o.volume.data.empty());
  EXPECT_FALSE(stage.placed());
  o = stage.process(frame(2, bg));
  ASSERT_TRUE(stage.placed());
  EXPECT_TRUE(saysIt(o, "fluid scene: domain")) << (o.notes.empty() ? "" : o.notes.back().text);
  EXPECT_FALSE(o.volume.data.empty());
  EXPECT_EQ(o.sim_time, 0.0);  // the simulation starts at the placing mesh
  const FluidParams& g = stage.placement().resolved().params;
  EXPECT_NEAR(g.domain_min.z(), 0.0, 0.01);  // on the floor
  EXPECT_GT(stage.solver().particleVolume(), 0.0);
  ASSERT_EQ(stage.solver().emitters().size(), 1u);
  for (int k = 3; k < 9; ++k) {
    o = stage.process(frame(k, bg));
    EXPECT_FALSE(o.dropped()) << o.reason;
    const double x = -0.4 + 0.3 * k / 15.0;
    EXPECT_NEAR(stage.solver().emitters()[0].position.x(), x, 1e-4) << "frame " << k;
    EXPECT_NEAR(stage.solver().emitters()[0].position.z(), 1.4, 1e-4);
  }
  EXPECT_GT(o.sim_time, 0.3);
  // A bag loop (stamps jump back more than 1 s): placed again from new object meshes.
  FluidInput again = frame(0, bg);
  again.stamp = 98.0;
  o = stage.process(again);
  EXPECT_FALSE(stage.placed());
  EXPECT_TRUE(o.volume.data.empty());
}

TEST(FluidStageAnchored, AWorldSceneIsPlacedAtOnce) {
  FluidStageParams p;
  p.fluid.domain_min = Eigen::Vector3d(0, 0, 0);
  p.fluid.domain_max = Eigen::Vector3d(0.8, 0.8, 0.8);
  p.fluid.voxel_size = 0.1;
  InitialVolume v;
  v.shape.max_corner = Eigen::Vector3d(0.8, 0.8, 0.2);
  p.scene.volumes.push_back(v);
  FluidStage stage(p);
  ASSERT_TRUE(stage.ok()) << stage.error();
  EXPECT_TRUE(stage.placed());
  EXPECT_NEAR(stage.solver().particleVolume(), 0.8 * 0.8 * 0.2, 1e-9);
}
