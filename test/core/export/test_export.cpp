// Export writers: every file written reads back to what was written (camera JSON, .vdb level set
// and fog volume, PLY meshes with velocities, PNG), and scene.json lists the frames in order.
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/export/camera_json.h"
#include "fluid_in_video/export/frame_exporter.h"
#include "fluid_in_video/export/vdb_export.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace fiv::exporting;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("fiv_test_export_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

CameraExport someCamera() {
  CameraExport c;
  c.width = 320;
  c.height = 240;
  c.K << 300.5, 0, 160.25, 0, 301.0, 119.75, 0, 0, 1;
  c.world_from_camera = Eigen::Translation3d(0.1, -2.0, 1.5) *
                        Eigen::AngleAxisd(-1.9, Eigen::Vector3d(1, 0.1, 0.05).normalized());
  c.camera_frame = "stereo_left_optical";
  return c;
}

// A sphere of radius r as a cell-centred signed distance (negative inside), origin (-0.4,-0.3,0.1).
fiv::VoxelGrid sphereLevelSet(float r) {
  fiv::VoxelGrid g;
  g.origin = Eigen::Vector3f(-0.4f, -0.3f, 0.1f);
  g.voxel_size = 0.05f;
  g.quantity = "level_set";
  g.background = 1.f;
  g.resize(Eigen::Vector3i(16, 14, 12), 0.f);
  const Eigen::Vector3f c = g.centre(8, 7, 6);
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 14; ++y)
      for (int x = 0; x < 16; ++x) g.at(x, y, z) = (g.centre(x, y, z) - c).norm() - r;
  return g;
}

}  // namespace

TEST(CameraJson, RoundTripIsExact) {
  const fs::path d = tempDir("camera");
  CameraExport c = someCamera();
  c.frame = 7;
  c.stamp = 1001.866666667;
  std::string err;
  ASSERT_TRUE(writeCameraJson((d / "c.json").string(), c, &err)) << err;
  CameraExport back;
  ASSERT_TRUE(readCameraJson((d / "c.json").string(), &back, &err)) << err;
  EXPECT_EQ(back.frame, 7);
  EXPECT_DOUBLE_EQ(back.stamp, c.stamp);
  EXPECT_EQ(back.width, 320);
  EXPECT_EQ(back.height, 240);
  EXPECT_LT((back.K - c.K).norm(), 1e-12);
  EXPECT_LT((back.world_from_camera.matrix() - c.world_from_camera.matrix()).norm(), 1e-12);
  EXPECT_EQ(back.camera_frame, "stereo_left_optical");
  // The quaternion in the file is the pose's rotation.
  std::ifstream f(d / "c.json");
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_NE(text.str().find("\"quaternion_xyzw\""), std::string::npos);
  fs::remove_all(d);
}

TEST(CameraJson, RejectsBadCameras) {
  CameraExport c = someCamera();
  c.width = 0;
  EXPECT_FALSE(c.validate().empty());
  c = someCamera();
  c.K(0, 0) = 0;
  EXPECT_FALSE(c.validate().empty());
  c = someCamera();
  c.world_from_camera.linear() *= 2.0;
  EXPECT_FALSE(c.validate().empty());
  std::string err;
  EXPECT_FALSE(writeCameraJson("/nonexistent/dir/c.json", someCamera(), &err));
  EXPECT_FALSE(readCameraJson("/nonexistent/c.json", &c, &err));
}

TEST(VdbExport, LevelSetNarrowBandRoundTrip) {
  const fs::path d = tempDir("vdb_ls");
  const fiv::VoxelGrid g = sphereLevelSet(0.2f);
  const float hw = 3.f, band = hw * g.voxel_size;
  ASSERT_EQ(writeVoxelGridVdb((d / "l.vdb").string(), g, "surface", hw), "");
  fiv::VoxelGrid back;
  VdbGridInfo info;
  ASSERT_EQ(readVdbGrid((d / "l.vdb").string(), "surface", g, &back, &info), "");
  EXPECT_EQ(info.grid_class, "level set");
  EXPECT_NEAR(info.voxel_size, 0.05, 1e-9);
  EXPECT_GT(info.active_voxels, 0);
  long inside = 0;
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 14; ++y)
      for (int x = 0; x < 16; ++x) {
        const float v = g.at(x, y, z), b = back.at(x, y, z);
        if (std::fabs(v) < band) EXPECT_FLOAT_EQ(b, v) << x << " " << y << " " << z;  // the band: exact
        else EXPECT_FLOAT_EQ(b, v < 0 ? -band : band) << x << " " << y << " " << z;     // clamped, sign kept
        inside += b < 0;
      }
  EXPECT_GT(inside, 100);  // the sphere's inside (4/3 pi 4^3 cells ~ 268)
  fs::remove_all(d);
}

