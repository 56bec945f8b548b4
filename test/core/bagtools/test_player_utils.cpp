// Player helpers: header stamps read from serialized bytes of any header-first type, and
// image_transport compressed images decoded back to their original encoding.
#include "player_utils.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <std_msgs/Header.h>
#include <std_msgs/String.h>

namespace {

template <typename M>
topic_tools::ShapeShifter toShapeShifter(const M& msg) {
  topic_tools::ShapeShifter ss;
  std::vector<uint8_t> buf(ros::serialization::serializationLength(msg));
  ros::serialization::OStream os(buf.data(), static_cast<uint32_t>(buf.size()));
  ros::serialization::serialize(os, msg);
  ss.morph(ros::message_traits::md5sum(msg), ros::message_traits::datatype(msg), ros::message_traits::definition(msg),
           "0");
  ros::serialization::IStream is(buf.data(), static_cast<uint32_t>(buf.size()));
  ss.read(is);
  return ss;
}

cv::Mat testImage() {
  cv::Mat rgb(9, 13, CV_8UC3);
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 19, y * 27, (x + y) * 7);
  return rgb;
}

sensor_msgs::CompressedImage compress(const cv::Mat& bgr_or_gray, const std::string& format, const char* ext) {
  sensor_msgs::CompressedImage c;
  c.format = format;
  cv::imencode(ext, bgr_or_gray, c.data);
  c.header.stamp = ros::Time(5, 6);
  return c;
}

}  // namespace

TEST(StampFromShapeShifter, HeaderFirstTypesAndHeaderItself) {
  std::string error;
  ros::Time stamp;
  sensor_msgs::CameraInfo info;
  info.header.stamp = ros::Time(1234, 567890);
  info.header.frame_id = "x";
  ASSERT_TRUE(fiv::stampFromShapeShifter(toShapeShifter(info), &stamp, &error)) << error;
  EXPECT_EQ(stamp, ros::Time(1234, 567890));
  std_msgs::Header h;
  h.seq = 99;
  h.stamp = ros::Time(7, 8);
  ASSERT_TRUE(fiv::stampFromShapeShifter(toShapeShifter(h), &stamp, &error)) << error;
  EXPECT_EQ(stamp, ros::Time(7, 8));
  std_msgs::String s;
  s.data = "a string long enough to hold twelve bytes";
  EXPECT_FALSE(fiv::stampFromShapeShifter(toShapeShifter(s), &stamp, &error));
  EXPECT_NE(error.find("std_msgs/String"), std::string::npos) << error;
}

TEST(Decompress, PngRestoresEveryEncodingExactly) {
  const cv::Mat rgb = testImage();
  cv::Mat bgr, gray;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  std::string error;
  sensor_msgs::Image out;
  ASSERT_TRUE(fiv::decompress(compress(bgr, "rgb8; png compressed bgr8", ".png"), &out, &error)) << error;
  EXPECT_EQ(out.encoding, "rgb8");
  EXPECT_EQ(out.header.stamp, ros::Time(5, 6));
  ASSERT_EQ(out.width, 13u);
  ASSERT_EQ(out.height, 9u);
  EXPECT_EQ(out.step, 39u);
  EXPECT_EQ(cv::norm(cv::Mat(9, 13, CV_8UC3, out.data.data()), rgb, cv::NORM_INF), 0.0);
  ASSERT_TRUE(fiv::decompress(compress(bgr, "bgr8; png compressed bgr8", ".png"), &out, &error)) << error;
  EXPECT_EQ(out.encoding, "bgr8");
  EXPECT_EQ(cv::norm(cv::Mat(9, 13, CV_8UC3, out.data.data()), bgr, cv::NORM_INF), 0.0);
  ASSERT_TRUE(fiv::decompress(compress(gray, "mono8; png compressed mono8", ".png"), &out, &error)) << error;
  EXPECT_EQ(out.encoding, "mono8");
  EXPECT_EQ(cv::norm(cv::Mat(9, 13, CV_8UC1, out.data.data()), gray, cv::NORM_INF), 0.0);
  ASSERT_TRUE(fiv::decompress(compress(bgr, "png", ".png"), &out, &error)) << error;  // bare format: bgr8
  EXPECT_EQ(out.encoding, "bgr8");
}

TEST(Decompress, JpegCloseAndBadInputRefused) {
  const cv::Mat rgb = testImage();
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::string error;
  sensor_msgs::Image out;
  ASSERT_TRUE(fiv::decompress(compress(bgr, "rgb8; jpeg compressed bgr8", ".jpg"), &out, &error)) << error;
  const cv::Mat back(9, 13, CV_8UC3, out.data.data());
  EXPECT_LT(cv::norm(back, rgb, cv::NORM_L1) / rgb.total() / 3, 12.0);  // jpeg q95 on a ramp
  sensor_msgs::CompressedImage junk;
  junk.format = "rgb8; png compressed bgr8";
  junk.data = {1, 2, 3, 4};
  EXPECT_FALSE(fiv::decompress(junk, &out, &error));
  EXPECT_NE(error.find("cannot decode"), std::string::npos) << error;
  EXPECT_FALSE(fiv::decompress(compress(bgr, "32FC1; compressedDepth png", ".png"), &out, &error));
  EXPECT_NE(error.find("compressedDepth"), std::string::npos) << error;
  EXPECT_FALSE(fiv::decompress(compress(bgr, "bayer_rggb8; png compressed bgr8", ".png"), &out, &error));
  EXPECT_NE(error.find("bayer_rggb8"), std::string::npos) << error;
}

TEST(ProgressLine, RateAndEta) {
  // 12 of 29 frames in 24 s: 0.5 frames/s, 17 frames left = 34 s.
  EXPECT_EQ(fiv::progressLine(12, 29, 24.0), "frame 12/29, 0.50 frames/s, ETA 34 s");
  // 100 of 1000 in 50 s: 2 frames/s, 900 left = 450 s = 7 min 30 s.
  EXPECT_EQ(fiv::progressLine(100, 1000, 50.0), "frame 100/1000, 2.00 frames/s, ETA 7 min 30 s");
  EXPECT_EQ(fiv::progressLine(29, 29, 58.0), "frame 29/29, 0.50 frames/s, ETA 0 s");
  EXPECT_EQ(fiv::progressLine(0, 29, 3.0), "frame 0/29, ETA ?");
}
