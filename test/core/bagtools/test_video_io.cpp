// Frame sources (image folders, video files) and the video file writer (h264 via ffmpeg, mp4v,
// PNG frames): counts, colour order, size checks, decoded content close to what was written.
#include "fluid_in_video/video/frame_source.h"
#include "fluid_in_video/video/video_file_writer.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>

using fiv::test::TempDir;
using namespace fiv::video;

namespace {

// Smooth RGB frame that changes with the index (codecs keep it well).
cv::Mat makeFrame(int index, cv::Size size) {
  cv::Mat rgb(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(4 * x + 10 * index), cv::saturate_cast<uchar>(5 * y),
                                          cv::saturate_cast<uchar>(128 + 40 * std::sin(0.1 * (x + y) + index)));
  return rgb;
}

double meanAbsDiff(const cv::Mat& a, const cv::Mat& b) { return cv::mean(cv::abs(a - b) + cv::abs(b - a))[0]; }

}  // namespace

TEST(FrameSource, ImageFolderSortedRgbOrder) {
  TempDir tmp;
  std::filesystem::create_directories(tmp / "seq");
  for (int i = 4; i >= 0; --i) {
    cv::Mat bgr(24, 32, CV_8UC3, cv::Scalar(10 + i, 20, 30));  // B G R
    cv::imwrite(tmp / ("seq/img_" + std::to_string(i) + ".png"), bgr);
  }
  std::ofstream(tmp / "seq/notes.txt") << "not an image";
  FrameSource src;
  std::string error;
  ASSERT_TRUE(src.open(tmp / "seq", &error)) << error;
  EXPECT_EQ(src.count(), 5);
  EXPECT_EQ(src.size(), cv::Size(32, 24));
  EXPECT_FALSE(src.isVideo());
  cv::Mat rgb;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(src.next(&rgb, &error)) << error;
    EXPECT_EQ(rgb.type(), CV_8UC3);
    EXPECT_EQ(rgb.at<cv::Vec3b>(3, 3), cv::Vec3b(30, 20, 10 + i));  // R G B, in file-name order
  }
  EXPECT_FALSE(src.next(&rgb, &error));
  EXPECT_TRUE(error.empty()) << error;  // plain end, no error
}

TEST(FrameSource, ErrorsNameTheCause) {
  TempDir tmp;
  FrameSource src;
  std::string error;
  EXPECT_FALSE(src.open(tmp / "nothing_here", &error));
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
  std::filesystem::create_directories(tmp / "empty");
  EXPECT_FALSE(src.open(tmp / "empty", &error));
  EXPECT_NE(error.find("no image"), std::string::npos) << error;
  std::ofstream(tmp / "fake.avi") << "this is not a video";
  EXPECT_FALSE(src.open(tmp / "fake.avi", &error));
  EXPECT_FALSE(error.empty());
  // A folder whose second image has another size: refused at that frame.
  std::filesystem::create_directories(tmp / "mixed");
  cv::imwrite(tmp / "mixed/0.png", cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(1)));
  cv::imwrite(tmp / "mixed/1.png", cv::Mat(20, 32, CV_8UC3, cv::Scalar::all(1)));
  ASSERT_TRUE(src.open(tmp / "mixed", &error)) << error;
  cv::Mat rgb;
  EXPECT_TRUE(src.next(&rgb, &error));
  EXPECT_FALSE(src.next(&rgb, &error));
  EXPECT_NE(error.find("32x20"), std::string::npos) << error;
}

TEST(FrameSource, VideoFileCountsDecodedFrames) {
  TempDir tmp;
  const cv::Size size(64, 48);
  {
    cv::VideoWriter w(tmp / "clip.avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 12.0, size);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 7; ++i) {
      cv::Mat bgr;
      cv::cvtColor(makeFrame(i, size), bgr, cv::COLOR_RGB2BGR);
      w.write(bgr);
    }
  }
  FrameSource src;
  std::string error;
  ASSERT_TRUE(src.open(tmp / "clip.avi", &error)) << error;
  EXPECT_TRUE(src.isVideo());
  EXPECT_EQ(src.count(), 7);
  EXPECT_EQ(src.size(), size);
  EXPECT_NEAR(src.fps(), 12.0, 1e-6);
  cv::Mat rgb;
  for (int i = 0; i < 7; ++i) {
    ASSERT_TRUE(src.next(&rgb, &error)) << error;
    EXPECT_LT(meanAbsDiff(rgb, makeFrame(i, size)), 6.0) << "frame " << i;  // MJPG at default quality
  }
}

class VideoWriterCodec : public ::testing::TestWithParam<std::string> {};

