// The input signature of a saved background (input_signature.h) on the synthetic scenes: a frame
// of the same sequence (object in view, exposure +-5 %) matches the background it was saved from;
// the view of a moved camera or another calibration does not.
#include "fluid_in_video/common/input_signature.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cstdio>

using namespace fiv;

namespace {

synthetic::SceneRenderer renderer(const std::string& scene) {
  synthetic::SceneParams p;
  p.scene = scene;
  p.width = 160;
  p.height = 120;
  p.frames = 20;
  return synthetic::SceneRenderer(p);
}

const std::vector<double> kCalibration = {160, 120, 300, 0, 80, 0, 300, 60, 0, 0, 1, -36};

}  // namespace

TEST(InputSignature, TheSameSequenceMatchesItsBackground) {
  const synthetic::SceneRenderer r = renderer("walker");
  const InputSignature saved = signatureOf(kCalibration, r.render(0).left_rgb);
  for (int i : {8, 15, 24}) {
    for (double gain : {0.95, 1.0, 1.05}) {
      cv::Mat img;
      r.render(i).left_rgb.convertTo(img, -1, gain);
      const SignatureMatch m = compareSignatures(saved, signatureOf(kCalibration, img));
      std::printf("walker frame %d gain %.2f: agreement %.2f\n", i, gain, m.agreement);
      EXPECT_TRUE(m.same) << "frame " << i << ": " << m.why;
      EXPECT_GT(m.agreement, 0.75);
    }
  }
}

TEST(InputSignature, AMovedCameraOrAnotherCalibrationIsAnotherInput) {
  const synthetic::SceneRenderer r = renderer("walker");
  const cv::Mat bg = r.render(0).left_rgb;
  const InputSignature saved = signatureOf(kCalibration, bg);
  // The camera panned by 20 px: the same room, another view.
  cv::Mat moved;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 20, 0, 1, 8);
  cv::warpAffine(bg, moved, shift, bg.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  SignatureMatch m = compareSignatures(saved, signatureOf(kCalibration, moved));
  std::printf("panned view: agreement %.2f\n", m.agreement);
  EXPECT_FALSE(m.same);
  EXPECT_LT(m.agreement, 0.65);
  EXPECT_NE(m.why.find("of the view looks like the saved background"), std::string::npos) << m.why;
  std::vector<double> other = kCalibration;
  other.back() = -30;  // another baseline
  m = compareSignatures(saved, signatureOf(other, bg));
  EXPECT_FALSE(m.same);
  EXPECT_NE(m.why.find("calibration differs"), std::string::npos) << m.why;
  // Unknown parts are not compared.
  EXPECT_TRUE(compareSignatures(saved, signatureOf({}, bg)).same);
  EXPECT_TRUE(compareSignatures(InputSignature(), signatureOf(other, moved)).same);
}

TEST(InputSignature, ThumbnailRoundTripsThroughAList) {
  const InputSignature s = signatureOf(kCalibration, renderer("two_objects").render(3).left_rgb);
  cv::Mat1f back;
  ASSERT_TRUE(thumbnailFromList(thumbnailToList(s.thumbnail), &back));
  EXPECT_EQ(cv::norm(back, s.thumbnail, cv::NORM_INF), 0.0);
  EXPECT_FALSE(thumbnailFromList({1.0, 2.0}, &back));
  EXPECT_EQ(calibrationDigest(kCalibration), s.calibration);
  EXPECT_EQ(s.calibration.size(), 16u);
}
