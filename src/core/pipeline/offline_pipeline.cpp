#include "fluid_in_video/pipeline/offline_pipeline.h"

#include "fluid_in_video/common/tf_pose.h"
#include "fluid_in_video/fluid/world_frame.h"

#include <chrono>
#include <ctime>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

namespace fiv {
namespace pipeline {

std::string PipelineParams::validate() const {
  std::string e;
  if (!(e = segmentation.validate()).empty()) return "segmentation: " + e;
  if (!(e = stereo.validate()).empty()) return "stereo: " + e;
  if (stereo.method == "external") return "stereo: method external needs a disparity source (ROS only)";
  if (!(e = scene_flow.validate()).empty()) return "scene_flow: " + e;
  if (scene_flow.difference != "backward")
    return "scene_flow: the offline pipeline runs difference: backward (forward holds each frame back by one)";
  if (!(e = completion.validate()).empty()) return "completion: " + e;
  if (!(e = fluid.validate()).empty()) return "fluid: " + e;
  if (!(e = compositor.validate()).empty()) return "compositor: " + e;
  return std::string();
}

const std::vector<std::string>& OfflinePipeline::stageNames() {
  static const std::vector<std::string> names = {"segmentation", "stereo", "scene_flow",
                                                 "completion",   "fluid",  "compositor"};
  return names;
}

namespace {

enum Stage { kSegmentation, kStereo, kSceneFlow, kCompletion, kFluid, kCompositor, kStages };

using Clock = std::chrono::steady_clock;

// Everything one frame carries from stage to stage.
struct Job {
  PipelineFrame in;
  FrameResult result;
  bool stopped = false;  // an earlier stage dropped it
  cv::Mat1b right_mask;
  cv::Mat1f depth;
  Mesh visible, scene_flow;
  BackgroundGeometryPtr background;
  std::shared_ptr<const VoxelGrid> fluid;
  bool have_world = false;  // world_from_camera known (given, or decided by now)
  bool world_decided = false;  // the floor was looked at by this frame (no world frame given)
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::vector<StageNote> world_notes;  // the decision, on the frame it was made
};

// A bounded blocking queue of jobs; a null job ends the stream.
class JobQueue {
 public:
  explicit JobQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(std::unique_ptr<Job> job) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return q_.size() < capacity_; });
    q_.push_back(std::move(job));
    not_empty_.notify_one();
  }
  std::unique_ptr<Job> pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [&] { return !q_.empty(); });
    std::unique_ptr<Job> job = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return job;
  }

 private:
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_full_, not_empty_;
  std::deque<std::unique_ptr<Job>> q_;
};

StageRecord& record(Job* j, Stage s) { return j->result.stages[s]; }

void take(const StageReport& r, double ms, StageRecord* rec) {
  rec->ran = true;
  rec->status = r.status;
  rec->reason = r.reason;
  rec->notes = r.notes;
  rec->ms = ms;
}

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double processCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

}  // namespace

struct OfflinePipeline::Impl {
  Impl(const PipelineParams& p, const Eigen::Isometry3d& world, const PipelineOptions& o, FrameSink s)
      : params(p),
        options(o),
        sink(std::move(s)),
        world_from_camera(world),
        have_world(o.world_given),
        segmentation(p.segmentation),
        stereo(p.stereo),
        scene_flow(p.scene_flow),
        completion(p.completion),
        fluid(p.fluid),
        compositor(p.compositor) {
    error = p.validate();
    if (error.empty() && !fluid.ok()) error = "fluid: " + fluid.error();
  }

  void run(Stage s, Job* j);
  void segment(Job* j);
  void matchStereo(Job* j);
  void flowStep(Job* j);
  void complete(Job* j);
  void simulate(Job* j);
  void composite(Job* j);

  void start();
  void push(std::unique_ptr<Job> job);
  void finish();

  PipelineParams params;
  PipelineOptions options;
  FrameSink sink;
  Eigen::Isometry3d world_from_camera;
  bool have_world = true;        // stereo thread: given, or decided
  bool world_decided = false;    // stereo thread: the floor was looked at (options.world_given false)
  std::string error;
  segmentation::SegmentationStage segmentation;
  stereo::StereoStage stereo;
  flow::SceneFlowStage scene_flow;
  completion::CompletionStage completion;
  fluid::FluidStage fluid;
  render::CompositorStage compositor;
  std::shared_ptr<const VoxelGrid> last_fluid;  // fluid thread only
  std::size_t next_index = 0;
  std::vector<std::unique_ptr<JobQueue>> queues;  // queues[s]: the input of stage s
  std::vector<std::thread> threads;
  bool finished = false;
};

