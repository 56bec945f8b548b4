// Scene anchors (scene_anchors.h) and the anchored scene (anchored_scene.h) on a constructed
// room: a pitched, rolled camera sees a floor 0.1 m above the world's z = 0 (as when fiv_world
// comes from the bag and not from this floor), a back wall and a box walking +x.
#include "fluid_in_video/fluid/anchored_scene.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/scene_anchors.h"
#include "fluid_in_video/fluid/scene_placement.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fiv;
using namespace fiv::fluid;

namespace {

constexpr double kFloorZ = 0.1;

// world <- camera: camera at (0, 0, 1.4), looking along +y, pitched 20 deg down, rolled 4 deg.
Eigen::Isometry3d worldFromCamera() {
  const double pitch = 20 * M_PI / 180, roll = 4 * M_PI / 180;
  Eigen::Matrix3d R;  // columns: the camera's axes (x right, y down, z forward) in the world
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(1) = Eigen::Vector3d(0, -std::sin(pitch), -std::cos(pitch));
  R.col(2) = Eigen::Vector3d(0, std::cos(pitch), -std::sin(pitch));
  R = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0, 0, 1.4);
  return T;
}

// Floor slab (top at kFloorZ) and back wall at y = 4, in the camera frame.
Mesh roomInCamera() {
  Mesh room = makeBox(Eigen::Vector3f(-2.0f, 0.5f, kFloorZ - 0.1f), Eigen::Vector3f(2.0f, 4.0f, kFloorZ));
  appendMesh(makeBox(Eigen::Vector3f(-2.0f, 4.0f, kFloorZ), Eigen::Vector3f(2.0f, 4.2f, 2.5f)), &room);
  const Eigen::Isometry3d T = worldFromCamera().inverse();
  transformMesh(T.rotation().cast<float>(), T.translation().cast<float>(), &room);
  return room;
}

// The walking object: a 0.4 x 0.3 x 1.2 m box standing on the floor, at x0 + 0.3 t, y = 2.
Mesh objectAt(double t) {
  const float x = float(-0.5 + 0.3 * t);
  Mesh m = makeBox(Eigen::Vector3f(x - 0.2f, 1.85f, kFloorZ), Eigen::Vector3f(x + 0.2f, 2.15f, kFloorZ + 1.2f));
  m.velocities.assign(m.positions.size(), Eigen::Vector3f(0.3f, 0.0f, 0.0f));
  return m;
}

AnchoredScene defaultLikeScene() {
  AnchoredScene s;
  s.domain.fit = true;
  s.domain.margin = 0.4;
  s.pool.enabled = true;
  s.pool.depth = 0.12;
  AnchoredEmitter pour;
  pour.anchor = Anchor::kObjectTop;
  pour.follow = true;
  pour.emitter.position = Eigen::Vector3d(0, 0, 0.5);
  pour.emitter.direction = Eigen::Vector3d(0, 0, -1);
  pour.emitter.radius = 0.05;
  pour.emitter.speed = 1.0;
  pour.emitter.rate = M_PI * 0.05 * 0.05 * 1.0;
  s.emitters.push_back(pour);
  return s;
}

}  // namespace

TEST(SceneAnchors, FloorAndExtentOfABackgroundSeenByAPitchedCamera) {
  AnchorTracker tracker;
  EXPECT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  const SceneAnchors a = tracker.anchors();
  ASSERT_TRUE(a.have_floor);
  EXPECT_LT(std::acos(a.floor_up.z()) * 180 / M_PI, 0.5);          // level
  EXPECT_NEAR(a.floorHeightAt(0.3, 2.0), kFloorZ, 0.005);
  EXPECT_NEAR(a.floorHeightAt(-1.5, 3.5), kFloorZ, 0.005);
  ASSERT_TRUE(a.have_background);
  // The room: x -2..2, y 0.5..4.2 (quantiles cut little of a mesh of 16 corners).
  EXPECT_NEAR(a.background_box.min().x(), -2.0, 1e-4);
  EXPECT_NEAR(a.background_box.max().y(), 4.2, 1e-4);
  EXPECT_FALSE(a.have_object);
}

TEST(SceneAnchors, NoFloorInAWallOnlyBackground) {
  AnchorTracker tracker;
  Mesh wall = makeBox(Eigen::Vector3f(-2.0f, 4.0f, 0.0f), Eigen::Vector3f(2.0f, 4.2f, 2.5f));
  const Eigen::Isometry3d T = worldFromCamera().inverse();
  transformMesh(T.rotation().cast<float>(), T.translation().cast<float>(), &wall);
  const std::string err = tracker.setBackground(wall, worldFromCamera());
  EXPECT_NE(err.find("no floor"), std::string::npos) << err;
  EXPECT_FALSE(tracker.anchors().have_floor);
  EXPECT_TRUE(tracker.anchors().have_background);
}

