// The offline pipeline (pipeline/offline_pipeline.h): every frame out, in order, through every
// stage; the threaded run gives the same results as the one-thread run.
#include "fluid_in_video/pipeline/offline_pipeline.h"
#include "fluid_in_video/pipeline/pipeline_config.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>

#include <cstring>

namespace {

using fiv::pipeline::FrameResult;

fiv::pipeline::PipelineParams smallParams() {
  fiv::pipeline::PipelineParams p;
  p.stereo.gc.max_disparity = 30;
  p.completion.core.poisson.resolution = 40;
  fiv::fluid::FluidParams& f = p.fluid.fluid;
  // A coarse pool under the walker (synthetic camera: 1.42 m above the floor, looking along +y).
  f.domain_min = Eigen::Vector3d(-1.2, 1.4, 0.0);
  f.domain_max = Eigen::Vector3d(1.2, 2.6, 0.8);
  f.voxel_size = 0.1;
  fiv::fluid::InitialVolume pool;
  pool.shape.min_corner = Eigen::Vector3d(-1.2, 1.4, 0.0);
  pool.shape.max_corner = Eigen::Vector3d(1.2, 2.6, 0.2);
  p.fluid.scene.volumes.push_back(pool);
  return p;
}

std::vector<FrameResult> run(bool threads, const fiv::synthetic::SceneRenderer& scene) {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  scene.cameraToWorld(&R, &t);
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.linear() = R;
  world.translation() = t;
  fiv::pipeline::PipelineOptions options;
  options.threads = threads;
  std::vector<FrameResult> out;
  fiv::pipeline::OfflinePipeline pipe(smallParams(), world, options, [&](FrameResult&& r) { out.push_back(std::move(r)); });
  EXPECT_EQ(pipe.error(), "");
  for (int i = 0; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    fiv::pipeline::PipelineFrame frame;
    frame.stamp = 100.0 + f.time;
    frame.left = f.left_rgb;
    frame.right = f.right_rgb;
    frame.camera = scene.camera();
    if (i == 7) frame.error = "test: unusable pair";  // every stage drops it, the video still gets it
    pipe.push(std::move(frame));
  }
  pipe.finish();
  return out;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(OfflinePipeline, ThreadedRunEqualsTheOneThreadRun) {
  fiv::synthetic::SceneParams sp;
  sp.width = 160;
  sp.height = 120;
  sp.fx = 150.0;
  sp.frames = 5;
  const fiv::synthetic::SceneRenderer scene(sp);
  const std::vector<FrameResult> serial = run(false, scene), threaded = run(true, scene);
  ASSERT_EQ(serial.size(), std::size_t(scene.numFrames()));
  ASSERT_EQ(threaded.size(), serial.size());
  int objects = 0;
  for (std::size_t i = 0; i < serial.size(); ++i) {
    const FrameResult& a = serial[i];
    const FrameResult& b = threaded[i];
    EXPECT_EQ(a.index, i);
    EXPECT_EQ(b.index, i);  // in order, none dropped
    EXPECT_DOUBLE_EQ(a.stamp, b.stamp);
    ASSERT_EQ(a.stages.size(), 6u);
    for (std::size_t s = 0; s < a.stages.size(); ++s) {
      EXPECT_EQ(a.stages[s].status, b.stages[s].status) << a.stages[s].stage << " frame " << i;
      EXPECT_EQ(a.stages[s].ran, b.stages[s].ran) << a.stages[s].stage << " frame " << i;
    }
    EXPECT_TRUE(sameMat(a.composite, b.composite)) << "composite of frame " << i;
    EXPECT_TRUE(sameMat(a.disparity, b.disparity)) << "disparity of frame " << i;
    EXPECT_EQ(a.have_object, b.have_object);
    EXPECT_EQ(a.object_mesh.positions, b.object_mesh.positions) << "object mesh of frame " << i;
    objects += a.have_object;
    EXPECT_FALSE(a.composite.empty());
  }
  // Background pairs: no object; foreground pairs: a closed object mesh, except the unusable one.
  EXPECT_EQ(serial[0].stages[0].status, fiv::StageStatus::kBackground);
  EXPECT_EQ(serial[7].stages[0].status, fiv::StageStatus::kDropped);
  EXPECT_FALSE(serial[7].stages[1].ran);
  EXPECT_EQ(objects, 4);
  EXPECT_TRUE(fiv::analyzeTopology(serial[9].object_mesh).closed());
  // The fluid is rendered: the last composite differs from the input frame.
  const cv::Mat input = scene.render(9).left_rgb;
  cv::Mat diff;
  cv::absdiff(serial[9].composite, input, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 30), 100);
}

// fiv_batch on a bag without fiv_world: the world frame is estimated from the background's floor
// (one note, on the fluid record of the frame the background was there), the scene is placed in
// the footage (a pool on that floor, as the default scene), and the fluid reaches the video.
TEST(OfflinePipeline, NoWorldFrameIsEstimatedFromTheFloor) {
  fiv::synthetic::SceneParams sp;
  sp.width = 160;
  sp.height = 120;
  sp.fx = 150.0;
  sp.frames = 4;
  const fiv::synthetic::SceneRenderer scene(sp);
  fiv::pipeline::PipelineParams p = smallParams();
  p.fluid.scene = fiv::fluid::FluidScene();
  p.fluid.anchored.domain.fit = true;
  p.fluid.anchored.domain.max_cells = 20000;
  p.fluid.anchored.pool.enabled = true;
  p.fluid.anchored.pool.depth = 0.15;
  p.fluid.anchors.min_object_frames = 2;
  fiv::pipeline::PipelineOptions options;
  options.threads = false;
  options.world_given = false;
  std::vector<FrameResult> out;
  fiv::pipeline::OfflinePipeline pipe(p, Eigen::Isometry3d::Identity(), options,
                                      [&](FrameResult&& r) { out.push_back(std::move(r)); });
  ASSERT_EQ(pipe.error(), "");
  for (int i = 0; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    fiv::pipeline::PipelineFrame frame;
    frame.stamp = 100.0 + f.time;
    frame.left = f.left_rgb;
    frame.right = f.right_rgb;
    frame.camera = scene.camera();
    pipe.push(std::move(frame));
  }
  pipe.finish();
  ASSERT_EQ(out.size(), std::size_t(scene.numFrames()));
  int estimated = 0, fluid_frames = 0;
  double height = -1.0;
  for (const FrameResult& r : out) {
    const fiv::pipeline::StageRecord& fl = r.stages[4];
    ASSERT_EQ(fl.stage, "fluid");
    for (const fiv::StageNote& n : fl.notes) {
      const std::size_t at = n.text.find("estimated from the background's floor plane");
      if (at == std::string::npos) continue;
      ++estimated;
      EXPECT_EQ(n.level, fiv::StageNote::Level::kInfo);
      const std::size_t c = n.text.find("camera ");
      ASSERT_NE(c, std::string::npos) << n.text;
      height = std::stod(n.text.substr(c + 7));
    }
    if (estimated == 0 && fl.ran) EXPECT_NE(fl.reason.find("no world frame yet"), std::string::npos) << fl.reason;
    fluid_frames += fl.ran && fl.status == fiv::StageStatus::kOk;
    EXPECT_FALSE(r.composite.empty());
  }
  EXPECT_EQ(estimated, 1);             // one line, once
  EXPECT_NEAR(height, 1.42, 0.1);      // the synthetic camera's height above its floor
  EXPECT_GE(fluid_frames, 2);
  // The pool is rendered: the last composite differs from the input frame.
  const cv::Mat input = scene.render(scene.numFrames() - 1).left_rgb;
  cv::Mat diff;
  cv::absdiff(out.back().composite, input, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 30), 100);
}

