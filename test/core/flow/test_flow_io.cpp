// .flo round trip, Middlebury colour coding and the error measures on exact cases.
#include "fluid_in_video/flow/flow_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

using namespace fiv::flow;

TEST(FlowIo, FloRoundTripKeepsValuesAndUnknowns) {
  cv::Mat f(7, 11, CV_32FC2);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) f.at<cv::Vec2f>(y, x) = cv::Vec2f(0.25f * x - 1.f, -0.5f * y + 0.125f);
  f.at<cv::Vec2f>(3, 4) = cv::Vec2f(NAN, NAN);
  const std::string path = (std::filesystem::temp_directory_path() / "fiv_test_roundtrip.flo").string();
  std::string err;
  ASSERT_TRUE(writeFlo(path, f, &err)) << err;
  EXPECT_EQ(std::filesystem::file_size(path), 12u + 8u * 7u * 11u);
  const cv::Mat g = readFlo(path, &err);
  ASSERT_FALSE(g.empty()) << err;
  ASSERT_EQ(g.size(), f.size());
  const cv::Mat known = flowKnownMask(g);
  EXPECT_EQ(cv::countNonZero(known), 7 * 11 - 1);
  EXPECT_EQ(known.at<uint8_t>(3, 4), 0);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x)
      if (known.at<uint8_t>(y, x)) {
        EXPECT_EQ(g.at<cv::Vec2f>(y, x)[0], f.at<cv::Vec2f>(y, x)[0]);
        EXPECT_EQ(g.at<cv::Vec2f>(y, x)[1], f.at<cv::Vec2f>(y, x)[1]);
      }
  std::remove(path.c_str());
}

TEST(FlowIo, ReadRejectsBadFiles) {
  const std::string path = (std::filesystem::temp_directory_path() / "fiv_test_bad.flo").string();
  {
    std::ofstream o(path, std::ios::binary);
    const float tag = 1.0f;
    const int w = 2, h = 2;
    o.write(reinterpret_cast<const char*>(&tag), 4);
    o.write(reinterpret_cast<const char*>(&w), 4);
    o.write(reinterpret_cast<const char*>(&h), 4);
  }
  std::string err;
  EXPECT_TRUE(readFlo(path, &err).empty());
  EXPECT_NE(err.find("tag"), std::string::npos);
  {
    std::ofstream o(path, std::ios::binary);
    const float tag = 202021.25f;
    const int w = 4, h = 4;
    o.write(reinterpret_cast<const char*>(&tag), 4);
    o.write(reinterpret_cast<const char*>(&w), 4);
    o.write(reinterpret_cast<const char*>(&h), 4);
    o.write(reinterpret_cast<const char*>(&tag), 4);  // far too short
  }
  EXPECT_TRUE(readFlo(path, &err).empty());
  EXPECT_NE(err.find("truncated"), std::string::npos);
  {
    // Cut inside the last value only: every value but half of one is there.
    cv::Mat f(2, 3, CV_32FC2, cv::Scalar(1.f, 2.f));
    ASSERT_TRUE(writeFlo(path, f, &err)) << err;
    std::filesystem::resize_file(path, 12 + 8 * 6 - 2);
  }
  EXPECT_TRUE(readFlo(path, &err).empty());
  EXPECT_NE(err.find("truncated"), std::string::npos) << err;
  EXPECT_TRUE(readFlo("/nonexistent/x.flo", &err).empty());
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
  std::remove(path.c_str());
}

TEST(FlowIo, ColorWheelDirectionsAndSaturation) {
  cv::Mat f(1, 5, CV_32FC2);
  f.at<cv::Vec2f>(0, 0) = cv::Vec2f(0, 0);    // no motion: white
  f.at<cv::Vec2f>(0, 1) = cv::Vec2f(1, 0);    // right: red (wheel end, RGB 255,0,~42)
  f.at<cv::Vec2f>(0, 2) = cv::Vec2f(-1, 0);   // left: cyan-ish (wheel middle, GC/CB boundary)
  f.at<cv::Vec2f>(0, 3) = cv::Vec2f(0.5, 0);  // half magnitude: half saturated red
  f.at<cv::Vec2f>(0, 4) = cv::Vec2f(1e10f, 0);  // unknown: black
  const cv::Mat c = flowToColor(f, 1.f);  // BGR
  const cv::Vec3b w = c.at<cv::Vec3b>(0, 0), r = c.at<cv::Vec3b>(0, 1), l = c.at<cv::Vec3b>(0, 2),
                  h = c.at<cv::Vec3b>(0, 3), u = c.at<cv::Vec3b>(0, 4);
  EXPECT_EQ(w, cv::Vec3b(255, 255, 255));
  EXPECT_EQ(r[2], 255);
  EXPECT_LT(r[1], 5);
  EXPECT_LT(r[0], 50);
  EXPECT_LT(l[2], 5);   // no red when moving left
  EXPECT_GT(l[1], 200);
  EXPECT_GT(l[0], 200);
  EXPECT_EQ(h[2], 255);
  EXPECT_NEAR(h[1], 128, 3);  // 1 - 0.5 * (1 - 0)
  EXPECT_EQ(u, cv::Vec3b(0, 0, 0));
}

TEST(FlowIo, EndpointAndAngularErrorExact) {
  cv::Mat truth(4, 4, CV_32FC2, cv::Scalar(1, 0)), est(4, 4, CV_32FC2, cv::Scalar(4, 4));
  truth.at<cv::Vec2f>(0, 0) = cv::Vec2f(1e10f, 0);  // unknown: skipped
  FlowError e = evaluateFlow(est, truth);
  EXPECT_EQ(e.pixels, 15);
  EXPECT_NEAR(e.epe, 5.0, 1e-9);  // |(3,4)|
  EXPECT_NEAR(e.epe_median, 5.0, 1e-6);
  EXPECT_NEAR(e.outliers_3px, 1.0, 1e-12);
  // angle between (4,4,1) and (1,0,1)
  const double expected = std::acos((4.0 + 1.0) / (std::sqrt(33.0) * std::sqrt(2.0))) * 180.0 / M_PI;
  EXPECT_NEAR(e.angular_deg, expected, 1e-4);
  cv::Mat mask(4, 4, CV_8UC1, cv::Scalar(0));
  mask.at<uint8_t>(2, 2) = 255;
  e = evaluateFlow(truth, truth, mask);
  EXPECT_EQ(e.pixels, 1);
  EXPECT_NEAR(e.epe, 0.0, 1e-12);
  EXPECT_NEAR(e.angular_deg, 0.0, 1e-3);
}
