#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/emitter_messages.h"
#include "fiv_ros/tf_lookup.h"

#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/common/tf_pose.h"

#include <gtest/gtest.h>
#include <tf2_eigen/tf2_eigen.h>

#include <cmath>
#include <random>

TEST(Conversions, MeshRoundTripIsExact) {
  fiv::Mesh m = fiv::makeEllipsoid(Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0.2f, 0.3f, 0.4f), 6, 12);
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    m.velocities.emplace_back(0.1f * i, 0, -1);
    m.visible.push_back(i % 3 == 0);
  }
  fluid_in_video::Mesh msg;
  fiv::meshToMsg(m, &msg);
  EXPECT_EQ(msg.positions.size(), 3 * m.positions.size());
  fiv::Mesh back;
  std::string error;
  ASSERT_TRUE(fiv::msgToMesh(msg, &back, &error)) << error;
  ASSERT_EQ(back.positions.size(), m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_EQ(back.positions[i], m.positions[i]);
    EXPECT_EQ(back.normals[i], m.normals[i]);
    EXPECT_EQ(back.velocities[i], m.velocities[i]);
    EXPECT_EQ(back.visible[i], m.visible[i]);
  }
  EXPECT_EQ(back.triangles, m.triangles);
}

TEST(Conversions, MalformedMeshMessagesAreRejected) {
  fluid_in_video::Mesh msg;
  fiv::meshToMsg(fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones()), &msg);
  fiv::Mesh out;
  std::string error;
  fluid_in_video::Mesh bad = msg;
  bad.positions.pop_back();
  EXPECT_FALSE(fiv::msgToMesh(bad, &out, &error));
  bad = msg;
  bad.triangles[5] = 1000;
  EXPECT_FALSE(fiv::msgToMesh(bad, &out, &error));
  EXPECT_NE(error.find("1000"), std::string::npos);
  bad = msg;
  bad.visible.assign(3, 1);
  EXPECT_FALSE(fiv::msgToMesh(bad, &out, &error));
}