void OfflinePipeline::Impl::run(Stage s, Job* j) {
  const double cpu0 = processCpuMs();
  switch (s) {
    case kSegmentation: segment(j); break;
    case kStereo: matchStereo(j); break;
    case kSceneFlow: flowStep(j); break;
    case kCompletion: complete(j); break;
    case kFluid: simulate(j); break;
    case kCompositor: composite(j); break;
    default: break;
  }
  record(j, s).cpu_ms = processCpuMs() - cpu0;
}

void OfflinePipeline::Impl::segment(Job* j) {
  StageRecord& rec = record(j, kSegmentation);
  if (!error.empty() || !j->in.error.empty()) {
    rec.ran = true;
    rec.status = StageStatus::kDropped;
    rec.reason = !j->in.error.empty() ? j->in.error : error;
    j->stopped = true;
    return;
  }
  const auto t0 = Clock::now();
  segmentation::SegmentationOutput out = segmentation.process({j->in.stamp, j->in.left, j->in.right});
  take(out, msSince(t0), &rec);
  if (out.dropped()) {
    j->stopped = true;
    return;
  }
  j->result.left_mask = out.left_mask;
  j->right_mask = out.right_mask;
}

void OfflinePipeline::Impl::matchStereo(Job* j) {
  if (!j->stopped) {
    const auto t0 = Clock::now();
    stereo::StereoInput in;
    in.stamp = j->in.stamp;
    in.left = j->in.left;
    in.right = j->in.right;
    in.mask = j->result.left_mask;
    in.camera = j->in.camera;
    stereo::StereoOutput out = stereo.process(in);
    take(out, msSince(t0), &record(j, kStereo));
    if (out.dropped()) {
      j->stopped = true;
    } else {
      j->result.disparity = out.disparity;
      j->depth = out.depth;
      j->visible = std::move(out.mesh);
    }
  }
  j->background = stereo.background();
  // No world frame in the input: the background's floor gives it, once (the frames run in order here).
  if (!have_world && !world_decided && j->background) {
    world_decided = true;
    fluid::WorldFrameParams wp;
    wp.how_to_give = options.how_to_give_world;
    const fluid::WorldFrameDecision d = fluid::decideWorldFrame(nullptr, &j->background->mesh, wp);
    j->world_notes.push_back({d.error ? StageNote::Level::kError : StageNote::Level::kInfo, false, d.line});
    if (!d.error) {
      world_from_camera = tfPose(d.world_from_camera);  // as the floor nodelet's tf gives it to the nodelets
      have_world = true;
    }
  }
  j->have_world = have_world;
  j->world_decided = world_decided;
  j->world_from_camera = world_from_camera;
  j->result.have_world = have_world;
  j->result.world_from_camera = world_from_camera;
}

void OfflinePipeline::Impl::flowStep(Job* j) {
  if (j->stopped) return;
  const auto t0 = Clock::now();
  flow::SceneFlowInput in;
  in.stamp = j->in.stamp;
  in.left = j->in.left;
  in.right = j->in.right;
  in.left_mask = j->result.left_mask;
  in.right_mask = j->right_mask;
  in.depth = j->depth;
  in.mesh = j->visible;
  in.camera = j->in.camera;
  flow::SceneFlowOutput out = scene_flow.process(in);
  take(out, msSince(t0), &record(j, kSceneFlow));
  j->scene_flow = std::move(out.mesh);
}

void OfflinePipeline::Impl::complete(Job* j) {
  if (j->stopped) return;
  const auto t0 = Clock::now();
  completion::CompletionInput in;
  in.stamp = j->in.stamp;
  in.camera = j->in.camera;
  in.geometry = j->scene_flow;
  in.left_mask = j->result.left_mask;
  in.right_mask = j->right_mask;
  completion::CompletionStageOutput out = completion.process(in);
  take(out, msSince(t0), &record(j, kCompletion));
  j->result.have_object = !out.dropped() && !out.mesh.empty();
  j->result.object_mesh = std::move(out.mesh);  // empty when dropped: the fluid rejects it (as in ROS)
}

