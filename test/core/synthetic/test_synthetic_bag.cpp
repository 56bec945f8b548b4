// The committed sample bags are what bags/README.md says: the renderer with the documented
// parameters reproduces their images bit for bit (so ground truth regenerated at test time
// matches them), and they carry the input contract (stamps, frames, camera_info, tf_static).
#include "fluid_in_video/synthetic/scene.h"
#include "fiv_ros/camera_conversions.h"

#include <cv_bridge/cv_bridge.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <string>

namespace {

struct BagCase {
  std::string file, scene;
  unsigned seed;
};

class SampleBag : public ::testing::TestWithParam<BagCase> {};

TEST_P(SampleBag, MatchesRendererAndContract) {
  const BagCase c = GetParam();
  const std::string path = std::string(FIV_SOURCE_DIR) + "/bags/" + c.file;
  rosbag::Bag bag;
  ASSERT_NO_THROW(bag.open(path, rosbag::bagmode::Read)) << path;
  fiv::synthetic::SceneParams p;
  p.scene = c.scene;
  p.seed = c.seed;
  p.frames = 24;
  p.noise_sigma = 1.0;
  const fiv::synthetic::SceneRenderer renderer(p);
  const fiv::StereoCamera cam = renderer.camera();

  std::map<std::string, int> counts;
  std::map<double, int> left_stamps, right_stamps;
  sensor_msgs::CameraInfo left_info, right_info;
  tf2_msgs::TFMessage tfs;
  int compared = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    ++counts[m.getTopic()];
    if (m.getTopic() == "/tf_static") {
      tfs = *m.instantiate<tf2_msgs::TFMessage>();
      EXPECT_EQ(m.getConnectionHeader()->count("latching"), 1u);
    } else if (m.getTopic() == "/stereo/left/camera_info") {
      left_info = *m.instantiate<sensor_msgs::CameraInfo>();
    } else if (m.getTopic() == "/stereo/right/camera_info") {
      right_info = *m.instantiate<sensor_msgs::CameraInfo>();
    } else if (m.getTopic() == "/stereo/left/image_raw" || m.getTopic() == "/stereo/right/image_raw") {
      const bool left = m.getTopic() == "/stereo/left/image_raw";
      const sensor_msgs::Image::ConstPtr img = m.instantiate<sensor_msgs::Image>();
      ASSERT_TRUE(img);
      EXPECT_EQ(img->encoding, "rgb8");
      EXPECT_EQ(img->header.frame_id, left ? "stereo_left_optical" : "stereo_right_optical");
      EXPECT_EQ(img->header.stamp, m.getTime());
      const int index = static_cast<int>(std::lround((img->header.stamp.toSec() - 1000.0) * p.fps));
      EXPECT_NEAR(img->header.stamp.toSec(), 1000.0 + index / p.fps, 1e-6);
      (left ? left_stamps : right_stamps)[img->header.stamp.toSec()] = index;
      // Bit-exact against the renderer on a few frames (rendering all would take ~15 s).
      if (left && (index == 0 || index == 5 || index == 20)) {
        const fiv::synthetic::Frame f = renderer.render(index);
        const cv::Mat bag_rgb = cv_bridge::toCvCopy(img, "rgb8")->image;
        EXPECT_EQ(cv::norm(bag_rgb, f.left_rgb, cv::NORM_INF), 0.0) << "frame " << index;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 3);
  EXPECT_EQ(counts["/stereo/left/image_raw"], renderer.numFrames());
  EXPECT_EQ(counts["/stereo/right/image_raw"], renderer.numFrames());
  EXPECT_EQ(counts["/stereo/left/camera_info"], renderer.numFrames());
  EXPECT_EQ(counts["/tf_static"], 1);
  EXPECT_EQ(left_stamps, right_stamps);  // identical stamps per pair
  // Both camera_info in the left optical frame (image_geometry asserts equal frame ids).
  EXPECT_EQ(left_info.header.frame_id, "stereo_left_optical");
  EXPECT_EQ(right_info.header.frame_id, "stereo_left_optical");
  fiv::StereoCamera from_info;
  std::string error;
  ASSERT_TRUE(fiv::cameraInfoToStereoCamera(left_info, right_info, &from_info, &error)) << error;
  EXPECT_NEAR(from_info.fx, cam.fx, 1e-9);
  EXPECT_NEAR(from_info.baseline, cam.baseline, 1e-9);
  EXPECT_NEAR(from_info.cx, cam.cx, 1e-9);
  EXPECT_EQ(from_info.width, cam.width);
  ASSERT_EQ(tfs.transforms.size(), 2u);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  renderer.cameraToWorld(&R, &t);
  const auto& w = tfs.transforms[0];
  EXPECT_EQ(w.header.frame_id, "fiv_world");
  EXPECT_EQ(w.child_frame_id, "stereo_left_optical");
  const Eigen::Quaterniond q(w.transform.rotation.w, w.transform.rotation.x, w.transform.rotation.y, w.transform.rotation.z);
  EXPECT_LT((q.toRotationMatrix() - R).norm(), 1e-9);
  EXPECT_NEAR(w.transform.translation.z, t.z(), 1e-12);
  EXPECT_EQ(tfs.transforms[1].child_frame_id, "stereo_right_optical");
  EXPECT_NEAR(tfs.transforms[1].transform.translation.x, cam.baseline, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Bags, SampleBag,
                         ::testing::Values(BagCase{"walker.bag", "walker", 1}, BagCase{"two_objects.bag", "two_objects", 2}),
                         [](const ::testing::TestParamInfo<BagCase>& i) { return i.param.scene; });

}  // namespace
