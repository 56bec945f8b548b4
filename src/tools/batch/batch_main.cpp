// fiv_batch: the whole pipeline on a bag, frame by frame, without a ROS master.
//
//   fiv_batch --bag bags/walker.bag --out /tmp/out [--fluid water|honey|smoke]
//             [--scene config/scene_walker_hose.yaml] [--frames N] [--config DIR]
//
// Reads the bag with rosbag::View, calls per stereo pair the same core functions, in the same
// order and with the same parameters (config/<stage>.yaml + fluid preset + scene) as the
// nodelets of launch/pipeline.launch: segmentation -> stereo -> scene_flow (backward) ->
// completion -> fluid -> compositor -> video writer. Writes OUT/composite.mp4 and OUT/stats.md
// (per-stage ms/frame). One updating progress line on stderr (frames, fps, ETA).
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/surface_shell.h"
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/scene_depth.h"
#include "fluid_in_video/segmentation/segmenter.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"
#include "fluid_in_video/video/video_file_writer.h"
#include "ros/camera_conversions.h"

#include "batch_config.h"

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

namespace enc = sensor_msgs::image_encodings;
using Clock = std::chrono::steady_clock;

struct StageTime {
  unsigned frames = 0, dropped = 0;
  double total_ms = 0, max_ms = 0;
  // As fiv_stats_summary: frames = processed, dropped counted apart, mean = total / processed.
  void add(double ms, bool ok) {
    if (ok) ++frames;
    else ++dropped;
    total_ms += ms;
    max_ms = std::max(max_ms, ms);
  }
};

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Logs a message the first few times per key, then every 10th time (a "throttle" per cause).
void logError(const std::string& key, const std::string& what) {
  static std::map<std::string, int> seen;
  const int n = ++seen[key];
  if (n <= 3 || n % 10 == 0) std::fprintf(stderr, "\nfiv_batch: %s (%d so far)\n", what.c_str(), n);
}

// rgb8 copy of an image message, rectified when the camera has distortion/rotation.
struct Rectifier {
  bool needed = false;
  cv::Mat map1, map2;
  void init(const sensor_msgs::CameraInfo& info) {
    bool distorted = false;
    for (double d : info.D) distorted |= std::abs(d) > 1e-12;
    const double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    bool rotated = false;
    for (int i = 0; i < 9; ++i) rotated |= std::abs(info.R[i] - R[i]) > 1e-9;
    needed = distorted || rotated;
    if (!needed) return;
    cv::Matx33d K(info.K.data());
    cv::Matx33d Rm(info.R.data());
    cv::Matx34d P(info.P.data());
    cv::Mat D(info.D, true);
    cv::initUndistortRectifyMap(K, D, Rm, cv::Mat(P).colRange(0, 3), cv::Size(info.width, info.height), CV_32FC1,
                                map1, map2);
  }
  cv::Mat apply(const cv::Mat& img) const {
    if (!needed) return img;
    cv::Mat out;
    cv::remap(img, out, map1, map2, cv::INTER_LINEAR);
    return out;
  }
};

