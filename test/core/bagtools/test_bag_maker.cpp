// Bag makers on small PNG sequences written here: contract topics, encodings, stamps, pixels,
// camera_info and /tf_static; clear errors (and no bag) for bad input; multi-camera variant.
#include "bag_maker.h"
#include "fluid_in_video/video/calibration.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <filesystem>
#include <fstream>
#include <map>

using fiv::test::TempDir;
using namespace fiv::bagtools;

namespace {

// Pixel (x, y) of frame i of sequence `seq` (a distinct value everywhere).
cv::Vec3b pixel(int seq, int i, int x, int y) {
  return cv::Vec3b(static_cast<uchar>(x * 7 + i), static_cast<uchar>(y * 5 + seq * 60), static_cast<uchar>(3 * i + 11));
}

void writeSequence(const std::string& dir, int seq, int frames, cv::Size size) {
  std::filesystem::create_directories(dir);
  for (int i = 0; i < frames; ++i) {
    cv::Mat rgb(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) rgb.at<cv::Vec3b>(y, x) = pixel(seq, i, x, y);
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    char name[32];
    std::snprintf(name, sizeof(name), "/%05d.png", i);
    cv::imwrite(dir + name, bgr);
  }
}

void writeInfo(const std::string& path, cv::Size size, double tx) {
  fiv::video::CameraCalibration c;
  c.image_size = size;
  c.K = cv::Matx33d(50, 0, size.width / 2.0, 0, 50, size.height / 2.0, 0, 0, 1);
  c.D.assign(5, 0.0);
  c.P = cv::Matx34d(50, 0, size.width / 2.0, tx, 0, 50, size.height / 2.0, 0, 0, 0, 1, 0);
  std::string error;
  ASSERT_TRUE(fiv::video::writeRosCameraYaml(path, c, &error)) << error;
}

struct Stereo {
  TempDir tmp;
  cv::Size size{20, 12};
  StereoBagOptions options;
  Stereo(int frames = 5, int background = 2) {
    writeSequence(tmp / "left", 0, frames, size);
    writeSequence(tmp / "right", 1, frames, size);
    if (background > 0) {
      writeSequence(tmp / "left_bg", 2, background, size);
      writeSequence(tmp / "right_bg", 3, background, size);
      options.left_background = tmp / "left_bg";
      options.right_background = tmp / "right_bg";
    }
    writeInfo(tmp / "left.yaml", size, 0.0);
    writeInfo(tmp / "right.yaml", size, -50 * 0.25);  // baseline 0.25 m
    options.left = tmp / "left";
    options.right = tmp / "right";
    options.left_info = tmp / "left.yaml";
    options.right_info = tmp / "right.yaml";
    options.out.output = tmp / "out.bag";
    options.out.fps = 4.0;
  }
};

std::map<std::string, int> topicCounts(const std::string& path) {
  rosbag::Bag bag(path);
  rosbag::View view(bag);
  std::map<std::string, int> counts;
  for (const auto& m : view) ++counts[m.getTopic()];
  return counts;
}

}  // namespace