TEST(SceneAnchors, ObjectPathFromItsMotionStopsAtTheWalls) {
  AnchorParams p;
  p.path_horizon = 2.0;
  AnchorTracker tracker(p);
  tracker.addObject(objectAt(0.0), 10.0);
  SceneAnchors a = tracker.anchors();
  ASSERT_TRUE(a.have_object);
  // One frame: the heading is the vertices' median velocity, 0.3 m/s along x.
  EXPECT_NEAR(a.object_velocity.x(), 0.3, 1e-6);
  EXPECT_NEAR(a.object_path.max().x(), -0.3 + 0.6, 1e-5);
  EXPECT_NEAR(a.objectTop().z(), kFloorZ + 1.2, 1e-5);
  tracker.addObject(objectAt(0.5), 10.5);
  a = tracker.anchors();
  EXPECT_EQ(a.object_frames, 2);
  EXPECT_NEAR(a.object_velocity.x(), 0.3, 1e-5);  // from the two boxes' centres
  EXPECT_NEAR(a.object_box.min().x(), -0.7, 1e-5);
  EXPECT_NEAR(a.object_path.max().x(), -0.15 + 0.6, 1e-5);  // the newest box moved on 2 s
  // A long horizon: the path ends at the room's wall (x = 2).
  AnchorParams far = p;
  far.path_horizon = 60.0;
  AnchorTracker t2(far);
  t2.setBackground(roomInCamera(), worldFromCamera());
  t2.addObject(objectAt(0.0), 0.0);
  EXPECT_NEAR(t2.anchors().object_path.max().x(), 2.0, 1e-4);
}

TEST(AnchoredScene, DefaultSceneIsFittedToTheFloorThePathAndThePour) {
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(objectAt(0.0), 0.0);
  const SceneAnchors a = tracker.anchors();
  const AnchoredScene scene = defaultLikeScene();
  ResolvedScene r;
  ASSERT_EQ(resolveScene(scene, a, waterPreset(), &r), "");
  const FluidParams& p = r.params;
  // The bottom is the floor; the sides are the path plus the margin; the top is above the pour.
  EXPECT_NEAR(p.domain_min.z(), kFloorZ, 0.01);
  EXPECT_NEAR(p.domain_min.x(), a.object_path.min().x() - 0.4, 1e-9);
  EXPECT_NEAR(p.domain_max.x(), a.object_path.max().x() + 0.4, 1e-9);
  EXPECT_NEAR(p.domain_min.y(), 1.85 - 0.4, 1e-5);
  EXPECT_GE(p.domain_max.z(), kFloorZ + 1.2 + 0.5 + 0.25 - 1e-6);
  EXPECT_LE(p.cells().prod(), scene.domain.max_cells);
  // The pool covers the grid's floor (the box rounded up to whole cells), 0.12 m deep.
  ASSERT_EQ(r.volumes.size(), 1u);
  EXPECT_EQ(r.volumes[0].shape.min_corner.head<2>(), p.domain_min.head<2>());
  const Eigen::Vector3d grid_max = p.domain_min + p.voxel_size * p.cells().cast<double>();
  EXPECT_EQ(r.volumes[0].shape.max_corner.head<2>(), grid_max.head<2>());
  EXPECT_GE(grid_max.x(), p.domain_max.x());
  EXPECT_GE(grid_max.y(), p.domain_max.y());
  EXPECT_NEAR(r.volumes[0].shape.max_corner.z(), kFloorZ + 0.12, 0.01);
  // The pour: 0.5 m above the top of the newest box, pointing down.
  ASSERT_EQ(r.emitters.size(), 1u);
  EXPECT_NEAR(r.emitters[0].position.x(), -0.5, 1e-5);
  EXPECT_NEAR(r.emitters[0].position.z(), kFloorZ + 1.7, 1e-5);
  EXPECT_NE(r.summary.find("following object_top"), std::string::npos) << r.summary;

  // The solver takes it as it is.
  FluidSolver solver(p);
  ASSERT_TRUE(solver.ok()) << solver.error();
  EXPECT_EQ(solver.addVolume(r.volumes[0]), "");
  EXPECT_EQ(solver.addEmitter(r.emitters[0]), "");
}

TEST(AnchoredScene, TheFollowingPourStaysAboveTheObjectAlongItsPath) {
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(objectAt(0.0), 0.0);
  const AnchoredScene scene = defaultLikeScene();
  ResolvedScene r;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
  for (double t : {0.5, 1.0, 1.5, 2.0}) {
    tracker.addObject(objectAt(t), t);
    const std::vector<FollowedEmitter> f = followEmitters(scene, tracker.anchors(), r);
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].index, 0u);
    EXPECT_NEAR(f[0].position.x(), -0.5 + 0.3 * t, 1e-5) << "t " << t;  // inside the domain along the path
    EXPECT_NEAR(f[0].position.z(), kFloorZ + 1.7, 1e-5);
  }
}

