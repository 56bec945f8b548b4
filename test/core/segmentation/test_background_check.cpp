// The background frames' check (background_check.h) on the synthetic scenes: the empty frames of
// walker and two_objects pass, with or without a +-5 % exposure flicker; the first frames of a
// sequence with the object there from frame 0 (background_frames 0) do not, for either scene.
#include "fluid_in_video/segmentation/background_check.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace fiv;

namespace {

std::vector<cv::Mat> firstFrames(const std::string& scene, int background, int n, bool flicker = false) {
  synthetic::SceneParams p;
  p.scene = scene;
  p.width = 160;
  p.height = 120;
  p.background_frames = background;
  p.frames = 6;
  synthetic::SceneRenderer r(p);
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) {
    cv::Mat f = r.render(i).left_rgb;
    if (flicker) f.convertTo(f, -1, i % 2 ? 1.05 : 0.95);
    out.push_back(f);
  }
  return out;
}

}  // namespace

TEST(BackgroundCheck, EmptyFramesPass) {
  for (const std::string scene : {"walker", "two_objects"})
    for (bool flicker : {false, true}) {
      const segmentation::BackgroundCheck c =
          segmentation::checkBackgroundFrames(firstFrames(scene, 5, 5, flicker), segmentation::BackgroundCheckParams());
      std::printf("%s%s: %.4f of the view changed\n", scene.c_str(), flicker ? " (flicker)" : "", c.changed_fraction);
      EXPECT_TRUE(c.empty_scene) << scene << " flicker " << flicker << ": " << c.line;
      EXPECT_LT(c.changed_fraction, 1e-3) << scene;
      EXPECT_TRUE(c.line.empty());
    }
}

TEST(BackgroundCheck, AnObjectThereFromTheFirstFrameIsFound) {
  for (const std::string scene : {"walker", "two_objects"}) {
    const segmentation::BackgroundCheck c =
        segmentation::checkBackgroundFrames(firstFrames(scene, 0, 5), segmentation::BackgroundCheckParams());
    std::printf("%s from frame 0: %.4f of the view changed\n", scene.c_str(), c.changed_fraction);
    EXPECT_FALSE(c.empty_scene) << scene;
    EXPECT_GT(c.changed_fraction, 0.003) << scene;
    EXPECT_NE(c.line.find("not the empty scene"), std::string::npos) << c.line;
    EXPECT_GT(c.changed_box.area(), 0);
  }
}

TEST(BackgroundCheck, OneFrameCannotShowMotion) {
  const segmentation::BackgroundCheck c =
      segmentation::checkBackgroundFrames(firstFrames("walker", 0, 1), segmentation::BackgroundCheckParams());
  EXPECT_TRUE(c.empty_scene);
  EXPECT_EQ(c.frames, 1);
}
