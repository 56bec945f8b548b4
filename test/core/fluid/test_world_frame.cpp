// Where fiv_world comes from (world_frame.h): the input's transform, the background's floor, or
// nowhere with one line that names the frame and how to give it. A pitched, rolled camera sees a
// floor slab and a back wall (meshes in the camera frame, as the stereo stage's background).
#include "fluid_in_video/fluid/world_frame.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fiv;
using namespace fiv::fluid;

namespace {

constexpr double kPitch = 20.0, kRoll = 4.0, kHeight = 1.4;

Eigen::Isometry3d worldFromCamera() {
  const double pitch = kPitch * M_PI / 180, roll = kRoll * M_PI / 180;
  Eigen::Matrix3d R;  // columns: the camera's axes (x right, y down, z forward) in the world
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(1) = Eigen::Vector3d(0, -std::sin(pitch), -std::cos(pitch));
  R.col(2) = Eigen::Vector3d(0, std::cos(pitch), -std::sin(pitch));
  R = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0, 0, kHeight);
  return T;
}

Mesh inCamera(Mesh m) {
  const Eigen::Isometry3d T = worldFromCamera().inverse();
  transformMesh(T.rotation().cast<float>(), T.translation().cast<float>(), &m);
  return m;
}

Mesh room() {
  Mesh m = makeBox(Eigen::Vector3f(-2.0f, 0.5f, -0.1f), Eigen::Vector3f(2.0f, 4.0f, 0.0f));
  appendMesh(makeBox(Eigen::Vector3f(-2.0f, 4.0f, 0.0f), Eigen::Vector3f(2.0f, 4.2f, 2.5f)), &m);
  return inCamera(m);
}

}  // namespace

TEST(WorldFrame, EstimatedFromTheFloorWhenTheInputHasNone) {
  const Mesh bg = room();
  const WorldFrameDecision d = decideWorldFrame(nullptr, &bg, WorldFrameParams());
  ASSERT_EQ(d.source, WorldFrameDecision::Source::kFloor) << d.line;
  EXPECT_FALSE(d.error);
  // Camera points map to the world as the true transform maps them, up to the free yaw and the
  // origin on the floor below the camera: heights and the up vector agree.
  const Eigen::Isometry3d T = worldFromCamera();
  for (const Eigen::Vector3d p : {Eigen::Vector3d(0.3, 0.2, 2.0), Eigen::Vector3d(-1.0, 0.5, 4.0)}) {
    EXPECT_NEAR((d.world_from_camera * p).z(), (T * p).z(), 0.005) << p.transpose();
  }
  double pitch = 0, roll = 0, true_pitch = 0, true_roll = 0;
  cameraPitchRoll(d.world_from_camera, &pitch, &roll);
  cameraPitchRoll(T, &true_pitch, &true_roll);
  EXPECT_NEAR(true_pitch, kPitch, 1e-9);  // the optical axis, whatever the roll about it
  EXPECT_NEAR(true_roll, -std::asin(std::sin(kRoll * M_PI / 180) * std::cos(kPitch * M_PI / 180)) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(pitch, true_pitch, 0.3);
  EXPECT_NEAR(roll, true_roll, 0.3);
  EXPECT_NE(d.line.find("floor plane"), std::string::npos) << d.line;
  EXPECT_NE(d.line.find("1.40 m above the floor"), std::string::npos) << d.line;
  EXPECT_NE(d.line.find("pitched 20.0 deg down"), std::string::npos) << d.line;
}

TEST(WorldFrame, TheInputsTransformIsKept) {
  const Mesh bg = room();
  const Eigen::Isometry3d T = worldFromCamera();
  const WorldFrameDecision d = decideWorldFrame(&T, &bg, WorldFrameParams());
  EXPECT_EQ(d.source, WorldFrameDecision::Source::kInput);
  EXPECT_TRUE(d.world_from_camera.isApprox(T));
  EXPECT_NE(d.line.find("0.0"), std::string::npos) << d.line;  // the floor agrees within 0.1 deg
}

TEST(WorldFrame, NoFloorGivesOneErrorNamingTheFrameAndHowToGiveIt) {
  WorldFrameParams p;
  p.how_to_give = "pipeline.launch world_transform:=\"x y z yaw pitch roll\"";
  const Mesh wall = inCamera(makeBox(Eigen::Vector3f(-2.0f, 4.0f, 0.0f), Eigen::Vector3f(2.0f, 4.2f, 2.5f)));
  WorldFrameDecision d = decideWorldFrame(nullptr, &wall, p);
  EXPECT_EQ(d.source, WorldFrameDecision::Source::kNone);
  EXPECT_TRUE(d.error);
  EXPECT_NE(d.line.find("no fiv_world -> stereo_left_optical"), std::string::npos) << d.line;
  EXPECT_NE(d.line.find("no floor plane"), std::string::npos) << d.line;
  EXPECT_NE(d.line.find("world_transform:="), std::string::npos) << d.line;
  d = decideWorldFrame(nullptr, nullptr, p);
  EXPECT_TRUE(d.error);
  EXPECT_NE(d.line.find("no background geometry"), std::string::npos) << d.line;
  p.estimate = false;
  const Mesh bg = room();
  d = decideWorldFrame(nullptr, &bg, p);
  EXPECT_TRUE(d.error);
  EXPECT_NE(d.line.find("off"), std::string::npos) << d.line;
}