TEST(AnchoredScene, ThePourGoesOntoTheLargestPartWhereItIsHighest) {
  // Two objects: a tall crate and a small ball beside it. The domain holds both; the pour is
  // above the crate's highest corner region, not above the middle of the two.
  Mesh both = makeBox(Eigen::Vector3f(0.5f, 2.0f, kFloorZ), Eigen::Vector3f(1.0f, 2.5f, kFloorZ + 0.8f));
  appendMesh(makeEllipsoid(Eigen::Vector3f(-0.6f, 1.8f, kFloorZ + 0.3f), Eigen::Vector3f(0.15f, 0.15f, 0.15f)), &both);
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(both, 0.0);
  const SceneAnchors a = tracker.anchors();
  EXPECT_NEAR(a.main_box.min().x(), 0.5, 1e-5);
  EXPECT_NEAR(a.objectTop().x(), 0.75, 1e-5);
  EXPECT_NEAR(a.objectTop().z(), kFloorZ + 0.8, 1e-5);
  ResolvedScene r;
  ASSERT_EQ(resolveScene(defaultLikeScene(), a, waterPreset(), &r), "");
  EXPECT_NEAR(r.emitters[0].position.x(), 0.75, 1e-5);
  EXPECT_NEAR(r.emitters[0].position.y(), 2.25, 1e-5);
  EXPECT_LE(r.params.domain_min.x(), -0.75 - 0.4 + 1e-6);  // the ball is inside, with the margin
}

TEST(AnchoredScene, PoolReachesTheOpenSidesAndStaysOffTheTop) {
  // The pool filling the domain's floor meets the side faces (the compositor continues the
  // liquid across them) and never reaches the top face: after 0.5 s of simulation the bottom
  // cells along every side are liquid and the top layer is dry.
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(objectAt(0.0), 0.0);
  AnchoredScene scene = defaultLikeScene();
  scene.emitters.clear();
  scene.domain.margin = 0.2;
  FluidParams base = waterPreset();
  base.voxel_size = 0.08;
  ResolvedScene r;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), base, &r), "");
  FluidSolver solver(r.params);
  ASSERT_TRUE(solver.ok()) << solver.error();
  ASSERT_EQ(solver.addVolume(r.volumes[0]), "");
  const double v0 = solver.particleVolume();
  solver.advanceTo(0.5);
  const VoxelGrid phi = solver.liquidLevelSet();
  const int nx = phi.dims.x(), ny = phi.dims.y(), nz = phi.dims.z();
  int wet_sides = 0, sides = 0, wet_top = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (i == 0 || j == 0 || i == nx - 1 || j == ny - 1) {
        ++sides;
        wet_sides += phi.at(i, j, 0) < 0;
      }
      wet_top += phi.at(i, j, nz - 1) < 0;
    }
  EXPECT_EQ(wet_sides, sides);
  EXPECT_EQ(wet_top, 0);
  EXPECT_NEAR(solver.particleVolume(), v0, 1e-9);  // nothing left through the walls
}

TEST(AnchoredScene, MissingAnchorsAreNamed) {
  SceneAnchors none;
  AnchoredScene scene = defaultLikeScene();
  ResolvedScene r;
  std::string err = resolveScene(scene, none, waterPreset(), &r);
  EXPECT_NE(err.find("no object mesh"), std::string::npos) << err;

  // A floor anchor without a floor stands on the object's lowest point, and says so.
  AnchorTracker tracker;
  tracker.addObject(objectAt(0.0), 0.0);
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
  EXPECT_NEAR(r.params.domain_min.z(), kFloorZ, 1e-5);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("no floor plane"), std::string::npos) << r.notes[0];

  AnchoredScene bad;
  AnchoredEmitter e;
  e.follow = true;  // a world anchor cannot be followed
  bad.emitters.push_back(e);
  EXPECT_NE(bad.validate().find("follow needs an object anchor"), std::string::npos);
}