cv::Mat toRgb(const sensor_msgs::ImageConstPtr& msg, std::string* error) {
  const std::string& e = msg->encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8) {
    *error = "encoding '" + e + "' (need rgb8, bgr8, rgba8 or bgra8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvCopy(msg, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& ex) {
    *error = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

struct Pair {
  ros::Time stamp;
  sensor_msgs::ImageConstPtr left, right;
};

// Scene-flow state of one frame (as in the nodelet).
struct FlowFrame {
  ros::Time stamp;
  cv::Mat left, right, left_mask, right_mask;
  fiv::flow::SceneFlowFrame sf;
  fiv::StereoCamera camera;
};

void usage() {
  std::fprintf(stderr,
               "usage: fiv_batch --bag BAG --out DIR [--fluid water|honey|smoke] [--scene SCENE.yaml]\n"
               "                 [--frames N] [--config DIR (default: the package's config/)]\n");
}

std::string progressLine(int done, int total, double seconds) {
  const double fps = seconds > 0 ? done / seconds : 0.0;
  const double eta = fps > 0 ? (total - done) / fps : 0.0;
  const int width = 30;
  const int filled = total > 0 ? width * done / total : 0;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "\r[%s%s] %d/%d frames  %.2f fps  ETA %.0f s   ", std::string(filled, '#').c_str(),
                std::string(width - filled, '.').c_str(), done, total, fps, eta);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag_path, out_dir, fluid = "water", scene, config_dir = FIV_CONFIG_DIR;
  int max_frames = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--bag") bag_path = next();
    else if (a == "--out") out_dir = next();
    else if (a == "--fluid") fluid = next();
    else if (a == "--scene") scene = next();
    else if (a == "--frames") max_frames = std::atoi(next().c_str());
    else if (a == "--config") config_dir = next();
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "fiv_batch: unknown argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (bag_path.empty() || out_dir.empty()) {
    usage();
    return 2;
  }
  if (fluid != "water" && fluid != "honey" && fluid != "smoke") {
    std::fprintf(stderr, "fiv_batch: --fluid must be water, honey or smoke\n");
    return 2;
  }
  if (scene.empty())
    scene = config_dir + (fluid == "smoke" ? "/scene_walker_smoke.yaml" : "/scene_walker_hose.yaml");
  ::mkdir(out_dir.c_str(), 0755);

  // ---- Parameters: the same YAML files the launch files load, in the same order.
  std::string err;
  fiv::batch::Params P;
  if (!fiv::batch::loadParams(config_dir, fluid, scene, &P, &err)) {
    std::fprintf(stderr, "fiv_batch: parameters: %s\n", err.c_str());
    return 2;
  }

  // ---- Bag: count pairs, read tf_static and camera_info.
  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fiv_batch: cannot open %s: %s\n", bag_path.c_str(), e.what());
    return 1;
  }
  const std::string tl = "/stereo/left/image_raw", tr = "/stereo/right/image_raw";
  const std::string til = "/stereo/left/camera_info", tir = "/stereo/right/camera_info";
  int total = static_cast<int>(rosbag::View(bag, rosbag::TopicQuery(std::vector<std::string>{tl})).size());
  if (max_frames > 0) total = std::min(total, max_frames);
  if (total == 0) {
    std::fprintf(stderr, "fiv_batch: no %s messages in %s\n", tl.c_str(), bag_path.c_str());
    return 1;
  }

  tf2::BufferCore tf_buffer;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(std::vector<std::string>{"/tf_static"}))) {
    auto tfm = m.instantiate<tf2_msgs::TFMessage>();
    if (!tfm) continue;
    for (const auto& t : tfm->transforms) tf_buffer.setTransform(t, "bag", true);
  }
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  bool have_world = false;
  try {
    world_from_camera = tf2::transformToEigen(
        tf_buffer.lookupTransform(P.fluid_opt.world_frame, "stereo_left_optical", ros::Time(0)));
    have_world = true;
  } catch (const tf2::TransformException& e) {
    std::fprintf(stderr, "fiv_batch: no /tf_static %s <- stereo_left_optical (%s): the fluid runs in the camera frame\n",
                 P.fluid_opt.world_frame.c_str(), e.what());
  }
  const Eigen::Isometry3d camera_from_world = world_from_camera.inverse();

  // ---- Stages.
  auto seg_l = fiv::segmentation::makeSegmenter(P.seg.backend, P.seg.bc, P.seg.mog2);
  auto seg_r = fiv::segmentation::makeSegmenter(P.seg.backend, P.seg.bc, P.seg.mog2);
  fiv::completion::ShapePredictor predictor;
  predictor.setParams(P.completion);
  auto solver = std::make_unique<fiv::fluid::FluidSolver>(P.fluid);
  if (!solver->ok()) {
    std::fprintf(stderr, "fiv_batch: invalid fluid parameters: %s\n", solver->error().c_str());
    return 2;
  }
  for (const auto& v : P.volumes)
    if (!(err = solver->addVolume(v)).empty()) return std::fprintf(stderr, "fiv_batch: volume: %s\n", err.c_str()), 2;
  for (const auto& e : P.emitters)
    if (!(err = solver->addEmitter(e)).empty()) return std::fprintf(stderr, "fiv_batch: emitter: %s\n", err.c_str()), 2;
  for (const auto& d : P.drains)
    if (!(err = solver->addDrain(d)).empty()) return std::fprintf(stderr, "fiv_batch: drain: %s\n", err.c_str()), 2;
  std::string gl_err;
  auto compositor = fiv::render::Compositor::create(&gl_err, fiv::render::EglPlatform::kAuto);
  if (!compositor)
    std::fprintf(stderr, "fiv_batch: cannot render (%s): frames pass through unchanged (counted as dropped)\n",
                 gl_err.c_str());
  else
    std::fprintf(stderr, "fiv_batch: compositor %s\n", compositor->backend().summary().c_str());
  fiv::video::VideoWriterParams vp;
  vp.path = out_dir + "/composite.mp4";
  fiv::video::VideoFileWriter writer(vp);

  std::map<std::string, StageTime> stats;
  const int bg_frames = P.seg_background_frames;
  int seg_seen = 0, stereo_seen = 0;
  cv::Mat3f acc_l, acc_r;
  cv::Mat1f lower, background_disp;
  cv::Mat background_depth;
  std::unique_ptr<FlowFrame> prev_flow;
  bool fluid_started = false;
  ros::Time fluid_start, last_completion_stamp;
  bool have_completion_stamp = false;
  fiv::StereoCamera cam;
  bool have_cam = false;
  Rectifier rect_l, rect_r;
  sensor_msgs::CameraInfoConstPtr info_l, info_r;
  const float nan = std::numeric_limits<float>::quiet_NaN();

  std::map<ros::Time, Pair> pending;
  int done = 0;
  const auto t_start = Clock::now();
  std::fprintf(stderr, "%s", progressLine(0, total, 0).c_str());

  auto process = [&](const Pair& p) {
    const ros::Time stamp = p.stamp;
    std::string why;
    cv::Mat l = toRgb(p.left, &why), r;
    if (!l.empty()) r = toRgb(p.right, &why);
    const bool images_ok = !l.empty() && !r.empty() && l.size() == r.size() && have_cam && l.cols == cam.width &&
                           l.rows == cam.height;
    if (!images_ok) {
      if (why.empty()) why = !have_cam ? "no usable camera_info pair" : "image sizes differ (left/right/camera_info)";
      logError("input", "pair at " + std::to_string(stamp.toSec()) + " dropped: " + why);
      for (const char* s : {"segmentation", "stereo", "scene_flow", "completion", "fluid"}) stats[s].add(0, false);
    }
    cv::Mat1b mask_l, mask_r;
    cv::Mat1f disparity;
    fiv::Mesh visible;
    if (images_ok) {
      l = rect_l.apply(l);
      r = rect_r.apply(r);
      // Segmentation (segmentation_nodelet.cpp).
      auto t0 = Clock::now();
      bool ok = true;
      if (seg_seen < bg_frames) {
        if (!seg_l->addBackgroundFrame(l, &why) || !seg_r->addBackgroundFrame(r, &why)) {
          logError("seg_bg", "segmentation: background frame refused: " + why);
          ok = false;
        } else if (++seg_seen == bg_frames && (!seg_l->finishBackground(&why) || !seg_r->finishBackground(&why))) {
          logError("seg_bg", "segmentation: background model failed: " + why + "; collecting again");
          seg_seen = 0;
          seg_l = fiv::segmentation::makeSegmenter(P.seg.backend, P.seg.bc, P.seg.mog2);
          seg_r = fiv::segmentation::makeSegmenter(P.seg.backend, P.seg.bc, P.seg.mog2);
        }
        mask_l = cv::Mat1b(l.size(), uchar(0));
        mask_r = cv::Mat1b(l.size(), uchar(0));
      } else {
        const auto rl = seg_l->segment(l), rr = seg_r->segment(r);
        if (!rl.ok || !rr.ok) {
          logError("seg", "segmentation: " + (!rl.ok ? rl.error : rr.error));
          ok = false;
        } else {
          mask_l = rl.mask;
          mask_r = rr.mask;
        }
      }
      stats["segmentation"].add(msSince(t0), ok);
      if (mask_l.empty()) {  // the pipeline's later stages would not see this pair either
        for (const char* s : {"stereo", "scene_flow", "completion", "fluid"}) stats[s].add(0, false);
      } else {
        // Stereo (stereo_nodelet.cpp, graph cut).
        t0 = Clock::now();
        ok = true;
        if (stereo_seen < P.stereo_background_frames) {
          if (stereo_seen == 0) {
            acc_l = cv::Mat3f(l.size(), cv::Vec3f(0, 0, 0));
            acc_r = cv::Mat3f(l.size(), cv::Vec3f(0, 0, 0));
          }
          cv::Mat3f fl, fr;
          l.convertTo(fl, CV_32FC3);
          r.convertTo(fr, CV_32FC3);
          acc_l += fl;
          acc_r += fr;
          if (++stereo_seen == P.stereo_background_frames) {
            cv::Mat ml, mr;
            acc_l.convertTo(ml, CV_8UC3, 1.0 / stereo_seen);
            acc_r.convertTo(mr, CV_8UC3, 1.0 / stereo_seen);
            const auto bg = fiv::stereo::computeDisparity(ml, mr, cv::Mat(), P.gc);
            if (!bg.ok) {
              logError("stereo_bg", "stereo: background stereo failed: " + bg.error + "; collecting again");
              stereo_seen = 0;
            } else {
              background_disp = bg.disparity;
              lower = background_disp - static_cast<float>(P.background_margin);
              // Fluid static solid (fluid_nodelet.cpp onBackground) from /fiv/background/mesh.
              fiv::Mesh bgm = fiv::stereo::disparityToMesh(background_disp, cam, P.tri);
              if (!bgm.empty() && !fiv::analyzeTopology(bgm).closed())
                bgm = fiv::fluid::extrudeAwayFromCamera(bgm, P.fluid_opt.background_thickness);
              fiv::transformMesh(world_from_camera.rotation().cast<float>(),
                                 world_from_camera.translation().cast<float>(), &bgm);
              const std::string e = solver->setStaticSolid(bgm);
              if (!e.empty()) logError("fluid_bg", "fluid: background mesh ignored: " + e);
              // Compositor background depth (onBackgroundDisparity).
              background_depth = fiv::render::disparityToDepth(
                  background_disp, cam.fx, cam.baseline, 0.0,
                  std::max<double>(P.gc.min_disparity, P.comp_background_min_disparity));
            }
          }
          disparity = cv::Mat1f(l.size(), nan);
        } else {
          const auto res = fiv::stereo::computeDisparity(l, r, mask_l, P.gc, lower);
          if (!res.ok) {
            logError("stereo", "stereo: " + res.error);
            ok = false;
          } else {
            disparity = res.disparity;
          }
        }
        cv::Mat1f depth;
        if (!disparity.empty()) {
          depth = fiv::stereo::disparityToDepth(disparity, cam, P.tri);
          visible = fiv::stereo::disparityToMesh(disparity, cam, P.tri);
        }
        stats["stereo"].add(msSince(t0), ok);

        if (disparity.empty()) {
          for (const char* s : {"scene_flow", "completion", "fluid"}) stats[s].add(0, false);
        } else {
          // Scene flow (scene_flow_nodelet.cpp, backward difference).
          t0 = Clock::now();
          auto f = std::make_unique<FlowFrame>();
          f->stamp = stamp;
          f->left = l;
          f->right = r;
          f->left_mask = mask_l;
          f->right_mask = mask_r;
          f->sf.depth = depth;
          f->sf.left_mask = mask_l;
          f->sf.right_mask = mask_r;
          f->camera = cam;
          fiv::flow::prepareSceneFlowFrame(cam, &f->sf);
          if (prev_flow && (!(stamp > prev_flow->stamp) || (stamp - prev_flow->stamp).toSec() > P.flow_max_frame_gap))
            prev_flow.reset();
          fiv::Mesh sf_mesh = visible;
          bool measured = false;
          if (prev_flow && prev_flow->camera.width == cam.width && prev_flow->camera.height == cam.height) {
            try {
              const auto fl = fiv::flow::computeFlow(f->left, prev_flow->left, f->left_mask, prev_flow->left_mask, P.flow);
              const auto fr =
                  fiv::flow::computeFlow(f->right, prev_flow->right, f->right_mask, prev_flow->right_mask, P.flow);
              const double dt = (prev_flow->stamp - stamp).toSec();
              fiv::flow::computePartialSceneFlow(cam, f->sf, prev_flow->sf, {fl.flow, fl.confidence},
                                                 {fr.flow, fr.confidence}, dt, P.scene, &sf_mesh);
              measured = true;
            } catch (const std::exception& e) {
              logError("flow", std::string("scene_flow: ") + e.what());
              sf_mesh = visible;
            }
          }
          if (!measured) {
            sf_mesh.velocities.assign(sf_mesh.positions.size(), Eigen::Vector3f::Zero());
            sf_mesh.visible.assign(sf_mesh.positions.size(), 0);
          }
          prev_flow = std::move(f);
          stats["scene_flow"].add(msSince(t0), true);

          // Completion (completion_nodelet.cpp, input scene_flow).
          t0 = Clock::now();
          fiv::completion::CompletionFrame cf;
          cf.camera = cam;
          if (!sf_mesh.hasNormals()) fiv::computeVertexNormals(&sf_mesh);
          cf.stereo.points = sf_mesh.positions;
          cf.stereo.normals = sf_mesh.normals;
          if (sf_mesh.hasVelocities()) cf.scene_flow = sf_mesh;
          cf.left_mask = mask_l.clone();
          cf.right_mask = mask_r.clone();
          if (have_completion_stamp &&
              (stamp < last_completion_stamp || (stamp - last_completion_stamp).toSec() > P.completion_max_frame_gap))
            predictor.reset();
          cf.stamp = stamp.toSec();
          const fiv::completion::CompletionOutput out = predictor.process(cf);
          fiv::Mesh object;
          ok = out.error.empty();
          if (ok) {
            object = out.mesh;
            have_completion_stamp = true;
            last_completion_stamp = stamp;
          }
          stats["completion"].add(msSince(t0), ok);

          // Fluid (fluid_nodelet.cpp onObject).
          t0 = Clock::now();
          if (!fluid_started) {
            fluid_start = stamp;
            fluid_started = true;
          }
          const double t = (stamp - fluid_start).toSec();
          fiv::transformMesh(world_from_camera.rotation().cast<float>(), world_from_camera.translation().cast<float>(),
                             &object);
          const std::string e = solver->addMovingSolidKeyframe(object, t);
          if (!e.empty()) logError("fluid_mesh", "fluid: object mesh rejected, keeping the last valid solid: " + e);
          solver->advanceTo(t);
          stats["fluid"].add(msSince(t0), e.empty());
        }
      }
    }

    // Compositor (compositor_nodelet.cpp process/renderFluid): every frame comes out.
    auto t0 = Clock::now();
    cv::Mat frame = !l.empty() ? l : cv::Mat();
    if (frame.empty()) {
      try {
        frame = cv_bridge::toCvCopy(p.left, enc::RGB8)->image;
      } catch (const std::exception&) {
        frame = cv::Mat3b(have_cam ? cam.height : 480, have_cam ? cam.width : 640, cv::Vec3b(0, 0, 0));
      }
    }
    cv::Mat composite;
    std::string cwhy;
    if (!compositor) {
      cwhy = "no EGL display";
    } else if (fluid_started && have_cam) {
      const fiv::VoxelGrid grid =
          P.fluid.kind == fiv::fluid::FluidKind::kLiquid ? solver->liquidLevelSet() : solver->smokeDensity();
      if (!grid.data.empty()) {
        fiv::render::FluidVolume vol;
        vol.grid = &grid;
        if (have_world) {
          vol.rotation = camera_from_world.rotation().cast<float>();
          vol.translation = camera_from_world.translation().cast<float>();
        }
        cv::Mat1f scene_depth;
        const cv::Mat fg = disparity.empty() ? cv::Mat() : cv::Mat(fiv::stereo::disparityToDepth(disparity, cam, P.tri));
        if (!fiv::render::combineSceneDepth(background_depth, fg, &scene_depth, &cwhy)) cwhy = "scene depth: " + cwhy;
        else if (!compositor->render(frame, scene_depth, cam, vol, P.render, &composite, &cwhy)) composite.release();
      }
    }
    if (composite.empty()) composite = frame;
    if (!cwhy.empty()) logError("compositor", "compositor: frame published without fluid: " + cwhy);
    stats["compositor"].add(msSince(t0), cwhy.empty());

    t0 = Clock::now();
    std::string werr;
    const bool wok = writer.write(composite, &werr);
    if (!wok) logError("video", "video_writer: " + werr);
    stats["video_writer"].add(msSince(t0), wok);
    ++done;
    std::fprintf(stderr, "%s", progressLine(done, total, msSince(t_start) / 1e3).c_str());
  };

  for (const rosbag::MessageInstance& m :
       rosbag::View(bag, rosbag::TopicQuery(std::vector<std::string>{tl, tr, til, tir}))) {
    if (done >= total) break;
    const std::string& topic = m.getTopic();
    if (topic == til || topic == tir) {
      auto info = m.instantiate<sensor_msgs::CameraInfo>();
      if (!info) continue;
      const bool changed = topic == til ? (!info_l || info_l->K != info->K || info_l->D != info->D)
                                        : (!info_r || info_r->P != info->P || info_r->D != info->D);
      (topic == til ? info_l : info_r) = info;
      if (changed && info_l && info_r) {
        std::string why;
        have_cam = fiv::cameraInfoToStereoCamera(*info_l, *info_r, &cam, &why);
        if (!have_cam) logError("camera", "unusable camera_info: " + why);
        rect_l.init(*info_l);
        rect_r.init(*info_r);
      }
      continue;
    }
    auto img = m.instantiate<sensor_msgs::Image>();
    if (!img) continue;
    Pair& p = pending[img->header.stamp];
    p.stamp = img->header.stamp;
    (topic == tl ? p.left : p.right) = img;
    // Pairs complete in stamp order; one whose partner never comes is dropped when a later
    // pair completes (the ROS pipeline's exact-time synchroniser does the same).
    while (!pending.empty()) {
      auto it = pending.begin();
      if (it->second.left && it->second.right) {
        // Wait for the first camera_info pair, but not forever (the pair is then dropped, with
        // the reason, and still written to the video).
        if (have_cam || (info_l && info_r) || pending.size() > 30) {
          process(it->second);
          pending.erase(it);
          if (done >= total) break;
          continue;
        }
      }
      bool later_complete = false;
      for (auto j = std::next(it); j != pending.end(); ++j) later_complete |= j->second.left && j->second.right;
      if (!later_complete && !(it->second.left && it->second.right)) break;
      if (it->second.left && it->second.right) break;  // waiting for camera_info
      logError("unpaired", "image at " + std::to_string(it->first.toSec()) + " has no partner with the same stamp");
      pending.erase(it);
    }
  }
  // End of the bag: pairs still waiting (no camera_info ever) are processed (and dropped with
  // the reason); images without a partner are reported.
  for (auto& kv : pending) {
    if (done >= total) break;
    if (kv.second.left && kv.second.right) process(kv.second);
    else logError("unpaired", "image at " + std::to_string(kv.first.toSec()) + " has no partner with the same stamp");
  }
  const double wall_s = msSince(t_start) / 1e3;
  std::fprintf(stderr, "\n");
  std::string werr;
  if (!writer.close(&werr)) std::fprintf(stderr, "fiv_batch: video not closed cleanly: %s\n", werr.c_str());

  std::ofstream md(out_dir + "/stats.md");
  md << "| stage | frames | dropped | mean ms/frame | max ms/frame |\n|---|---|---|---|---|\n";
  for (const auto& kv : stats) {
    char line[256];
    std::snprintf(line, sizeof(line), "| %s | %u | %u | %.1f | %.1f |\n", kv.first.c_str(), kv.second.frames,
                  kv.second.dropped, kv.second.frames ? kv.second.total_ms / kv.second.frames : 0.0, kv.second.max_ms);
    md << line;
  }
  char tail[256];
  std::snprintf(tail, sizeof(tail), "\nfiv_batch: %d frames in %.2f s (%.2f fps), fluid %s (pressure %s), scene %s\n", done,
                wall_s, done / std::max(wall_s, 1e-9), fluid.c_str(),
                P.fluid.pressure_solver == fiv::fluid::PressureSolver::kMultigrid ? "mgpcg" : "icpcg", scene.c_str());
  md << tail;
  md.close();
  std::fprintf(stderr, "%s", tail + 1);
  std::fprintf(stderr, "fiv_batch: wrote %s/composite.mp4 (%d frames) and %s/stats.md\n", out_dir.c_str(),
               writer.frames(), out_dir.c_str());
  return done > 0 && writer.frames() == done ? 0 : 1;
}