TEST(Conversions, MarkerHasThreePointsPerTriangle) {
  const fiv::Mesh m = fiv::makeBox(Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones());
  visualization_msgs::Marker marker;
  fiv::meshToMarker(m, fiv::MeshColoring::kUniform, 1, 0, 0, 1, 1, &marker);
  EXPECT_EQ(marker.type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(marker.points.size(), 36u);
  EXPECT_TRUE(marker.colors.empty());
}

TEST(Conversions, VoxelGridRoundTrip) {
  fiv::VoxelGrid g;
  g.origin = Eigen::Vector3f(1, 2, 3);
  g.voxel_size = 0.05f;
  g.quantity = "density";
  g.resize(Eigen::Vector3i(3, 4, 5), 0.25f);
  fluid_in_video::VoxelGrid msg;
  fiv::voxelGridToMsg(g, &msg);
  fiv::VoxelGrid back;
  ASSERT_TRUE(fiv::msgToVoxelGrid(msg, &back));
  EXPECT_EQ(back.dims, g.dims);
  EXPECT_EQ(back.data, g.data);
  EXPECT_EQ(back.quantity, "density");
  msg.data.pop_back();
  EXPECT_FALSE(fiv::msgToVoxelGrid(msg, &back));
}

TEST(CameraConversions, CameraInfoRoundTripAndErrors) {
  fiv::StereoCamera cam;
  cam.fx = cam.fy = 320;
  cam.cx = cam.cx_right = 159.5;
  cam.cy = 119.5;
  cam.baseline = 0.12;
  cam.width = 320;
  cam.height = 240;
  sensor_msgs::CameraInfo l, r;
  fiv::stereoCameraToCameraInfo(cam, &l, &r);
  fiv::StereoCamera back;
  std::string error;
  ASSERT_TRUE(fiv::cameraInfoToStereoCamera(l, r, &back, &error)) << error;
  EXPECT_NEAR(back.baseline, 0.12, 1e-12);
  EXPECT_NEAR(back.fx, 320, 1e-12);
  EXPECT_EQ(back.width, 320);
  // Drivers often give each camera_info its own optical frame: must not abort.
  r.header.frame_id = "stereo_right_optical";
  l.header.frame_id = "stereo_left_optical";
  ASSERT_TRUE(fiv::cameraInfoToStereoCamera(l, r, &back, &error)) << error;
  sensor_msgs::CameraInfo uncal = l;
  uncal.K.fill(0);
  EXPECT_FALSE(fiv::cameraInfoToStereoCamera(uncal, r, &back, &error));
  sensor_msgs::CameraInfo small = r;
  small.width = 160;
  EXPECT_FALSE(fiv::cameraInfoToStereoCamera(l, small, &back, &error));
  EXPECT_NE(error.find("160"), std::string::npos);
}

// The offline pipeline's world pose (tfPose) and the compositor nodelet's (the forward lookup,
// inverted by Eigen) are the same numbers, bit for bit; tf's own inverse lookup is not.
TEST(TfLookup, ForwardLookupIsTheTfPoseAndItsInverseMatchesEigens) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int tf_inverse_differs = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Isometry3d T = Eigen::Translation3d(u(rng), u(rng), 1.5 + u(rng)) * Eigen::AngleAxisd(3.0 * u(rng), axis);
    tf2_ros::Buffer tf;
    geometry_msgs::TransformStamped m = tf2::eigenToTransform(T);
    m.header.frame_id = "fiv_world";
    m.child_frame_id = "stereo_left_optical";
    ASSERT_TRUE(tf.setTransform(m, "test", true));
    Eigen::Isometry3d world_from_camera, camera_from_world;
    std::string why;
    ASSERT_TRUE(fiv::lookupPose(tf, "fiv_world", "stereo_left_optical", ros::Time(0), 0.0, &world_from_camera, &why))
        << why;
    ASSERT_TRUE(fiv::lookupPose(tf, "stereo_left_optical", "fiv_world", ros::Time(0), 0.0, &camera_from_world, &why));
    EXPECT_TRUE(world_from_camera.matrix() == fiv::tfPose(T).matrix());
    EXPECT_TRUE(world_from_camera.inverse().matrix() == fiv::tfPose(T).inverse().matrix());
    EXPECT_LT((camera_from_world.matrix() - fiv::tfPose(T).inverse().matrix()).norm(), 1e-12);
    tf_inverse_differs += camera_from_world.matrix() != fiv::tfPose(T).inverse().matrix();
  }
  EXPECT_GT(tf_inverse_differs, 100);  // why the nodelet inverts the forward lookup itself
  Eigen::Isometry3d same;
  std::string why;
  tf2_ros::Buffer empty;
  EXPECT_TRUE(fiv::lookupPose(empty, "a", "a", ros::Time(0), 0.0, &same, &why));
  EXPECT_TRUE(same.matrix() == Eigen::Matrix4d::Identity());
  EXPECT_FALSE(fiv::lookupPose(empty, "a", "b", ros::Time(1), 0.0, &same, &why));
  EXPECT_NE(why.find("a <- b"), std::string::npos) << why;
}

TEST(EmitterMessages, PoseRoundTripAndBadPoses) {
  const Eigen::Vector3d p(0.25, -0.1, 1.0), d = Eigen::Vector3d(1, 0, -1).normalized();
  const geometry_msgs::Pose pose = fiv::emitterPose(p, 3.0 * d);
  Eigen::Vector3d p2, d2;
  ASSERT_TRUE(fiv::poseToEmitter(pose, &p2, &d2));
  EXPECT_LT((p2 - p).norm(), 1e-12);
  EXPECT_LT((d2 - d).norm(), 1e-12);
  geometry_msgs::Pose zero = pose;
  zero.orientation.x = zero.orientation.y = zero.orientation.z = zero.orientation.w = 0.0;
  EXPECT_FALSE(fiv::poseToEmitter(zero, &p2, &d2));
  geometry_msgs::Pose nan = pose;
  nan.position.y = std::nan("");
  EXPECT_FALSE(fiv::poseToEmitter(nan, &p2, &d2));
  const visualization_msgs::Marker off = fiv::emitterMarker(3, "fiv_world", ros::Time(2), p, d, 0.08, 1.5, false);
  EXPECT_EQ(off.id, 3);
  EXPECT_EQ(off.action, visualization_msgs::Marker::DELETE);
  EXPECT_DOUBLE_EQ(off.scale.x, 0.3);  // 0.2 s of travel at 1.5 m/s
  const visualization_msgs::InteractiveMarker im = fiv::emitterInteractiveMarker("emitter_3", "fiv_world", 0.3, p, d, 0.08, true);
  EXPECT_EQ(im.controls.size(), 7u);  // the body (menu) and move / rotate about three axes
  EXPECT_EQ(im.description, "emitter_3");
}
