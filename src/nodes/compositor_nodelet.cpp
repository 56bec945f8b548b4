// fluid_in_video/Compositor (fiv::CompositorNodelet): carries messages to and from the
// compositor stage (paper §6; fluid_in_video/render/compositor_stage.h: the fluid rendered into
// the left frame through EGL, the scene depth from the background geometry and this frame's depth).
//
// Topics relative to the node's namespace (pipeline.launch ns, default fiv; the camera remapped).
// Subscribes: stereo/left/image_rect_color (rgb8 / bgr8 / mono8 / ...), stereo/left/camera_info,
//   depth (32FC1, this frame's foreground), background/disparity (DisparityImage, latched)
//   or background/depth (32FC1, latched), fluid/volume (VoxelGrid: level_set = liquid,
//   density = smoke; both may share a stamp: liquid first, smoke over it), fluid/surface
//   (Mesh: the liquid when it is newer than the level_set volume), stats (the drops of
//   ~chain_stages), tf: the fluid's frame -> the camera frame.
// Publishes composite/image (rgb8, the input image's header) for every input frame: the frame
//   itself when there is no fluid (yet), no EGL display or a bad input (logged, counted as dropped
//   on stats); stats ("compositor"), /diagnostics.
// Synchronisation (fluid_in_video/render/frame_sync.h): a frame waits for the volume and the
// depth with its own stamp, at most ~sync_timeout wall seconds; ~chain_stages' drops stop it.
// Parameters: config/compositor.yaml; live: config/Compositor.cfg.
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fiv_ros/stereo_messages.h"
#include "fiv_ros/tf_lookup.h"
#include "fluid_in_video/render/compositor_stage.h"
#include "fluid_in_video/render/frame_sync.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/CompositorConfig.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/StageStats.h>
#include <fluid_in_video/VoxelGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/transform_listener.h>

#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