TEST(AnchoredScene, VoxelGrowsToKeepTheCellBudget) {
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(objectAt(0.0), 0.0);
  AnchoredScene scene = defaultLikeScene();
  scene.pool.around_background = true;  // the whole room: 4 x 3.7 m
  scene.domain.max_cells = 20000;
  ResolvedScene r;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
  EXPECT_LE(r.params.cells().prod(), 20000);
  EXPECT_GT(r.params.cells().prod(), 20000 * 0.9);
  EXPECT_GT(r.params.voxel_size, 0.04);
  EXPECT_NEAR(r.params.domain_min.x(), -2.0, 1e-4);
  EXPECT_NEAR(r.params.domain_max.y(), 4.2, 1e-4);
  bool noted = false;
  for (const std::string& n : r.notes) noted |= n.find("voxel size") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(AnchoredScene, ObjectCellsSetTheVoxelAcrossTheObject) {
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  tracker.addObject(objectAt(0.0), 0.0);
  AnchoredScene scene = defaultLikeScene();
  scene.domain.max_cells = 20000;
  scene.domain.object_cells = 40;
  ResolvedScene r;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
  // The object is 0.4 m wide along x: 1 cm cells, beyond the cell budget, the same box.
  EXPECT_NEAR(r.params.voxel_size, 0.4 / 40, 1e-4);
  EXPECT_GT(r.params.cells().prod(), 20000);
  EXPECT_NEAR(r.params.domain_min.x(), tracker.anchors().object_path.min().x() - 0.4, 1e-9);
  bool noted = false;
  for (const std::string& n : r.notes) noted |= n.find("40 cells across the object") != std::string::npos;
  EXPECT_TRUE(noted);
  // Coarser than the preset's voxel: the preset's stays.
  scene.domain.object_cells = 5;
  scene.domain.max_cells = 10000000;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
  EXPECT_DOUBLE_EQ(r.params.voxel_size, waterPreset().voxel_size);
  scene.domain.object_cells = -1;
  EXPECT_NE(resolveScene(scene, tracker.anchors(), waterPreset(), &r), "");
}

TEST(AnchoredScene, WorldPlacementsAreKeptAsGiven) {
  AnchoredScene scene;
  AnchoredVolume ball;
  ball.volume.shape.type = ShapeType::kSphere;
  ball.volume.shape.centre = Eigen::Vector3d(0.1, 0.2, 0.5);
  ball.volume.shape.radius = 0.2;
  scene.volumes.push_back(ball);
  EXPECT_FALSE(scene.anchored());
  ResolvedScene r;
  const FluidParams base = waterPreset();
  ASSERT_EQ(resolveScene(scene, SceneAnchors(), base, &r), "");
  EXPECT_EQ(r.params.domain_min, base.domain_min);
  EXPECT_EQ(r.params.domain_max, base.domain_max);
  ASSERT_EQ(r.volumes.size(), 1u);
  EXPECT_EQ(r.volumes[0].shape.centre, ball.volume.shape.centre);
  // The same ball relative to the floor at 0.1 m: lifted by it.
  AnchorTracker tracker;
  ASSERT_EQ(tracker.setBackground(roomInCamera(), worldFromCamera()), "");
  scene.volumes[0].anchor = Anchor::kFloor;
  ASSERT_EQ(resolveScene(scene, tracker.anchors(), base, &r), "");
  EXPECT_NEAR(r.volumes[0].shape.centre.z(), 0.5 + kFloorZ, 0.005);
}

TEST(ScenePlacement, PlacedAfterTheObjectFramesItNeeds) {
  AnchorParams p;
  p.min_object_frames = 3;
  ScenePlacement placement(defaultLikeScene(), p);
  EXPECT_FALSE(placement.ready());
  EXPECT_NE(placement.waitingFor().find("3 more object meshes"), std::string::npos) << placement.waitingFor();
  EXPECT_EQ(placement.setBackground(roomInCamera(), worldFromCamera()), "");
  placement.addObject(Mesh(), 0.0);  // a background frame's empty mesh counts for nothing
  for (int i = 0; i < 2; ++i) placement.addObject(objectAt(i / 15.0), i / 15.0);
  EXPECT_FALSE(placement.ready());
  EXPECT_NE(placement.place(waterPreset()).find("1 more object mesh"), std::string::npos);
  placement.addObject(objectAt(2 / 15.0), 2 / 15.0);
  ASSERT_TRUE(placement.ready());
  ASSERT_EQ(placement.place(waterPreset()), "");
  EXPECT_TRUE(placement.placed());
  // The heading comes from the three boxes: 0.3 m/s along x.
  EXPECT_NEAR(placement.anchors().object_velocity.x(), 0.3, 1e-4);
  FluidSolver solver(placement.resolved().params);
  ASSERT_TRUE(solver.ok());
  EXPECT_EQ(addScene(placement.resolved(), &solver), "");
  EXPECT_EQ(solver.emitters().size(), 1u);
  EXPECT_GT(solver.particleVolume(), 0.0);
  placement.addObject(objectAt(0.5), 0.5);
  ASSERT_EQ(placement.follow().size(), 1u);
  EXPECT_NEAR(placement.follow()[0].position.x(), -0.5 + 0.15, 1e-5);
  placement.reset();  // a new sequence: placed again from new object frames
  EXPECT_FALSE(placement.placed());
  EXPECT_FALSE(placement.ready());
  // A scene in world coordinates is ready at once.
  ScenePlacement fixed;
  EXPECT_TRUE(fixed.ready());
  EXPECT_EQ(fixed.place(waterPreset()), "");
}
