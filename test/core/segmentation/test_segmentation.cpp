// Exact small cases for the segmentation core: a textured background with a flat square
// object, bad input, empty and all-foreground frames, mask scores.
#include "fluid_in_video/segmentation/segmenter.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace {

using namespace fiv::segmentation;

cv::Mat background(unsigned frame) {
  cv::Mat img(60, 80, CV_8UC3);
  cv::RNG tex(7);
  tex.fill(img, cv::RNG::UNIFORM, 40, 200);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  cv::Mat noise(img.size(), CV_16SC3);
  cv::RNG rng(100 + frame);
  rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
  cv::Mat out;
  img.convertTo(out, CV_16SC3);
  out += noise;
  out.convertTo(out, CV_8UC3);
  return out;
}

class Backends : public ::testing::TestWithParam<std::string> {};

TEST_P(Backends, SquareObjectIsFound) {
  auto seg = makeSegmenter(GetParam(), BackgroundCutParams(), Mog2Params());
  ASSERT_TRUE(seg);
  EXPECT_FALSE(seg->segment(background(0)).ok);  // before the background: an error, no crash
  for (unsigned i = 0; i < 5; ++i) ASSERT_TRUE(seg->addBackgroundFrame(background(i)));
  std::string err;
  ASSERT_TRUE(seg->finishBackground(&err)) << err;
  // Empty scene: no foreground (a valid, all-zero mask).
  auto r = seg->segment(background(9));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_LT(cv::countNonZero(r.mask), 10);
  // A saturated magenta square.
  cv::Mat img = background(10);
  cv::Mat1b truth(img.size(), uchar(0));
  cv::rectangle(img, cv::Rect(20, 15, 30, 25), cv::Scalar(255, 0, 255), cv::FILLED);
  cv::rectangle(truth, cv::Rect(20, 15, 30, 25), 255, cv::FILLED);
  for (int k = 0; k < 2; ++k) {  // twice: the second frame uses the learned foreground GMM
    r = seg->segment(img);
    ASSERT_TRUE(r.ok) << r.error;
    const MaskScore s = scoreMask(r.mask, truth);
    EXPECT_GE(s.iou, 0.95) << GetParam() << " pass " << k;
  }
  // All foreground: an object covering the whole image.
  cv::Mat full(img.size(), CV_8UC3, cv::Scalar(255, 0, 255));
  r = seg->segment(full);
  ASSERT_TRUE(r.ok);
  EXPECT_GT(cv::countNonZero(r.mask), 0.95 * full.total());
  // Bad input: wrong size, wrong type.
  EXPECT_FALSE(seg->segment(cv::Mat(30, 40, CV_8UC3, cv::Scalar::all(0))).ok);
  EXPECT_FALSE(seg->segment(cv::Mat(60, 80, CV_8UC1, cv::Scalar::all(0))).ok);
  EXPECT_FALSE(seg->addBackgroundFrame(cv::Mat(60, 80, CV_32FC3)));
}

INSTANTIATE_TEST_SUITE_P(All, Backends, ::testing::Values("background_cut", "mog2"));

TEST(Segmentation, UnknownBackendAndBadParams) {
  EXPECT_EQ(makeSegmenter("grabcut", BackgroundCutParams(), Mog2Params()), nullptr);
  BackgroundCutParams p;
  p.mix_alpha = 2.0;
  EXPECT_NE(p.validate().find("mix_alpha"), std::string::npos);
  BackgroundCut bc(p);
  ASSERT_TRUE(bc.addBackgroundFrame(background(0)));
  std::string err;
  EXPECT_FALSE(bc.finishBackground(&err));
  EXPECT_NE(err.find("mix_alpha"), std::string::npos);
  BackgroundCut none;
  EXPECT_FALSE(none.finishBackground(&err));
}

TEST(Segmentation, MaskScores) {
  cv::Mat1b a(20, 20, uchar(0)), b(20, 20, uchar(0));
  a(cv::Rect(0, 0, 10, 10)).setTo(255);
  b(cv::Rect(5, 0, 10, 10)).setTo(255);
  const MaskScore s = scoreMask(a, b);
  EXPECT_NEAR(s.iou, 50.0 / 150.0, 1e-12);
  EXPECT_NEAR(s.error_rate, 100.0 / 400.0, 1e-12);
  EXPECT_DOUBLE_EQ(scoreMask(a, a).boundary_f, 1.0);
  EXPECT_DOUBLE_EQ(scoreMask(cv::Mat1b(5, 5, uchar(0)), cv::Mat1b(5, 5, uchar(0))).iou, 1.0);
  cv::Mat1b blobs(20, 20, uchar(0));
  blobs(cv::Rect(0, 0, 2, 2)).setTo(255);
  blobs(cv::Rect(10, 10, 6, 6)).setTo(255);
  removeSmallBlobs(&blobs, 10);
  EXPECT_EQ(cv::countNonZero(blobs), 36);
}

}  // namespace