namespace fiv {

class CompositorNodelet : public nodelet::Nodelet {
  using Params = render::CompositorStageParams;
  using ImagePtr = sensor_msgs::ImageConstPtr;
  using Grids = std::map<std::string, fluid_in_video::VoxelGridConstPtr>;  // quantity -> grid of one stamp
  static render::StampNs ns(const ros::Time& t) { return static_cast<render::StampNs>(t.toNSec()); }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    Params params;
    const std::string err = loadStageParams(RosParamSource(pnh), &params, &options_);
    if (!err.empty()) {
      NODELET_FATAL("compositor: invalid parameter: %s; not starting", err.c_str());
      return;
    }
    stage_ = std::make_unique<render::CompositorStage>(params);
    if (stage_->backend().empty())
      NODELET_ERROR("compositor: cannot render (%s). Every frame is passed through unchanged to composite/image "
                    "and counted as dropped.", stage_->eglError().c_str());
    else
      NODELET_INFO("compositor: %s", stage_->backend().c_str());
    std::istringstream chain(options_.chain_stages);
    std::set<std::string> stages{std::istream_iterator<std::string>(chain), std::istream_iterator<std::string>()};
    drops_ = render::UpstreamDrops(stages);
    frames_ = std::make_unique<render::FrameQueue<ImagePtr>>(options_.queue_size, options_.sync_timeout);
    front_.init(nh, pnh, getName(), "compositor");
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_, nh);
    live_.start(pnh, params, &mutex_, stage_.get(), &front_);
    pub_ = nh.advertise<sensor_msgs::Image>("composite/image", 10);
    const uint32_t q = static_cast<uint32_t>(options_.queue_size);
    using Self = CompositorNodelet;
    subs_ = {nh.subscribe("stereo/left/image_rect_color", q, &Self::onImage, this),
             nh.subscribe("stereo/left/camera_info", 2, &Self::onInfo, this),
             nh.subscribe("depth", q, &Self::onDepth, this),
             nh.subscribe("background/disparity", 1, &Self::onBackgroundDisparity, this),
             nh.subscribe("background/depth", 1, &Self::onBackgroundDepth, this),
             nh.subscribe("fluid/volume", q, &Self::onVolume, this),
             nh.subscribe("fluid/surface", q, &Self::onSurface, this),
             nh.subscribe("stats", 100, &Self::onStats, this)};
    timer_ = nh.createWallTimer(ros::WallDuration(0.05), [this](const ros::WallTimerEvent&) { flush(); });
  }

  void onInfo(const sensor_msgs::CameraInfoConstPtr& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!cameraInfoToLeftCamera(*info, &camera_)) front_.error("stereo/left/camera_info is uncalibrated (P and K zero)", true);
    camera_frame_ = info->header.frame_id.empty() ? options_.camera_frame : info->header.frame_id;
  }

  void onStats(const fluid_in_video::StageStats::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (drops_.observe(m->stage, ns(m->header.stamp), m->frames_dropped, m->processing_ms)) flushLocked();
  }

  void onImage(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    frames_->push(msg, ns(msg->header.stamp), ros::WallTime::now().toSec(), [this](const ImagePtr& m, bool) { process(m); });
    flushLocked();
  }

  void onDepth(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string why;
    const cv::Mat d = imageToFloat(msg, &why);
    if (d.empty()) return front_.error("depth ignored: " + why, true);
    depths_.add(ns(msg->header.stamp), d.clone());
    flushLocked();
  }

  void onBackgroundDisparity(const stereo_msgs::DisparityImageConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto g = std::make_shared<BackgroundGeometry>();
    std::string why;
    if (!msgToBackgroundDisparity(*msg, g.get(), &why)) return front_.error("background/disparity unusable (" + why + ")");
    background_ = g;
    front_.info("background depth from background/disparity");
  }

  void onBackgroundDepth(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string why;
    const cv::Mat d = imageToFloat(msg, &why);
    if (d.empty()) return front_.error("background/depth unusable: " + why);
    auto g = std::make_shared<BackgroundGeometry>();
    g->depth = d.clone();
    background_ = g;
    front_.info("background depth from background/depth");
  }

  void onVolume(const fluid_in_video::VoxelGridConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->quantity != "level_set" && msg->quantity != "density")
      return front_.warn("fluid/volume with quantity '" + msg->quantity + "' ignored (level_set, density)", true);
    const Grids* known = volumes_.at(ns(msg->header.stamp));  // both quantities may share a stamp
    Grids grids = known ? *known : Grids();
    grids[msg->quantity] = msg;
    volumes_.add(ns(msg->header.stamp), grids);
    flushLocked();
  }

  void onSurface(const fluid_in_video::MeshConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    surfaces_.add(ns(msg->header.stamp), msg);
    flushLocked();
  }

  void flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    flushLocked();
  }

  // Renders the waiting frames, oldest first, as soon as their inputs are there.
  void flushLocked() {
    const auto ready = [this](render::StampNs s) {
      return drops_.dropped(s) || ((!options_.wait_for_fluid || (volumes_.settled(s) && surfaces_.settled(s))) &&
                                   (!options_.wait_for_depth || depths_.settled(s)));
    };
    frames_->flush(ros::WallTime::now().toSec(), ready, [this](const ImagePtr& msg, bool timed_out) {
      if (timed_out && volumes_.active() && !volumes_.at(ns(msg->header.stamp)))
        front_.warn(formatNote("no fluid/volume stamped %.3f within %.1f s; using an older one",
                               msg->header.stamp.toSec(), options_.sync_timeout), true);
      process(msg);
    });
  }

  void process(const ImagePtr& msg) {
    front_.begin();
    const ros::Time stamp = msg->header.stamp;
    render::CompositorInput in;
    try {
      in.frame = cv_bridge::toCvShare(msg, sensor_msgs::image_encodings::RGB8)->image;
    } catch (const std::exception& e) {
      return front_.drop(stamp, "image with encoding " + msg->encoding + " cannot be converted to rgb8 (" + e.what() + ")");
    }
    in.stamp = stamp.toSec();
    in.camera = camera_;
    in.background = background_;
    if (const cv::Mat* fg = depths_.at(ns(stamp))) in.foreground_depth = *fg;  // this very frame's foreground only
    const std::string problems = layers(ns(stamp), &in.layers);
    render::CompositorOutput out = stage_->process(in);
    if (!problems.empty()) out.drop(out.dropped() ? out.reason + "; " + problems : "published without fluid: " + problems);
    pub_.publish(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::RGB8, out.composite).toImageMsg());
    front_.report(out, stamp);
    // Inputs older than this frame are no longer needed (the newest fluid at or before it stays).
    depths_.eraseBefore(ns(stamp), false);
    volumes_.eraseBefore(ns(stamp), true);
    surfaces_.eraseBefore(ns(stamp), true);
  }

  // The fluid layers of this frame: the newest volume at or before it (the liquid from the surface
  // mesh when that is newer), then the smoke; empty ones (no fluid yet) left out. Empty, or what
  // could not be used.
  std::string layers(render::StampNs stamp, std::vector<render::FluidLayer>* out) {
    const Grids* grids = volumes_.atOrBefore(stamp);
    const fluid_in_video::MeshConstPtr* surface = surfaces_.atOrBefore(stamp);
    std::string problems;
    for (const char* quantity : {"level_set", "density"}) {
      render::FluidLayer layer;
      layer.name = quantity;
      std::string why;
      std_msgs::Header at;
      const auto it = grids ? grids->find(quantity) : Grids::const_iterator();
      const bool liquid = layer.name == "level_set";
      if (grids && it != grids->end() && !(liquid && surface && (*surface)->header.stamp > it->second->header.stamp)) {
        if (!msgToVoxelGrid(*it->second, &layer.grid, &why)) why = "bad fluid/volume: " + why;
        at = it->second->header;
      } else if (liquid && surface) {
        if (!msgToMesh(**surface, &layer.surface, &why)) why = "bad fluid/surface: " + why;
        at = (*surface)->header;
      } else {
        continue;
      }
      if (why.empty() && layer.grid.data.empty() && layer.surface.empty()) continue;
      const std::string& frame = at.frame_id.empty() ? camera_frame_ : at.frame_id;
      if (why.empty()) lookupPose(tf_, camera_frame_, frame, at.stamp, 0.0, &layer.camera_from_fluid, &why);
      if (why.empty()) out->push_back(std::move(layer));
      else problems += (problems.empty() ? "" : "; ") + layer.name + ": " + why;
    }
    return problems;
  }

  std::mutex mutex_;  // callbacks, the flush timer and reconfigure
  CompositorNodeOptions options_;
  std::unique_ptr<render::CompositorStage> stage_;
  StageFrontEnd front_;
  LiveParams<fluid_in_video::CompositorConfig, Params> live_;
  tf2_ros::Buffer tf_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher pub_;
  std::vector<ros::Subscriber> subs_;
  ros::WallTimer timer_;
  StereoCamera camera_;  // fx = 0 until a usable camera_info
  std::string camera_frame_ = "stereo_left_optical";
  BackgroundGeometryPtr background_;
  render::StampedInputs<cv::Mat> depths_{30};
  render::StampedInputs<Grids> volumes_{10};
  render::StampedInputs<fluid_in_video::MeshConstPtr> surfaces_{10};
  std::unique_ptr<render::FrameQueue<ImagePtr>> frames_;
  render::UpstreamDrops drops_;  // frames ~chain_stages dropped: nothing downstream comes for them
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CompositorNodelet, nodelet::Nodelet)