TEST(VdbExport, FogVolumeRoundTripAndErrors) {
  const fs::path d = tempDir("vdb_fog");
  fiv::VoxelGrid g;
  g.origin = Eigen::Vector3f(1, 2, 3);
  g.voxel_size = 0.1f;
  g.quantity = "density";
  g.resize(Eigen::Vector3i(8, 8, 8), 0.f);
  g.at(2, 3, 4) = 0.5f;
  g.at(7, 7, 7) = 2.0f;
  ASSERT_EQ(writeVoxelGridVdb((d / "s.vdb").string(), g, "density"), "");
  fiv::VoxelGrid back;
  VdbGridInfo info;
  ASSERT_EQ(readVdbGrid((d / "s.vdb").string(), "density", g, &back, &info), "");
  EXPECT_EQ(info.grid_class, "fog volume");
  EXPECT_EQ(info.active_voxels, 2);
  EXPECT_FLOAT_EQ(info.max_active, 2.0f);
  EXPECT_EQ(back.data, g.data);
  EXPECT_NE(readVdbGrid((d / "s.vdb").string(), "nope", g, &back), "");
  fiv::VoxelGrid other = g;
  other.voxel_size = 0.2f;
  EXPECT_NE(readVdbGrid((d / "s.vdb").string(), "density", other, &back), "");
  fiv::VoxelGrid bad = g;
  bad.data.pop_back();
  EXPECT_NE(writeVoxelGridVdb((d / "bad.vdb").string(), bad, "density"), "");
  fs::remove_all(d);
}

TEST(FrameExporter, WritesEveryKindAndListsFramesInOrder) {
  const fs::path d = tempDir("frames");
  ExportParams p;
  p.dir = (d / "out").string();
  FrameExporter ex(p);
  ASSERT_TRUE(ex.ok()) << ex.error();
  fiv::Mesh box = fiv::makeBox(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.5f, 0.4f, 1.8f));
  box.velocities.assign(box.positions.size(), Eigen::Vector3f(0.3f, 0.f, -0.1f));
  // Two frames, stamps 10.0 (background: camera + image) and 10.1 (everything).
  cv::Mat rgb(240, 320, CV_8UC3, cv::Scalar(10, 20, 30));
  EXPECT_EQ(ex.writeCamera(10.0, someCamera()), "");
  EXPECT_EQ(ex.writeImage(10.0, rgb), "");
  EXPECT_EQ(ex.writeCamera(10.1, someCamera()), "");
  EXPECT_EQ(ex.writeObjects(10.1, box), "");
  EXPECT_EQ(ex.writeFluidGrid(10.1, sphereLevelSet(0.2f)), "");
  EXPECT_EQ(ex.writeLiquidSurface(10.1, fiv::makeEllipsoid(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.2f, 0.2f, 0.2f))), "");
  fiv::VoxelGrid smoke = sphereLevelSet(0.2f);
  smoke.quantity = "temperature";
  EXPECT_NE(ex.writeFluidGrid(10.1, smoke), "");  // neither liquid nor smoke
  EXPECT_EQ(ex.frameIndex(10.0), 0);
  EXPECT_EQ(ex.frameIndex(10.1), 1);
  EXPECT_EQ(ex.frames(), 2u);

  fiv::Mesh back;
  std::string err;
  ASSERT_TRUE(fiv::readPly(ex.path("objects", 1, "ply"), &back, &err)) << err;
  ASSERT_EQ(back.positions.size(), box.positions.size());
  ASSERT_TRUE(back.hasVelocities());
  EXPECT_FLOAT_EQ(back.velocities[3].x(), 0.3f);
  EXPECT_FLOAT_EQ(back.velocities[3].z(), -0.1f);
  VdbGridInfo info;
  EXPECT_EQ(inspectVdb(ex.path("liquid", 1, "vdb"), "surface", &info), "");
  EXPECT_LT(info.min_active, 0.f);
  CameraExport c;
  ASSERT_TRUE(readCameraJson(ex.path("camera", 1, "json"), &c, &err)) << err;
  EXPECT_EQ(c.frame, 1);
  EXPECT_DOUBLE_EQ(c.stamp, 10.1);
  const cv::Mat png = cv::imread(ex.path("image", 0, "png"));
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.at<cv::Vec3b>(5, 5), cv::Vec3b(30, 20, 10));  // BGR on disk of RGB (10, 20, 30)

  cv::FileStorage fs((d / "out" / "scene.json").string(), cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
  ASSERT_TRUE(fs.isOpened());
  const cv::FileNode frames = fs["frames"];
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(static_cast<int>(frames[0]["frame"]), 0);
  EXPECT_DOUBLE_EQ(static_cast<double>(frames[1]["stamp"]), 10.1);
  EXPECT_EQ(frames[0]["files"].size(), 2u);  // camera, image
  EXPECT_EQ(frames[1]["files"].size(), 4u);  // camera, objects, liquid vdb + ply
  EXPECT_EQ(static_cast<std::string>(fs["world_frame"]), "fiv_world");
  fs.release();
  fs::remove_all(d);
}

TEST(FrameExporter, UnwritableFolderIsAnError) {
  ExportParams p;
  p.dir = "/proc/fiv_cannot_be_here";
  FrameExporter ex(p);
  EXPECT_FALSE(ex.ok());
  EXPECT_NE(ex.writeCamera(1.0, someCamera()), "");
  p.dir = "";
  EXPECT_FALSE(FrameExporter(p).ok());
}