TEST(OfflinePipeline, RefusesWhatItCannotRun) {
  fiv::pipeline::PipelineParams p = smallParams();
  p.scene_flow.difference = "forward";
  EXPECT_NE(p.validate().find("backward"), std::string::npos);
  p = smallParams();
  p.stereo.method = "external";
  EXPECT_NE(p.validate().find("external"), std::string::npos);
}

TEST(PipelineConfig, ReadsEveryConfigFile) {
  fiv::pipeline::PipelineConfig c;
  c.config_dir = FIV_SOURCE_DIR "/config";
  c.stereo = "sgbm";
  c.fluid = "honey";
  fiv::pipeline::PipelineParams p;
  ASSERT_EQ(fiv::pipeline::loadPipelineParams(c, &p), "");
  EXPECT_EQ(p.stereo.method, "sgbm");
  EXPECT_EQ(p.stereo.sgbm.disparity_range, 64);          // config/sgbm.yaml
  EXPECT_DOUBLE_EQ(p.fluid.fluid.viscosity, 0.05);        // config/honey.yaml over fluid.yaml
  EXPECT_FLOAT_EQ(p.compositor.render.absorption.z(), 9.f);  // config/compositor_honey.yaml: amber
  // config/scene_default.yaml: placed in the footage (the pour onto the object), no world scene.
  EXPECT_TRUE(p.fluid.anchored.anchored());
  EXPECT_FALSE(p.fluid.anchored.emitters.empty());
  EXPECT_TRUE(p.fluid.scene.emitters.empty());
  EXPECT_TRUE(p.completion.core.viewing_lines.crease_prior);
  EXPECT_DOUBLE_EQ(p.completion.core.viewing_lines.crease_probe_fraction, 0.2);
  c.segmentation = "watershed";
  EXPECT_NE(fiv::pipeline::loadPipelineParams(c, &p).find("segmentation: backend"), std::string::npos);
}

}  // namespace
