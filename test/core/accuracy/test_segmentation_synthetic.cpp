// Segmentation accuracy on the synthetic scenes (exact ground-truth masks): Background Cut
// must reach IoU >= 0.95 in both cameras on every foreground frame; MOG2 is measured beside it.
#include "fluid_in_video/segmentation/segmenter.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <memory>
#include <vector>

namespace {

using namespace fiv::segmentation;

struct Stats {
  double min_iou = 1, mean_iou = 0, mean_err = 0, mean_bf = 0;
  int frames = 0;
};

// Runs one back end over a scene, both cameras, and returns per-camera stats.
void runScene(const std::string& backend, const std::vector<fiv::synthetic::Frame>& frames, Stats* left,
              Stats* right) {
  BackgroundCutParams bc;
  Mog2Params mog;
  auto seg_l = makeSegmenter(backend, bc, mog), seg_r = makeSegmenter(backend, bc, mog);
  ASSERT_TRUE(seg_l && seg_r);
  for (const fiv::synthetic::Frame& f : frames) {
    if (f.background_only) {
      ASSERT_TRUE(seg_l->addBackgroundFrame(f.left_rgb));
      ASSERT_TRUE(seg_r->addBackgroundFrame(f.right_rgb));
      continue;
    }
    if (!seg_l->ready()) {
      std::string err;
      ASSERT_TRUE(seg_l->finishBackground(&err)) << err;
      ASSERT_TRUE(seg_r->finishBackground(&err)) << err;
    }
    const auto rl = seg_l->segment(f.left_rgb), rr = seg_r->segment(f.right_rgb);
    ASSERT_TRUE(rl.ok && rr.ok) << rl.error << rr.error;
    const MaskScore sl = scoreMask(rl.mask, f.left_mask), sr = scoreMask(rr.mask, f.right_mask);
    for (auto [st, sc] : {std::make_pair(left, sl), std::make_pair(right, sr)}) {
      st->min_iou = std::min(st->min_iou, sc.iou);
      st->mean_iou += sc.iou;
      st->mean_err += sc.error_rate;
      st->mean_bf += sc.boundary_f;
      st->frames++;
    }
  }
  for (Stats* st : {left, right}) {
    st->mean_iou /= std::max(1, st->frames);
    st->mean_err /= std::max(1, st->frames);
    st->mean_bf /= std::max(1, st->frames);
  }
}

void print(const char* scene, const char* backend, const char* cam, const Stats& s) {
  std::printf("[segmentation] %-11s %-15s %-5s frames %2d  IoU min %.4f mean %.4f  error rate %.4f  boundary F %.3f\n",
              scene, backend, cam, s.frames, s.min_iou, s.mean_iou, s.mean_err, s.mean_bf);
}

class SegmentationSynthetic : public ::testing::TestWithParam<std::string> {};

TEST_P(SegmentationSynthetic, BackgroundCutIoUAtLeast095EveryFrame) {
  fiv::synthetic::SceneParams sp;
  sp.scene = GetParam();
  sp.frames = 12;
  fiv::synthetic::SceneRenderer scene(sp);
  std::vector<fiv::synthetic::Frame> frames;
  for (int i = 0; i < scene.numFrames(); ++i) frames.push_back(scene.render(i));
  Stats l, r, ml, mr;
  runScene("background_cut", frames, &l, &r);
  runScene("mog2", frames, &ml, &mr);
  print(sp.scene.c_str(), "background_cut", "left", l);
  print(sp.scene.c_str(), "background_cut", "right", r);
  print(sp.scene.c_str(), "mog2", "left", ml);
  print(sp.scene.c_str(), "mog2", "right", mr);
  EXPECT_GE(l.min_iou, 0.95);
  EXPECT_GE(r.min_iou, 0.95);
  // The baseline is not held to 0.95, only to being a usable segmentation.
  EXPECT_GE(ml.mean_iou, 0.7);
  EXPECT_GE(mr.mean_iou, 0.7);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SegmentationSynthetic, ::testing::Values("walker", "two_objects"));

}  // namespace
