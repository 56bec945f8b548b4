// Segmentation under cast shadows and ±5 % exposure flicker (the lamp scenes of the synthetic
// generator), with the background geometry the pipeline has: the graph-cut stereo of the mean
// empty pair, as the stereo stage computes it. The defaults were chosen on lamp_walker and
// hall_objects (docs/segmentation.md); creature_box is held out.
#include "fluid_in_video/segmentation/stereo_segmenter.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace {

using namespace fiv::segmentation;

struct Scores {
  double min_iou[2] = {1, 1}, mean_iou[2] = {0, 0};
  double min_iou_later[2] = {1, 1};  // over the object frames after the first
  double shadow_fg[2] = {0, 0};  // share of the objects' cast-shadow pixels labelled foreground
};

std::vector<fiv::synthetic::Frame> renderScene(const std::string& name, int frames) {
  fiv::synthetic::SceneParams sp;
  sp.scene = name;
  sp.frames = frames;
  const fiv::synthetic::SceneRenderer r(sp);
  std::vector<fiv::synthetic::Frame> out;
  for (int i = 0; i < r.numFrames(); ++i) out.push_back(r.render(i));
  return out;
}

cv::Mat1f backgroundStereo(const std::vector<fiv::synthetic::Frame>& frames) {
  cv::Mat acc_l(frames[0].left_rgb.size(), CV_32FC3, cv::Scalar::all(0)), acc_r = acc_l.clone();
  int n = 0;
  for (const auto& f : frames)
    if (f.background_only) {
      cv::accumulate(f.left_rgb, acc_l);
      cv::accumulate(f.right_rgb, acc_r);
      ++n;
    }
  cv::Mat ml, mr;
  acc_l.convertTo(ml, CV_8UC3, 1.0 / n);
  acc_r.convertTo(mr, CV_8UC3, 1.0 / n);
  const fiv::stereo::StereoResult s = fiv::stereo::computeDisparity(ml, mr, cv::Mat(), fiv::stereo::GraphCutStereoParams());
  EXPECT_TRUE(s.ok) << s.error;
  return s.disparity;
}

Scores run(const std::vector<fiv::synthetic::Frame>& frames, const StereoSegmenterParams& p, const cv::Mat1f& bg_disparity) {
  Scores s;
  StereoSegmenter seg(p);
  double shadow_px[2] = {0, 0};
  int n = 0;
  for (const auto& f : frames) {
    if (f.background_only) {
      EXPECT_TRUE(seg.addBackgroundPair(f.left_rgb, f.right_rgb));
      continue;
    }
    if (!seg.ready()) {
      std::string err;
      EXPECT_TRUE(seg.finishBackground(&err)) << err;
      if (!bg_disparity.empty()) {
        EXPECT_TRUE(seg.setBackgroundDisparity(bg_disparity));  // the right view's: warped from it
      }
    }
    const StereoSegmentation r = seg.segment(f.left_rgb, f.right_rgb);
    EXPECT_TRUE(r.ok) << r.error;
    if (!r.ok) return s;
    for (int c = 0; c < 2; ++c) {
      const cv::Mat1b m = c ? r.right_mask : r.left_mask, gt = c ? f.right_mask : f.left_mask, sh = c ? f.right_shadow : f.left_shadow;
      const double iou = scoreMask(m, gt).iou;
      s.min_iou[c] = std::min(s.min_iou[c], iou);
      if (n > 0) s.min_iou_later[c] = std::min(s.min_iou_later[c], iou);
      s.mean_iou[c] += iou;
      s.shadow_fg[c] += cv::countNonZero(sh & m);
      shadow_px[c] += cv::countNonZero(sh);
    }
    ++n;
  }
  for (int c = 0; c < 2; ++c) {
    s.mean_iou[c] /= std::max(1, n);
    s.shadow_fg[c] /= std::max(1.0, shadow_px[c]);
  }
  return s;
}

StereoSegmenterParams oldModel() {
  StereoSegmenterParams p;
  p.background_cut.shadow_weight = 0;
  p.background_cut.change_weight = 0;
  p.background_cut.geometry_weight = 0;
  p.background_cut.compensate_exposure = false;
  p.use_geometry = false;
  return p;
}

void print(const char* scene, const char* model, const Scores& s) {
  for (int c = 0; c < 2; ++c)
    std::printf("[shadows] %-12s %-8s %-5s IoU min %.4f (after the first frame %.4f) mean %.4f  cast shadow -> foreground %.3f\n",
                scene, model, c ? "right" : "left", s.min_iou[c], s.min_iou_later[c], s.mean_iou[c], s.shadow_fg[c]);
}

// A tuning scene: the bound of the issue, IoU >= 0.95 on every object frame in both cameras
// (measured over these 8 frames: min 0.962 / 0.964 left / right; the model without shadow
// handling min 0.60 / 0.64, mean 0.73 / 0.75, half of the cast shadow taken as foreground).
TEST(SegmentationShadows, LampWalkerEveryFrameAtLeast095) {
  const auto frames = renderScene("lamp_walker", 8);
  const cv::Mat1f bg = backgroundStereo(frames);
  const Scores s = run(frames, StereoSegmenterParams(), bg), old = run(frames, oldModel(), cv::Mat1f());
  print("lamp_walker", "default", s);
  print("lamp_walker", "old", old);
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(s.min_iou[c], 0.95) << "camera " << c;
    EXPECT_LT(s.shadow_fg[c], 0.01) << "camera " << c;
    EXPECT_GT(s.mean_iou[c], old.mean_iou[c] + 0.15) << "camera " << c;
    EXPECT_GT(old.shadow_fg[c], 0.2) << "camera " << c;  // the scene does test shadows
  }
}

// The held-out scene (not used to choose any default): a small creature, coloured much like the
// floor, with thin legs. The 0.95 is NOT reached here (measured over these 8 frames: min
// 0.912 / 0.931, mean 0.925 / 0.939; before the seeding cut kept the shadow model off the nearer
// surfaces the first object frame was 0.728 / 0.731: the seeded foreground model lacked the
// creature's dark side; the old model mean 0.49 / 0.48); the bounds below guard what is reached.
TEST(SegmentationShadows, HeldOutCreatureBox) {
  const auto frames = renderScene("creature_box", 8);
  const cv::Mat1f bg = backgroundStereo(frames);
  const Scores s = run(frames, StereoSegmenterParams(), bg), old = run(frames, oldModel(), cv::Mat1f());
  print("creature_box", "default", s);
  print("creature_box", "old", old);
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(s.min_iou[c], 0.88) << "camera " << c;
    EXPECT_GE(s.min_iou_later[c], 0.88) << "camera " << c;
    EXPECT_GE(s.mean_iou[c], 0.90) << "camera " << c;
    EXPECT_LT(s.shadow_fg[c], 0.03) << "camera " << c;
    EXPECT_GT(s.mean_iou[c], old.mean_iou[c] + 0.3) << "camera " << c;
  }
}

}  // namespace
