// The stages' policies over time (common/stage.h): background period by stamps, the failure
// policy, save and restore, gap resets, time jumps. Small synthetic frames (synthetic/scene.h).
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/completion/completion_stage.h"
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/scene_flow_stage.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/fluid_stage.h"
#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "fluid_in_video/stereo/stereo_stage.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace {

using fiv::StageStatus;

fiv::synthetic::SceneRenderer walker(int frames = 6) {
  fiv::synthetic::SceneParams p;
  p.width = 160;
  p.height = 120;
  p.fx = 150.0;
  p.frames = frames;
  p.background_frames = 5;
  return fiv::synthetic::SceneRenderer(p);
}

std::string tempDir(const char* name) {
  const auto d = std::filesystem::temp_directory_path() / (std::string("fiv_stage_") + name + "_" +
                                                             std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

TEST(SegmentationStage, BackgroundPeriodByStampsSurvivesDroppedPairs) {
  const auto scene = walker();
  fiv::segmentation::SegmentationStage stage;
  // Pairs 1 and 2 of the 5 background pairs are dropped upstream: only their camera_info stamps arrive.
  std::vector<StageStatus> status;
  bool warned_fewer = false, built = false;
  for (int i = 0; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    if (i == 1 || i == 2) {
      stage.observeStamp(f.time);
      continue;
    }
    const auto out = stage.process({f.time, f.left_rgb, f.right_rgb});
    status.push_back(out.status);
    built |= out.background_built;
    for (const auto& n : out.notes) warned_fewer |= n.text.find("only 3 of 5 background pairs") != std::string::npos;
    if (out.status == StageStatus::kBackground) {
      EXPECT_EQ(cv::countNonZero(out.left_mask), 0);
    }
    if (f.background_only) EXPECT_EQ(out.status, StageStatus::kBackground) << "pair " << i;
    else EXPECT_EQ(out.status, StageStatus::kOk) << "pair " << i << ": " << out.reason;
  }
  EXPECT_TRUE(built);
  EXPECT_TRUE(warned_fewer);
  EXPECT_TRUE(stage.ready());
}

TEST(SegmentationStage, FailedBackgroundIsNeverLearnedFromForeground) {
  const auto scene = walker();
  fiv::segmentation::SegmentationStageParams p;
  p.bc.background.gmm_samples = 100;  // < 4 x 32 components: the GMM fit fails
  p.bc.background.gmm_components = 32;
  fiv::segmentation::SegmentationStage stage(p);
  int dropped = 0, background = 0;
  for (int i = 0; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    const auto out = stage.process({f.time, f.left_rgb, f.right_rgb});
    if (out.status == StageStatus::kBackground) ++background;
    if (out.dropped()) {
      ++dropped;
      EXPECT_NE(out.reason.find("no background model"), std::string::npos) << out.reason;
    }
  }
  EXPECT_EQ(background, 5);                      // only the empty pairs, once
  EXPECT_EQ(dropped, scene.numFrames() - 5);     // every later pair, not a new background period
  EXPECT_FALSE(stage.ready());
}

TEST(SegmentationStage, RestoresASavedBackgroundMidSequence) {
  const auto scene = walker();
  const std::string dir = tempDir("seg");
  fiv::segmentation::SegmentationStage first;
  first.setBackgroundStore(dir + "/seg", fiv::BackgroundRecord());
  fiv::BackgroundRecord record;
  cv::Mat1b mask_first;
  for (int i = 0; i < 7; ++i) {
    const auto f = scene.render(i);
    const auto out = first.process({f.time, f.left_rgb, f.right_rgb});
    if (out.record_written) record = out.record;
    if (i == 6) mask_first = out.left_mask;
  }
  ASSERT_TRUE(record.valid);
  EXPECT_EQ(record.count, 5);
  // A new stage (a respawned node) whose first pair is past the period restores the model
  // instead of learning foreground: the masks of the next pair match.
  fiv::segmentation::SegmentationStage second;
  second.setBackgroundStore(dir + "/seg2", record);
  // Frame 5 primes the foreground GMM as in the first run, then frame 6 is compared.
  const auto f5 = scene.render(5), f6 = scene.render(6);
  const auto o5 = second.process({f5.time, f5.left_rgb, f5.right_rgb});
  EXPECT_TRUE(o5.background_built);
  EXPECT_EQ(o5.status, StageStatus::kOk) << o5.reason;
  const auto o6 = second.process({f6.time, f6.left_rgb, f6.right_rgb});
  ASSERT_EQ(o6.status, StageStatus::kOk);
  EXPECT_EQ(cv::countNonZero(o6.left_mask != mask_first), 0);
  std::filesystem::remove_all(dir);
}

fiv::stereo::StereoInput stereoInput(const fiv::synthetic::Frame& f, const fiv::StereoCamera& cam) {
  fiv::stereo::StereoInput in;
  in.stamp = f.time;
  in.left = f.left_rgb;
  in.right = f.right_rgb;
  in.mask = f.left_mask;
  in.camera = cam;
  return in;
}

TEST(StereoStage, BackgroundGeometryOnceThenSavedAndRestored) {
  const auto scene = walker();
  const fiv::StereoCamera cam = scene.camera();
  fiv::stereo::StereoStageParams p;
  p.gc.max_disparity = 40;
  const std::string dir = tempDir("stereo");
  fiv::stereo::StereoStage stage(p);
  stage.setBackgroundStore(dir + "/st", fiv::BackgroundRecord());
  fiv::BackgroundRecord record;
  fiv::BackgroundGeometryPtr background;
  for (int i = 0; i < 7; ++i) {
    const auto f = scene.render(i);
    const auto out = stage.process(stereoInput(f, cam));
    if (f.background_only) {
      EXPECT_EQ(out.status, StageStatus::kBackground);
      EXPECT_TRUE(out.mesh.empty());
    } else {
      ASSERT_EQ(out.status, StageStatus::kOk) << out.reason;
      EXPECT_GT(out.mesh.numVertices(), 100u);
      if (!background) background = out.background;
      EXPECT_EQ(out.background, background);  // the same geometry from then on
    }
    if (out.record_written) record = out.record;
  }
  ASSERT_TRUE(background);
  // The background disparity is the true one within a pixel on most of the image.
  const auto f0 = scene.render(0);
  const cv::Mat1f truth = f0.left_disparity;
  int close = 0, valid = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x)
      if (std::isfinite(background->disparity(y, x)) && truth(y, x) <= 40) {
        ++valid;
        close += std::abs(background->disparity(y, x) - truth(y, x)) < 1.0f;
      }
  EXPECT_GT(valid, truth.total() / 2);
  EXPECT_GT(close, 0.8 * valid);
  ASSERT_TRUE(record.valid);
  fiv::stereo::StereoStage restored(p);
  restored.setBackgroundStore(dir + "/st2", record);
  const auto out = restored.process(stereoInput(scene.render(6), cam));
  EXPECT_TRUE(out.background_built);
  ASSERT_TRUE(out.background);
  const cv::Mat1f& a = out.background->disparity;
  const cv::Mat1f& b = background->disparity;
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data, b.data, a.total() * sizeof(float)), 0);  // bit for bit, NaN included
  std::filesystem::remove_all(dir);
}