TEST(StereoBag, ContractTopicsStampsPixels) {
  Stereo s;
  BagSummary summary;
  std::string error;
  ASSERT_TRUE(makeStereoBag(s.options, &summary, &error)) << error;
  EXPECT_EQ(summary.frames, 7);
  EXPECT_EQ(summary.background_frames, 2);
  EXPECT_NEAR(summary.baseline, 0.25, 1e-12);
  const auto counts = topicCounts(s.options.out.output);
  EXPECT_EQ(counts.at("/stereo/left/image_raw"), 7);
  EXPECT_EQ(counts.at("/stereo/right/image_raw"), 7);
  EXPECT_EQ(counts.at("/stereo/left/camera_info"), 7);
  EXPECT_EQ(counts.at("/stereo/right/camera_info"), 7);
  EXPECT_EQ(counts.at("/tf_static"), 1);

  rosbag::Bag bag(s.options.out.output);
  int left_index = 0, right_index = 0;
  for (const auto& m : rosbag::View(bag)) {
    if (auto img = m.instantiate<sensor_msgs::Image>()) {
      const bool left = m.getTopic() == "/stereo/left/image_raw";
      const int i = left ? left_index++ : right_index++;
      EXPECT_EQ(img->encoding, "rgb8");
      EXPECT_EQ(img->header.frame_id, left ? "stereo_left_optical" : "stereo_right_optical");
      EXPECT_NEAR(img->header.stamp.toSec(), 1.0 + i / 4.0, 1e-9);  // start_time 1 s, 4 fps
      EXPECT_EQ(m.getTime(), img->header.stamp);
      // Background frames first (sequences 2/3), then the video (0/1); exact pixels.
      const int seq = i < 2 ? (left ? 2 : 3) : (left ? 0 : 1);
      const int k = i < 2 ? i : i - 2;
      for (int y = 0; y < 12; y += 5)
        for (int x = 0; x < 20; x += 7) {
          const uint8_t* p = &img->data[y * img->step + 3 * x];
          EXPECT_EQ(cv::Vec3b(p[0], p[1], p[2]), pixel(seq, k, x, y)) << m.getTopic() << " " << i;
        }
    } else if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
      EXPECT_EQ(info->width, 20u);
      EXPECT_EQ(info->height, 12u);
      if (m.getTopic() == "/stereo/right/camera_info") {
        EXPECT_DOUBLE_EQ(info->P[3], -12.5);
      }
    } else if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
      ASSERT_EQ(tf->transforms.size(), 2u);
      bool right_found = false;
      for (const auto& t : tf->transforms)
        if (t.child_frame_id == "stereo_right_optical") {
          right_found = true;
          EXPECT_EQ(t.header.frame_id, "stereo_left_optical");
          EXPECT_NEAR(t.transform.translation.x, 0.25, 1e-12);
        }
      EXPECT_TRUE(right_found);
      EXPECT_EQ(m.getConnectionHeader()->at("latching"), "1");
    }
  }
  EXPECT_EQ(left_index, 7);
  EXPECT_EQ(right_index, 7);
}

