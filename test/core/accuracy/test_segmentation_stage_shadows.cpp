// The segmentation stage (what fiv_batch and the nodelet run) on a scene with cast shadows and
// ±5 % exposure flicker: it computes the background geometry itself (graph-cut stereo of the
// mean background pair) and keeps the shadows background, also after a restore from the saved
// background and after a live parameter rebuild. creature_box is held out: no default was chosen
// on it (docs/segmentation.md).
#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace {

using fiv::StageStatus;
using namespace fiv::segmentation;

std::vector<fiv::synthetic::Frame> creatureBox() {
  fiv::synthetic::SceneParams sp;
  sp.scene = "creature_box";
  sp.frames = 8;
  const fiv::synthetic::SceneRenderer r(sp);
  std::vector<fiv::synthetic::Frame> out;
  for (int i = 0; i < r.numFrames(); ++i) out.push_back(r.render(i));
  return out;
}

struct Scores {
  double min_iou[2] = {1, 1}, mean_iou[2] = {0, 0};
  double shadow_fg[2] = {0, 0};  // share of the objects' cast-shadow pixels labelled foreground
  int frames = 0;
  bool geometry_note = false, fallback_note = false;
};

void score(const fiv::synthetic::Frame& f, const SegmentationOutput& out, Scores* s, double shadow_px[2]) {
  for (int c = 0; c < 2; ++c) {
    const cv::Mat1b m = c ? out.right_mask : out.left_mask, gt = c ? f.right_mask : f.left_mask;
    const cv::Mat1b sh = c ? f.right_shadow : f.left_shadow;
    const double iou = scoreMask(m, gt).iou;
    s->min_iou[c] = std::min(s->min_iou[c], iou);
    s->mean_iou[c] += iou;
    s->shadow_fg[c] += cv::countNonZero(sh & m);
    shadow_px[c] += cv::countNonZero(sh);
  }
  ++s->frames;
}

void finish(Scores* s, const double shadow_px[2]) {
  for (int c = 0; c < 2; ++c) {
    s->mean_iou[c] /= std::max(1, s->frames);
    s->shadow_fg[c] /= std::max(1.0, shadow_px[c]);
  }
}

void notes(const SegmentationOutput& out, Scores* s) {
  for (const auto& n : out.notes) {
    s->geometry_note |= n.text.find("background geometry: graph-cut stereo") != std::string::npos;
    s->fallback_note |= n.text.find("background geometry not computed") != std::string::npos;
  }
}

Scores run(const std::vector<fiv::synthetic::Frame>& frames, const SegmentationStageParams& p) {
  SegmentationStage stage(p);
  Scores s;
  double shadow_px[2] = {0, 0};
  for (const auto& f : frames) {
    const SegmentationOutput out = stage.process({f.time, f.left_rgb, f.right_rgb});
    notes(out, &s);
    if (f.background_only) {
      EXPECT_EQ(out.status, StageStatus::kBackground);
      continue;
    }
    EXPECT_EQ(out.status, StageStatus::kOk) << out.reason;
    if (out.status != StageStatus::kOk) return s;
    score(f, out, &s, shadow_px);
  }
  finish(&s, shadow_px);
  return s;
}

void print(const char* what, const Scores& s) {
  for (int c = 0; c < 2; ++c)
    std::printf("[stage] creature_box %-10s %-5s IoU min %.4f mean %.4f  cast shadow -> foreground %.3f\n", what,
                c ? "right" : "left", s.min_iou[c], s.mean_iou[c], s.shadow_fg[c]);
}

// Measured over these 8 frames (320x240), left / right: with the geometry IoU min 0.912 / 0.931
// (0.728 / 0.731 on the first object frame before its seeding cut kept the shadow model off the
// nearer surfaces), mean 0.925 / 0.939, 0.3 / 0.5 % of the cast shadow foreground; colour only (use_geometry false)
// min 0.378 / 0.373, mean 0.489 / 0.497, 21 / 19 % of the cast shadow foreground. The 0.95 is not reached on this held-out scene
// (a small creature coloured much like the floor, thin legs); the bounds guard what is reached.
TEST(SegmentationStageShadows, HeldOutCreatureBoxUsesTheBackgroundGeometry) {
  const auto frames = creatureBox();
  SegmentationStageParams colour;
  colour.use_geometry = false;
  const Scores s = run(frames, SegmentationStageParams()), c = run(frames, colour);
  print("geometry", s);
  print("colour", c);
  EXPECT_TRUE(s.geometry_note);
  EXPECT_FALSE(s.fallback_note);
  EXPECT_FALSE(c.geometry_note);
  for (int cam = 0; cam < 2; ++cam) {
    EXPECT_GE(s.min_iou[cam], 0.88) << "camera " << cam;
    EXPECT_GE(s.mean_iou[cam], 0.90) << "camera " << cam;
    EXPECT_LT(s.shadow_fg[cam], 0.02) << "camera " << cam;
    EXPECT_GT(s.mean_iou[cam], c.mean_iou[cam] + 0.25) << "camera " << cam;
    EXPECT_GT(c.shadow_fg[cam], 0.1) << "camera " << cam;  // the scene does test shadows
  }
}

