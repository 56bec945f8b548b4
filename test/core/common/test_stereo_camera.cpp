#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <gtest/gtest.h>

TEST(StereoCamera, DisparityDepthAndProjectionAgree) {
  fiv::StereoCamera cam;
  cam.fx = cam.fy = 300;
  cam.cx = cam.cx_right = 160;
  cam.cy = 120;
  cam.baseline = 0.1;
  cam.width = 320;
  cam.height = 240;
  ASSERT_EQ(cam.validate(), "");
  const Eigen::Vector3d p(0.2, -0.1, 1.5);
  const Eigen::Vector2d l = cam.project(p), r = cam.projectRight(p);
  EXPECT_NEAR(l.y(), r.y(), 1e-12);  // rectified: same row
  const double d = l.x() - r.x();
  EXPECT_NEAR(d, 300 * 0.1 / 1.5, 1e-9);
  EXPECT_NEAR(cam.depthFromDisparity(d), 1.5, 1e-9);
  EXPECT_NEAR((cam.unproject(l.x(), l.y(), 1.5) - p).norm(), 0.0, 1e-12);
  cam.baseline = 0;
  EXPECT_NE(cam.validate(), "");
}

TEST(VoxelGrid, TrilinearSampleIsExactForLinearField) {
  fiv::VoxelGrid g;
  g.origin = Eigen::Vector3f(-1, 0, 2);
  g.voxel_size = 0.5f;
  g.resize(Eigen::Vector3i(4, 5, 6), 0.f);
  g.background = -7.f;
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 4; ++x) {
        const Eigen::Vector3f c = g.centre(x, y, z);
        g.at(x, y, z) = 2 * c.x() - c.y() + 0.5f * c.z();
      }
  const Eigen::Vector3f p(-0.3f, 1.1f, 3.7f);
  EXPECT_NEAR(g.sample(p), 2 * p.x() - p.y() + 0.5f * p.z(), 1e-5f);
  EXPECT_EQ(g.sample(Eigen::Vector3f(100, 0, 0)), -7.f);
  EXPECT_EQ(g.validate(), "");
  g.data.pop_back();
  EXPECT_NE(g.validate(), "");
}