TEST(StereoStage, NoBackgroundFromForegroundPairs) {
  const auto scene = walker();
  fiv::stereo::StereoStageParams p;
  p.gc.max_disparity = 40;
  fiv::stereo::StereoStage stage(p);
  // The first pair seen is past the background period (3 frame periods known from camera_info).
  for (int i = 0; i < 6; ++i) stage.observeStamp(scene.frameTime(i));
  const auto out = stage.process(stereoInput(scene.render(6), scene.camera()));
  EXPECT_EQ(out.status, StageStatus::kOk);
  EXPECT_FALSE(out.background);
  bool said = false;
  for (const auto& n : out.notes) said |= n.text.find("none is matched on foreground") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(StereoStage, SgbmMethodMedianBackground) {
  const auto scene = walker();
  fiv::stereo::StereoStageParams p;
  p.method = "sgbm";
  p.sgbm.disparity_range = 48;
  fiv::stereo::StereoStage stage(p);
  fiv::stereo::StereoOutput out;
  for (int i = 0; i < 6; ++i) out = stage.process(stereoInput(scene.render(i), scene.camera()));
  ASSERT_EQ(out.status, StageStatus::kOk) << out.reason;
  ASSERT_TRUE(out.background);
  EXPECT_EQ(out.max_disparity, 47);
  // Masked: no disparity outside the foreground.
  const auto f = scene.render(5);
  for (int y = 0; y < out.disparity.rows; ++y)
    for (int x = 0; x < out.disparity.cols; ++x)
      if (!f.left_mask.at<uchar>(y, x)) {
        ASSERT_FALSE(std::isfinite(out.disparity(y, x)));
      }
  EXPECT_GT(out.mesh.numVertices(), 50u);
}

fiv::flow::SceneFlowInput flowInput(const fiv::synthetic::Frame& f, double stamp, const fiv::StereoCamera& cam) {
  fiv::flow::SceneFlowInput in;
  in.stamp = stamp;
  in.left = f.left_rgb;
  in.right = f.right_rgb;
  in.left_mask = f.left_mask;
  in.right_mask = f.right_mask;
  cv::Mat1f depth(f.left_depth.size(), std::numeric_limits<float>::quiet_NaN());
  f.left_depth.copyTo(depth, f.left_mask);
  in.depth = depth;
  in.camera = cam;
  cv::Mat1f disparity(f.left_disparity.size(), std::numeric_limits<float>::quiet_NaN());
  f.left_disparity.copyTo(disparity, f.left_mask);
  in.mesh = fiv::stereo::disparityToMesh(disparity, cam, fiv::stereo::TriangulationParams());
  return in;
}

TEST(SceneFlowStage, GapsAndJumpsStartANewSequence) {
  const auto scene = walker();
  const fiv::StereoCamera cam = scene.camera();
  fiv::flow::SceneFlowStage stage;
  const auto f5 = scene.render(5), f6 = scene.render(6), f7 = scene.render(7), f8 = scene.render(8);
  auto o = stage.process(flowInput(f5, f5.time, cam));
  EXPECT_TRUE(o.emitted);
  EXPECT_FALSE(o.measured);  // first frame of a sequence
  o = stage.process(flowInput(f6, f6.time, cam));
  EXPECT_TRUE(o.measured);
  EXPECT_GT(o.stats.measured, 50);
  o = stage.process(flowInput(f7, f6.time + 5.0, cam));  // 5 s gap > max_frame_gap
  EXPECT_FALSE(o.measured);
  o = stage.process(flowInput(f8, f6.time, cam));  // back in time
  EXPECT_FALSE(o.measured);
  for (const auto& v : o.mesh.velocities) ASSERT_EQ(v.squaredNorm(), 0.f);
}

TEST(SceneFlowStage, ForwardDifferenceHoldsOneFrame) {
  const auto scene = walker();
  const fiv::StereoCamera cam = scene.camera();
  fiv::flow::SceneFlowStageParams p;
  p.difference = "forward";
  fiv::flow::SceneFlowStage stage(p);
  const auto f5 = scene.render(5), f6 = scene.render(6);
  auto o = stage.process(flowInput(f5, f5.time, cam));
  EXPECT_FALSE(o.emitted);
  o = stage.process(flowInput(f6, f6.time, cam));
  ASSERT_TRUE(o.emitted);
  EXPECT_DOUBLE_EQ(o.stamp, f5.time);
  EXPECT_TRUE(o.measured);
  EXPECT_TRUE(stage.pending());
  o = stage.flush("end of input");
  ASSERT_TRUE(o.emitted);
  EXPECT_DOUBLE_EQ(o.stamp, f6.time);
  EXPECT_FALSE(o.measured);
}

// The stage carries the temporal prior along a sequence: the walker sped up 7x (its arms move
// ~25 px a frame, 3-4 times their width; as fiv_select_flow's walker@7.0 pair), frames 9-12: the
// flow of the third pair (11 -> 12) is nearer the truth with it than without, in both
// difference modes.
TEST(SceneFlowStage, TemporalPriorAlongASequence) {
  fiv::synthetic::SceneParams sp;
  sp.frames = 12;
  sp.speed = 7.0;
  const fiv::synthetic::SceneRenderer scene(sp);
  const fiv::StereoCamera cam = scene.camera();
  const auto earlier = scene.render(11);
  cv::Mat truth = earlier.left_flow.clone();
  std::vector<cv::Mat> uv;
  cv::split(truth, uv);
  truth.setTo(cv::Scalar(1e10, 1e10), (earlier.left_mask == 0) | (uv[0] != uv[0]));  // background, hidden at 12
  std::vector<fiv::flow::SceneFlowInput> inputs;
  for (int i = 9; i <= 12; ++i) inputs.push_back(flowInput(scene.render(i), scene.frameTime(i), cam));
  for (const char* difference : {"backward", "forward"}) {
    double epe[2];
    for (int prior = 0; prior < 2; ++prior) {
      fiv::flow::SceneFlowStageParams p;
      p.difference = difference;
      p.flow.temporal_prior = prior == 1;
      fiv::flow::SceneFlowStage stage(p);
      fiv::flow::SceneFlowOutput o;
      for (const auto& in : inputs) o = stage.process(in);
      ASSERT_TRUE(o.measured);
      epe[prior] = fiv::flow::evaluateFlow(o.left_flow, truth).epe;  // left_flow: 11 -> 12 in both modes
    }
    std::printf("%s: left flow EPE of the third pair without / with the prior %.3f / %.3f px\n", difference, epe[0],
                epe[1]);
    EXPECT_LT(epe[1], 0.9 * epe[0]) << difference;
  }
}

TEST(CompletionStage, GapRestartsFromStereoOnly) {
  const auto scene = walker(8);
  const fiv::StereoCamera cam = scene.camera();
  fiv::completion::CompletionStageParams p;
  p.core.poisson.resolution = 40;
  fiv::completion::CompletionStage stage(p);
  auto input = [&](int i, double stamp) {
    const auto f = scene.render(i);
    fiv::completion::CompletionInput in;
    in.stamp = stamp;
    in.camera = cam;
    in.geometry = flowInput(f, stamp, cam).mesh;
    in.left_mask = f.left_mask;
    in.right_mask = f.right_mask;
    return in;
  };
  auto o = stage.process(input(5, scene.frameTime(5)));
  ASSERT_FALSE(o.dropped()) << o.reason;
  EXPECT_TRUE(fiv::analyzeTopology(o.mesh).closed());
  EXPECT_FALSE(o.details.used_prediction);
  o = stage.process(input(6, scene.frameTime(6)));
  ASSERT_FALSE(o.dropped()) << o.reason;
  EXPECT_TRUE(o.details.used_prediction);
  o = stage.process(input(7, scene.frameTime(6) + 10.0));  // > max_frame_gap (2 s)
  ASSERT_FALSE(o.dropped()) << o.reason;
  EXPECT_FALSE(o.details.used_prediction);
  bool said = false;
  for (const auto& n : o.notes) said |= n.text.find("restarting from stereo only") != std::string::npos;
  EXPECT_TRUE(said);
  // No geometry and no prediction: dropped with an empty mesh.
  fiv::completion::CompletionStage fresh(p);
  fiv::completion::CompletionInput empty = input(5, 0.0);
  empty.geometry = fiv::Mesh();
  o = fresh.process(empty);
  EXPECT_TRUE(o.dropped());
  EXPECT_TRUE(o.mesh.empty());
}

// The background frames (no foreground in either mask, no geometry, nothing to predict) are no
// object, not a fault: an empty mesh, not dropped, one INFO line for the run (the demo logged an
// ERROR per background frame, throttled).
TEST(CompletionStage, NothingInViewIsAnEmptyMeshSaidOnce) {
  const auto scene = walker(8);
  fiv::completion::CompletionStageParams p;
  p.core.poisson.resolution = 40;
  fiv::completion::CompletionStage stage(p);
  int info = 0, other = 0;
  for (int i = 0; i < 3; ++i) {
    const auto f = scene.render(i);
    fiv::completion::CompletionInput in;
    in.stamp = scene.frameTime(i);
    in.camera = scene.camera();
    in.left_mask = cv::Mat1b(f.left_mask.size(), uchar(0));
    in.right_mask = cv::Mat1b(f.right_mask.size(), uchar(0));
    const auto o = stage.process(in);
    EXPECT_FALSE(o.dropped()) << o.reason;
    EXPECT_TRUE(o.mesh.empty());
    for (const auto& n : o.notes) {
      if (n.level == fiv::StageNote::Level::kDebug) continue;
      const bool said = n.level == fiv::StageNote::Level::kInfo && n.text.find("no object in view") != std::string::npos;
      (said ? info : other)++;
    }
  }
  EXPECT_EQ(info, 1);
  EXPECT_EQ(other, 0);
  stage.reset();  // a new sequence says it again
  fiv::completion::CompletionInput in;
  in.stamp = 0.0;
  in.camera = scene.camera();
  const auto o = stage.process(in);
  EXPECT_FALSE(o.dropped());
  ASSERT_EQ(o.notes.size(), 1u);
  EXPECT_EQ(o.notes[0].level, fiv::StageNote::Level::kInfo);
}

fiv::fluid::FluidStageParams smallFluid() {
  fiv::fluid::FluidStageParams p;
  p.fluid.domain_min = Eigen::Vector3d(0, 0, 0);
  p.fluid.domain_max = Eigen::Vector3d(0.8, 0.8, 0.8);
  p.fluid.voxel_size = 0.1;
  fiv::fluid::InitialVolume v;
  v.shape.min_corner = Eigen::Vector3d(0, 0, 0);
  v.shape.max_corner = Eigen::Vector3d(0.8, 0.8, 0.2);
  p.scene.volumes.push_back(v);
  return p;
}

fiv::fluid::FluidInput fluidInput(double stamp) {
  fiv::fluid::FluidInput in;
  in.stamp = stamp;
  in.object = fiv::makeBox(Eigen::Vector3f(0.3f, 0.3f, 0.3f), Eigen::Vector3f(0.5f, 0.5f, 0.5f));
  in.object.velocities.assign(in.object.positions.size(), Eigen::Vector3f::Zero());
  in.want_surface = false;
  return in;
}

TEST(FluidStage, TimeFollowsTheStampsWithJumpsAndCaps) {
  fiv::fluid::FluidStage stage(smallFluid());
  ASSERT_TRUE(stage.ok()) << stage.error();
  auto o = stage.process(fluidInput(100.0));
  EXPECT_EQ(o.status, StageStatus::kOk) << o.reason;
  EXPECT_DOUBLE_EQ(o.sim_time, 0.0);
  o = stage.process(fluidInput(100.1));
  EXPECT_NEAR(o.sim_time, 0.1, 1e-9);
  EXPECT_FALSE(o.volume.data.empty());
  // The same stamp again: dropped, the last state again.
  o = stage.process(fluidInput(100.1));
  EXPECT_TRUE(o.dropped());
  EXPECT_NEAR(o.sim_time, 0.1, 1e-9);
  // A jump back of more than 1 s: a new simulation from that stamp.
  o = stage.process(fluidInput(50.0));
  EXPECT_EQ(o.status, StageStatus::kOk) << o.reason;
  EXPECT_DOUBLE_EQ(o.sim_time, 0.0);
  // max_frame_sim_time caps a long gap.
  fiv::fluid::FluidStageParams capped = smallFluid();
  capped.max_frame_sim_time = 0.05;
  fiv::fluid::FluidStage live(capped);
  live.process(fluidInput(0.0));
  o = live.process(fluidInput(2.0));
  EXPECT_NEAR(o.sim_time, 0.05, 1e-9);
  // An unusable (open) mesh keeps the last solid: dropped with the reason, the fluid still advances.
  fiv::fluid::FluidInput bad = fluidInput(2.04);
  bad.object.triangles.pop_back();
  o = live.process(bad);
  EXPECT_TRUE(o.dropped());
  EXPECT_NE(o.reason.find("keeping the last valid solid"), std::string::npos) << o.reason;
  EXPECT_NEAR(o.sim_time, 0.09, 1e-9);
}

// An empty object mesh is completion's "nothing in view" (the background frames before the object
// comes, with a scene that needs no object): the fluid runs, nothing is dropped, one INFO line each
// time the object goes (a fixed scene logged an ERROR per background frame).
TEST(FluidStage, EmptyObjectMeshIsNoObjectNotAFault) {
  fiv::fluid::FluidStage stage(smallFluid());
  ASSERT_TRUE(stage.ok()) << stage.error();
  int info = 0, other = 0;
  auto count = [&](const fiv::fluid::FluidOutput& o) {
    EXPECT_FALSE(o.dropped()) << o.reason;
    for (const auto& n : o.notes) {
      if (n.level == fiv::StageNote::Level::kDebug) continue;
      const bool said = n.level == fiv::StageNote::Level::kInfo && n.text.find("no object mesh") != std::string::npos;
      (said ? info : other)++;
    }
  };
  fiv::fluid::FluidOutput o;
  for (int i = 0; i < 3; ++i) {
    fiv::fluid::FluidInput nothing = fluidInput(10.0 + 0.1 * i);
    nothing.object = fiv::Mesh();
    count(o = stage.process(nothing));
  }
  EXPECT_EQ(info, 1);
  EXPECT_NEAR(o.sim_time, 0.2, 1e-9);
  count(stage.process(fluidInput(10.3)));  // the object comes
  fiv::fluid::FluidInput gone = fluidInput(10.4);
  gone.object = fiv::Mesh();
  count(o = stage.process(gone));  // and goes: said again
  EXPECT_EQ(info, 2);
  EXPECT_EQ(other, 0);
  EXPECT_NEAR(o.sim_time, 0.4, 1e-9);
}

TEST(FluidStage, EmitterEditsAreCheckedAndKeptOverARestart) {
  fiv::fluid::FluidStageParams p = smallFluid();
  fiv::fluid::Emitter e;
  e.position = Eigen::Vector3d(0.4, 0.4, 0.6);
  p.scene.emitters.push_back(e);
  fiv::fluid::FluidStage stage(p);
  ASSERT_TRUE(stage.ok()) << stage.error();
  fiv::fluid::EmitterEdit bad;
  bad.index = 3;
  EXPECT_NE(stage.editEmitters({bad}).find("the scene has 1 emitters"), std::string::npos);
  fiv::fluid::EmitterEdit off;
  off.index = 0;
  off.position = Eigen::Vector3d(0.2, 0.2, 0.6);
  off.enabled = false;
  EXPECT_EQ(stage.editEmitters({off}), "");
  EXPECT_FALSE(stage.solver().emitterEnabled(0));
  stage.reset();
  EXPECT_FALSE(stage.solver().emitterEnabled(0));  // re-applied
  EXPECT_NEAR(stage.solver().emitters()[0].position.x(), 0.2, 1e-12);
}

}  // namespace