// A respawned stage restores the background from the record and computes its geometry again:
// the same masks as the stage that ran from the start. A live parameter change rebuilds the
// models with the geometry kept (bc_lambda back to its value: the same masks again), and
// use_geometry = false applied live gives the colour-only masks, which take shadow for object.
TEST(SegmentationStageShadows, GeometryAfterRestoreAndRebuild) {
  const auto frames = creatureBox();
  const auto dir = std::filesystem::temp_directory_path() / ("fiv_seg_geometry_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const int first_object = 5;  // background_frames
  ASSERT_TRUE(frames[first_object].background_only == false && frames[first_object - 1].background_only);

  SegmentationStage first;
  first.setBackgroundStore((dir / "seg").string(), fiv::BackgroundRecord());
  fiv::BackgroundRecord record;
  std::vector<SegmentationOutput> ref;
  for (int i = 0; i < first_object + 3; ++i) {
    const auto out = first.process({frames[i].time, frames[i].left_rgb, frames[i].right_rgb});
    if (out.record_written) record = out.record;
    ref.push_back(out);
  }
  ASSERT_TRUE(record.valid);
  ASSERT_FALSE(first.backgroundDisparity().empty());

  SegmentationStage second;
  second.setBackgroundStore((dir / "seg2").string(), record);
  Scores notes_second;
  for (int i = first_object; i < first_object + 3; ++i) {
    const auto out = second.process({frames[i].time, frames[i].left_rgb, frames[i].right_rgb});
    notes(out, &notes_second);
    ASSERT_EQ(out.status, StageStatus::kOk) << out.reason;
    EXPECT_EQ(cv::countNonZero(out.left_mask != ref[i].left_mask), 0) << "pair " << i;
    EXPECT_EQ(cv::countNonZero(out.right_mask != ref[i].right_mask), 0) << "pair " << i;
  }
  EXPECT_TRUE(notes_second.geometry_note);
  EXPECT_EQ(cv::countNonZero(second.backgroundDisparity() != first.backgroundDisparity()), 0);

  // Rebuild: the geometry is computed once per background, reused.
  SegmentationStageParams p = first.params();
  p.bc.lambda += 1.0;
  ASSERT_EQ(first.updateParams(p), "");
  p.bc.lambda -= 1.0;
  ASSERT_EQ(first.updateParams(p), "");
  const auto& f8 = frames[first_object + 3];
  const auto rebuilt = first.process({f8.time, f8.left_rgb, f8.right_rgb});
  ASSERT_EQ(rebuilt.status, StageStatus::kOk) << rebuilt.reason;
  Scores rebuilt_notes;
  notes(rebuilt, &rebuilt_notes);
  EXPECT_FALSE(rebuilt_notes.geometry_note);  // not recomputed
  const auto o8 = second.process({f8.time, f8.left_rgb, f8.right_rgb});
  ASSERT_EQ(o8.status, StageStatus::kOk) << o8.reason;
  // The rebuilt models start their foreground GMM afresh: compare with the truth, not pixel by pixel.
  double shadow_px[2] = {0, 0};
  Scores with, without;
  score(f8, rebuilt, &with, shadow_px);
  finish(&with, shadow_px);

  p.use_geometry = false;
  ASSERT_EQ(first.updateParams(p), "");
  const auto& f9 = frames[first_object + 4];
  const auto colour = first.process({f9.time, f9.left_rgb, f9.right_rgb});
  ASSERT_EQ(colour.status, StageStatus::kOk) << colour.reason;
  double shadow_px2[2] = {0, 0};
  score(f9, colour, &without, shadow_px2);
  finish(&without, shadow_px2);
  std::printf("[stage] rebuilt with geometry: IoU %.4f / %.4f, shadow -> fg %.3f / %.3f; live use_geometry=false: IoU "
              "%.4f / %.4f, shadow -> fg %.3f / %.3f\n",
              with.min_iou[0], with.min_iou[1], with.shadow_fg[0], with.shadow_fg[1], without.min_iou[0],
              without.min_iou[1], without.shadow_fg[0], without.shadow_fg[1]);
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(with.min_iou[c], 0.70) << "camera " << c;  // measured 0.78 / 0.74
    EXPECT_LT(with.shadow_fg[c], 0.02) << "camera " << c;  // measured 0.000 / 0.000
    EXPECT_GT(without.shadow_fg[c], 0.1) << "camera " << c;  // measured 0.22 / 0.21
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

namespace {

// A background the stereo cannot match (one flat grey: no disparity above 0 anywhere): one
// warning, and the stage goes on from colour (a bright square on the grey is still found).
TEST(SegmentationStageShadows, UnmatchableBackgroundFallsBackToColourOnce) {
  fiv::segmentation::SegmentationStageParams p;
  p.background.frames = 3;
  p.background.frame_period = 0.1;
  fiv::segmentation::SegmentationStage stage(p);
  const cv::Mat grey(48, 64, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat object = grey.clone();
  object(cv::Rect(20, 14, 20, 20)).setTo(cv::Scalar(230, 40, 40));
  int fallback = 0, geometry = 0;
  for (int i = 0; i < 6; ++i) {
    const cv::Mat& img = i < 3 ? grey : object;
    const auto out = stage.process({0.1 * i, img, img});
    for (const auto& n : out.notes) {
      fallback += n.text.find("background geometry not computed") != std::string::npos;
      geometry += n.text.find("background geometry: graph-cut stereo") != std::string::npos;
    }
    if (i < 3) continue;
    ASSERT_EQ(out.status, fiv::StageStatus::kOk) << out.reason;
    EXPECT_GE(cv::countNonZero(out.left_mask(cv::Rect(20, 14, 20, 20))), 380) << "pair " << i;
    EXPECT_LE(cv::countNonZero(out.left_mask), 420) << "pair " << i;
  }
  EXPECT_EQ(fallback, 1);
  EXPECT_EQ(geometry, 0);
  EXPECT_TRUE(stage.backgroundDisparity().empty());
}

}  // namespace