void OfflinePipeline::Impl::simulate(Job* j) {
  if (!j->have_world && !j->stopped) {  // no gravity (yet): no fluid
    StageRecord& rec = record(j, kFluid);
    rec.ran = true;
    rec.status = StageStatus::kDropped;
    rec.reason = j->world_decided ? "no world frame (see the error above): no fluid" : "no world frame yet: no fluid";
    rec.notes = j->world_notes;
  } else if (!j->stopped) {
    const auto t0 = Clock::now();
    fluid::FluidInput in;
    in.stamp = j->in.stamp;
    in.object = j->result.object_mesh;
    in.world_from_object = j->world_from_camera;
    in.background = j->background;
    in.world_from_background = j->world_from_camera;
    in.want_surface = options.fluid_surface;
    fluid::FluidOutput out = fluid.process(in);
    out.notes.insert(out.notes.begin(), j->world_notes.begin(), j->world_notes.end());
    take(out, msSince(t0), &record(j, kFluid));
    if (!out.volume.data.empty()) {
      last_fluid = std::make_shared<const VoxelGrid>(std::move(out.volume));
      j->result.fluid_volume = last_fluid;
      j->result.fluid_surface = std::move(out.surface);
    }
  } else {
    record(j, kFluid).notes = j->world_notes;  // the decision is told even on a frame dropped earlier
  }
  j->fluid = last_fluid;  // a frame the fluid did not see is rendered with the newest state
}

void OfflinePipeline::Impl::composite(Job* j) {
  StageRecord& rec = record(j, kCompositor);
  const auto t0 = Clock::now();
  if (j->in.left.empty() || j->in.left.type() != CV_8UC3) {
    const cv::Size size = j->in.camera.width > 0 ? cv::Size(j->in.camera.width, j->in.camera.height) : cv::Size(640, 480);
    j->result.composite = j->in.left.type() == CV_8UC3 && !j->in.left.empty() ? j->in.left
                                                                              : cv::Mat(cv::Mat3b(size, cv::Vec3b(0, 0, 0)));
    rec.ran = true;
    rec.status = StageStatus::kDropped;
    rec.reason = "no usable left image";
    rec.ms = msSince(t0);
    return;
  }
  render::CompositorInput in;
  in.stamp = j->in.stamp;
  in.frame = j->in.left;
  in.camera = j->in.camera;
  in.foreground_depth = j->depth;
  in.background = j->background;
  if (j->fluid) {
    render::FluidLayer layer;
    layer.name = params.fluid.fluid.kind == fluid::FluidKind::kLiquid ? "level_set" : "density";
    layer.grid = *j->fluid;
    layer.camera_from_fluid = j->world_from_camera.inverse();
    in.layers.push_back(std::move(layer));
  }
  render::CompositorOutput out = compositor.process(in);
  take(out, msSince(t0), &rec);
  j->result.composite = out.composite;
}

void OfflinePipeline::Impl::start() {
  if (!options.threads) return;
  const std::size_t cap = static_cast<std::size_t>(std::max(1, options.queue_frames));
  for (int s = 0; s < kStages; ++s) queues.push_back(std::make_unique<JobQueue>(cap));
  for (int s = 0; s < kStages; ++s)
    threads.emplace_back([this, s] {
      while (true) {
        std::unique_ptr<Job> j = queues[s]->pop();
        if (!j) {
          if (s + 1 < kStages) queues[s + 1]->push(nullptr);
          return;
        }
        run(static_cast<Stage>(s), j.get());
        if (s + 1 < kStages) {
          queues[s + 1]->push(std::move(j));
        } else {
          sink(std::move(j->result));
        }
      }
    });
}

void OfflinePipeline::Impl::push(std::unique_ptr<Job> j) {
  if (!options.threads) {
    for (int s = 0; s < kStages; ++s) run(static_cast<Stage>(s), j.get());
    sink(std::move(j->result));
    return;
  }
  queues[0]->push(std::move(j));
}

void OfflinePipeline::Impl::finish() {
  if (finished) return;
  finished = true;
  if (!options.threads) return;
  queues[0]->push(nullptr);
  for (std::thread& t : threads) t.join();
}

OfflinePipeline::OfflinePipeline(const PipelineParams& params, const Eigen::Isometry3d& world_from_camera,
                                 const PipelineOptions& options, FrameSink sink)
    : impl_(std::make_unique<Impl>(params, world_from_camera, options, std::move(sink))) {
  impl_->start();
}

OfflinePipeline::~OfflinePipeline() { finish(); }

std::string OfflinePipeline::error() const { return impl_->error; }
std::string OfflinePipeline::compositorBackend() const { return impl_->compositor.backend(); }
const std::string& OfflinePipeline::compositorError() const { return impl_->compositor.eglError(); }

void OfflinePipeline::push(PipelineFrame frame) {
  auto j = std::make_unique<Job>();
  j->in = std::move(frame);
  j->result.stamp = j->in.stamp;
  j->result.index = impl_->next_index++;
  j->result.left = j->in.left;
  j->result.camera = j->in.camera;
  for (const std::string& name : stageNames()) {
    StageRecord r;
    r.stage = name;
    j->result.stages.push_back(r);
  }
  impl_->push(std::move(j));
}

void OfflinePipeline::finish() { impl_->finish(); }

}  // namespace pipeline
}  // namespace fiv
