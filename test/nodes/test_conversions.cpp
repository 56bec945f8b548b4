#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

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
