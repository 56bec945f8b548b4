// viewCorrelation (view_correlation.h) on the synthetic scenes, shadows and flicker included:
// outside the true object mask every object frame still correlates with its scene's background
// well above the segmentation stage's warning level (0.5; lowest measured 0.85, hall_objects); a
// colour-inverted frame does not. A camera turned by a tenth of the view keeps 0.56-0.85 (the
// room's low frequencies): the figure does not tell a moved camera, and the test does not ask it.
#include "fluid_in_video/segmentation/view_correlation.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace fiv;

namespace {

struct Frames {
  std::vector<cv::Mat> background, objects, masks;
};

Frames frames(const std::string& scene) {
  synthetic::SceneParams p;
  p.scene = scene;
  p.width = 160;
  p.height = 120;
  p.background_frames = 5;
  p.frames = 24;
  synthetic::SceneRenderer r(p);
  Frames f;
  for (int i = 0; i < p.background_frames; ++i) f.background.push_back(r.render(i).left_rgb);
  for (int i = p.background_frames; i < p.background_frames + p.frames; i += 3) {
    const synthetic::Frame fr = r.render(i);
    f.objects.push_back(fr.left_rgb);
    f.masks.push_back(fr.left_mask);
  }
  return f;
}

constexpr double kStageWarning = 0.5;  // SegmentationStage warns below it

}  // namespace

TEST(ViewCorrelation, ObjectFramesCorrelateAndChangedViewsDoNot) {
  for (const std::string scene : {"walker", "two_objects", "lamp_walker", "hall_objects", "creature_box"}) {
    const Frames f = frames(scene);
    const cv::Mat1f bg = segmentation::backgroundGrey(f.background);
    ASSERT_FALSE(bg.empty());
    double lowest = 1.0;
    for (std::size_t i = 0; i < f.objects.size(); ++i)
      lowest = std::min(lowest, segmentation::viewCorrelation(f.objects[i], bg, f.masks[i]));
    const cv::Mat inverted = cv::Scalar::all(255) - f.objects.back();
    const double inv = segmentation::viewCorrelation(inverted, bg, f.masks.back());
    std::printf("%-13s object frames >= %.3f, inverted %.3f\n", scene.c_str(), lowest, inv);
    EXPECT_GT(lowest, 1.6 * kStageWarning) << scene;
    EXPECT_LT(inv, -kStageWarning) << scene;
  }
}

TEST(ViewCorrelation, GainDoesNotChangeItAndBadInputIsNaN) {
  const Frames f = frames("walker");
  const cv::Mat1f bg = segmentation::backgroundGrey(f.background);
  cv::Mat darker;
  f.objects.front().convertTo(darker, -1, 0.8);
  EXPECT_NEAR(segmentation::viewCorrelation(darker, bg), segmentation::viewCorrelation(f.objects.front(), bg), 0.02);
  EXPECT_TRUE(std::isnan(segmentation::viewCorrelation(cv::Mat3b(10, 10, cv::Vec3b(1, 2, 3)), bg)));  // size
  EXPECT_TRUE(std::isnan(segmentation::viewCorrelation(cv::Mat3b(bg.size(), cv::Vec3b(7, 7, 7)), bg)));  // flat
  EXPECT_TRUE(segmentation::backgroundGrey({}).empty());
}