TEST(StereoBag, PngCompressedImagesDecodeExactly) {
  Stereo s(3, 0);
  s.options.out.image_compression = "png";
  BagSummary summary;
  std::string error;
  ASSERT_TRUE(makeStereoBag(s.options, &summary, &error)) << error;
  rosbag::Bag bag(s.options.out.output);
  int n = 0;
  for (const auto& m : rosbag::View(bag, rosbag::TopicQuery("/stereo/left/image_raw/compressed"))) {
    auto c = m.instantiate<sensor_msgs::CompressedImage>();
    ASSERT_TRUE(c);
    EXPECT_EQ(c->format, "rgb8; png compressed bgr8");  // image_transport's compressed format
    cv::Mat bgr = cv::imdecode(c->data, cv::IMREAD_COLOR);
    ASSERT_EQ(bgr.size(), s.size);
    const cv::Vec3b b = bgr.at<cv::Vec3b>(4, 9);
    EXPECT_EQ(cv::Vec3b(b[2], b[1], b[0]), pixel(0, n, 9, 4));
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST(StereoBag, OpenCvStereoCalibrationGivesRectifiedCameraInfo) {
  Stereo s(2, 0);
  const std::string path = s.tmp / "stereo.yml";
  {
    cv::Mat R;
    cv::Rodrigues(cv::Vec3d(0.0, 0.02, 0.0), R);
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "K1" << cv::Mat(cv::Matx33d(50, 0, 10, 0, 50, 6, 0, 0, 1)) << "D1" << cv::Mat::zeros(1, 5, CV_64F) << "K2"
       << cv::Mat(cv::Matx33d(51, 0, 10, 0, 51, 6, 0, 0, 1)) << "D2" << cv::Mat::zeros(1, 5, CV_64F) << "R" << R << "T"
       << cv::Mat(cv::Vec3d(-0.1, 0.0, 0.0)) << "image_width" << 20 << "image_height" << 12;
  }
  s.options.left_info.clear();
  s.options.right_info.clear();
  s.options.stereo_calibration = path;
  BagSummary summary;
  std::string error;
  ASSERT_TRUE(makeStereoBag(s.options, &summary, &error)) << error;
  EXPECT_NEAR(summary.baseline, 0.1, 1e-12);
  rosbag::Bag bag(s.options.out.output);
  int n = 0;
  for (const auto& m : rosbag::View(bag, rosbag::TopicQuery("/stereo/right/camera_info"))) {
    auto info = m.instantiate<sensor_msgs::CameraInfo>();
    EXPECT_NEAR(info->P[3] / info->P[0], -0.1, 1e-12);  // P[3] = -fx * baseline
    ++n;
  }
  for (const auto& m : rosbag::View(bag, rosbag::TopicQuery("/stereo/left/camera_info"))) {
    auto info = m.instantiate<sensor_msgs::CameraInfo>();
    // The right camera is turned by 0.02 rad about y: rectification turns the left one to match
    // (the right one keeps its orientation as the baseline lies along its x axis).
    EXPECT_NEAR(info->R[2], std::sin(0.02), 1e-6);
    EXPECT_EQ(info->P[3], 0.0);
    ++n;
  }
  EXPECT_EQ(n, 4);
}

TEST(StereoBag, ClearErrorsAndNoBagLeft) {
  std::string error;
  BagSummary summary;
  {
    Stereo s;
    s.options.left = s.tmp / "no_such_folder";
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("no such file"), std::string::npos) << error;
    EXPECT_FALSE(std::filesystem::exists(s.options.out.output));
  }
  {
    Stereo s;
    writeSequence(s.tmp / "right_short", 1, 4, s.size);
    s.options.right = s.tmp / "right_short";
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("mismatched frame counts: left 5, right 4"), std::string::npos) << error;
  }
  {
    Stereo s;
    writeSequence(s.tmp / "right_big", 1, 5, cv::Size(22, 12));
    s.options.right = s.tmp / "right_big";
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("mismatched image sizes"), std::string::npos) << error;
  }
  {
    Stereo s;
    writeInfo(s.tmp / "left.yaml", cv::Size(40, 24), 0.0);
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("does not match the images"), std::string::npos) << error;
  }
  {
    Stereo s;
    std::ofstream(s.tmp / "right.yaml") << "image_width: 20\nimage_height: [12\n";
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("right.yaml"), std::string::npos) << error;
  }
  {
    Stereo s;
    writeInfo(s.tmp / "right.yaml", s.size, 0.0);  // no baseline
    EXPECT_FALSE(makeStereoBag(s.options, &summary, &error));
    EXPECT_NE(error.find("P[3]"), std::string::npos) << error;
  }
}

namespace {

void writeMulticamConfig(const std::string& path, const cv::Vec3d& rvec, const cv::Vec3d& t_mm) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  fs << "CameraMatrix" << cv::Mat(cv::Matx33f(40, 0, 10, 0, 40, 6, 0, 0, 1)) << "DistortionCoeffs"
     << cv::Mat(cv::Matx<float, 1, 5>(-0.1f, 0.01f, 0, 0, 0)) << "Rotation" << cv::Mat(rvec) << "Translation"
     << cv::Mat(t_mm);
}

}  // namespace