TEST_P(VideoWriterCodec, EveryFrameWrittenAndReadable) {
  TempDir tmp;
  VideoWriterParams p;
  p.path = tmp / "out/video.mp4";
  p.codec = GetParam();
  p.fps = 10.0;
  p.png_dir = tmp / "png";
  const cv::Size size(66, 50);
  {
    VideoFileWriter w(p);
    std::string error;
    for (int i = 0; i < 11; ++i) ASSERT_TRUE(w.write(makeFrame(i, size), &error)) << error;
    // A size change is fitted into the video (said once): frame 11 at twice the size (each pixel
    // a 2x2 block) comes back exactly.
    cv::Mat big;
    cv::resize(makeFrame(11, size), big, cv::Size(132, 100), 0, 0, cv::INTER_NEAREST);
    ASSERT_TRUE(w.write(big, &error)) << error;
    EXPECT_NE(w.lastWarning().find("frame is 132x100, the video is 66x50"), std::string::npos) << w.lastWarning();
    EXPECT_EQ(w.frames(), 12);
    EXPECT_EQ(w.backend(), GetParam());
    EXPECT_TRUE(w.close(&error)) << error;
  }
  cv::VideoCapture cap(p.path);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat bgr, rgb;
  int n = 0;
  while (cap.read(bgr)) {
    ASSERT_EQ(bgr.size(), size);
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    // Lossy codecs on a smooth image: a few grey levels (h264 crf 18 / mp4v default quality).
    EXPECT_LT(meanAbsDiff(rgb, makeFrame(n, size)), 8.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 12);
  for (int i = 0; i < 12; ++i) {  // PNGs are exact
    char name[32];
    std::snprintf(name, sizeof(name), "/frame_%06d.png", i);
    cv::Mat png = cv::imread(p.png_dir + name);
    ASSERT_FALSE(png.empty()) << name;
    cv::cvtColor(png, rgb, cv::COLOR_BGR2RGB);
    EXPECT_EQ(cv::norm(rgb, makeFrame(i, size), cv::NORM_INF), 0.0) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, VideoWriterCodec, ::testing::Values("h264", "mp4v"));

TEST(VideoWriter, OtherSizesAreFittedOrRefused) {
  TempDir tmp;
  VideoWriterParams p;
  p.path = tmp / "fit.mp4";
  p.png_dir = tmp / "fit_png";
  {
    VideoFileWriter w(p);
    std::string error;
    ASSERT_TRUE(w.write(makeFrame(0, cv::Size(40, 30)), &error)) << error;
    ASSERT_TRUE(w.write(cv::Mat(cv::Size(80, 30), CV_8UC3, cv::Scalar(200, 100, 50)), &error)) << error;
    EXPECT_TRUE(w.close(&error)) << error;
  }
  // The wide frame (aspect 8:3) in 40x30: scaled to 40x15, centred, black above and below.
  const cv::Mat f = cv::imread(tmp / "fit_png/frame_000001.png");
  ASSERT_EQ(f.size(), cv::Size(40, 30));
  EXPECT_EQ(f.at<cv::Vec3b>(15, 20), cv::Vec3b(50, 100, 200));  // BGR on disk
  EXPECT_EQ(f.at<cv::Vec3b>(2, 20), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(f.at<cv::Vec3b>(27, 20), cv::Vec3b(0, 0, 0));
  p.fit_other_sizes = false;
  p.path = tmp / "refuse.mp4";
  p.png_dir.clear();
  VideoFileWriter w(p);
  std::string error;
  ASSERT_TRUE(w.write(makeFrame(0, cv::Size(40, 30)), &error)) << error;
  EXPECT_FALSE(w.write(makeFrame(0, cv::Size(32, 32)), &error));
  EXPECT_NE(error.find("32x32"), std::string::npos) << error;
  EXPECT_EQ(w.frames(), 1);
}

TEST(VideoWriter, OddSizeIsPaddedForH264) {
  TempDir tmp;
  VideoWriterParams p;
  p.path = tmp / "odd.mp4";
  VideoFileWriter w(p);
  std::string error;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(w.write(makeFrame(i, cv::Size(33, 25)), &error)) << error;
  ASSERT_TRUE(w.close(&error)) << error;
  cv::VideoCapture cap(p.path);
  cv::Mat f;
  ASSERT_TRUE(cap.read(f));
  EXPECT_EQ(f.size(), cv::Size(34, 26));  // yuv420p needs even sizes: one padded column and row
}

TEST(VideoWriter, InvalidParamsAndFrames) {
  VideoWriterParams p;
  EXPECT_FALSE(p.validate().empty());  // no path, no png_dir
  p.path = "/tmp/x.mp4";
  p.codec = "vp9";
  EXPECT_NE(p.validate().find("codec"), std::string::npos);
  p.codec = "h264";
  p.fps = 0;
  EXPECT_NE(p.validate().find("fps"), std::string::npos);
  TempDir tmp;
  VideoWriterParams ok;
  ok.path = tmp / "v.mp4";
  VideoFileWriter w(ok);
  std::string error;
  EXPECT_FALSE(w.write(cv::Mat(8, 8, CV_32FC1, cv::Scalar(0.5)), &error));
  EXPECT_NE(error.find("CV_8UC3"), std::string::npos);
  EXPECT_EQ(w.frames(), 0);
}