TEST(MulticamBag, TopicsAndCameraPosesInWorld) {
  TempDir tmp;
  const cv::Size size(20, 12);
  MulticamBagOptions o;
  // Three cameras 2 m above a floor whose calibration z points down (as in multicam_room).
  const std::vector<cv::Vec3d> centres_m = {{1, 0, -2}, {-1, 1, -2}, {0, -1.5, -2}};
  for (int i = 0; i < 3; ++i) {
    const std::string dir = tmp / ("cam" + std::to_string(i + 1));
    writeSequence(dir + "/video", i, 4, size);
    writeSequence(dir + "/bg", i + 3, 2, size);
    const cv::Vec3d rvec(0.3 * i, -0.2, 0.1);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d t_mm = -(cv::Matx33d(R) * centres_m[i]) * 1000.0;
    writeMulticamConfig(dir + "/config.xml", rvec, t_mm);
    o.cameras.push_back({dir + "/video", dir + "/config.xml", dir + "/bg", ""});
  }
  o.out.output = tmp / "multi.bag";
  BagSummary summary;
  std::string error;
  ASSERT_TRUE(makeMulticamBag(o, &summary, &error)) << error;
  EXPECT_EQ(summary.frames, 6);
  EXPECT_EQ(summary.background_frames, 2);
  ASSERT_EQ(summary.camera_centres.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    // world_up auto: the calibration's z is flipped (rotation of 180 degrees about x) so that
    // fiv_world has z up and the cameras stand at +2 m.
    EXPECT_NEAR(summary.camera_centres[i][0], centres_m[i][0], 1e-9);
    EXPECT_NEAR(summary.camera_centres[i][1], -centres_m[i][1], 1e-9);
    EXPECT_NEAR(summary.camera_centres[i][2], 2.0, 1e-9);
  }
  const auto counts = topicCounts(o.out.output);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(counts.at("/cam" + std::to_string(i) + "/image_raw"), 6);
    EXPECT_EQ(counts.at("/cam" + std::to_string(i) + "/camera_info"), 6);
  }
  rosbag::Bag bag(o.out.output);
  for (const auto& m : rosbag::View(bag, rosbag::TopicQuery("/tf_static"))) {
    auto tf = m.instantiate<tf2_msgs::TFMessage>();
    ASSERT_EQ(tf->transforms.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(tf->transforms[i].header.frame_id, "fiv_world");
      EXPECT_EQ(tf->transforms[i].child_frame_id, "cam" + std::to_string(i + 1) + "_optical");
      EXPECT_NEAR(tf->transforms[i].transform.translation.z, 2.0, 1e-9);
    }
  }
  for (const auto& m : rosbag::View(bag, rosbag::TopicQuery("/cam2/camera_info"))) {
    auto info = m.instantiate<sensor_msgs::CameraInfo>();
    EXPECT_EQ(info->header.frame_id, "cam2_optical");
    EXPECT_NEAR(info->D[0], -0.1, 1e-6);
    EXPECT_DOUBLE_EQ(info->K[0], 40.0);
  }
}

TEST(MulticamBag, MismatchedCountsFailUnlessTruncated) {
  TempDir tmp;
  const cv::Size size(20, 12);
  MulticamBagOptions o;
  for (int i = 0; i < 2; ++i) {
    const std::string dir = tmp / ("cam" + std::to_string(i + 1));
    writeSequence(dir + "/video", i, 4 + i, size);
    writeMulticamConfig(dir + "/config.xml", cv::Vec3d(0.1, 0, 0), cv::Vec3d(0, 0, 3000.0 + i));
    o.cameras.push_back({dir + "/video", dir + "/config.xml", "", ""});
  }
  o.out.output = tmp / "m.bag";
  BagSummary summary;
  std::string error;
  EXPECT_FALSE(makeMulticamBag(o, &summary, &error));
  EXPECT_NE(error.find("mismatched frame counts (cam1 4, cam2 5)"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(o.out.output));
  o.truncate = true;
  ASSERT_TRUE(makeMulticamBag(o, &summary, &error)) << error;
  EXPECT_EQ(summary.frames, 4);
  ASSERT_EQ(summary.warnings.size(), 1u);
  // A broken config is named.
  std::ofstream(tmp / "cam2/config.xml") << "<?xml version=\"1.0\"?><opencv_storage><CameraMatrix>";
  EXPECT_FALSE(makeMulticamBag(o, &summary, &error));
  EXPECT_NE(error.find("cam2/config.xml"), std::string::npos) << error;
}
