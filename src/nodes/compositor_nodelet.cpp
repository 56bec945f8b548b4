// fluid_in_video/Compositor (fiv::CompositorNodelet): carries messages to and from the
// compositor stage (paper §6; fluid_in_video/render/compositor_stage.h).
//
// Topics relative to the node's namespace (pipeline.launch ns, default fiv; the camera remapped).
// Subscribes: stereo/left/image_rect_color (rgb8, bgr8, rgba8, bgra8, mono8), stereo/left/camera_info,
//   depth (32FC1, this frame's foreground), background/disparity (DisparityImage, latched)
//   or background/depth (32FC1, latched), fluid/volume (VoxelGrid: level_set = liquid,
//   density = smoke, over it), fluid/surface (Mesh: the liquid when newer than the level_set),
//   stats (the drops of ~chain_stages), tf: the fluid's frame -> the camera frame.
// Publishes composite/image (rgb8, the input image's header) for every input frame, the frame
//   itself when there is no fluid (yet), no EGL display or a bad input (counted as dropped);
//   stats ("compositor"), /diagnostics. Synchronisation by stamp: render/frame_sync.h.
// Live (the namespace's `live`): the newest frame renders on its own thread (fiv_ros/newest_frame.h)
//   with the newest depth and fluid at or before its stamp, without waiting; a frame a newer one
//   replaced before it ran is reported dropped ("live: a newer frame came in").
// Parameters: config/compositor.yaml; live: config/Compositor.cfg.
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/newest_frame.h"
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

#include <memory>
#include <mutex>

namespace fiv {

class CompositorNodelet : public nodelet::Nodelet {
  using Params = render::CompositorStageParams;
  using ImagePtr = sensor_msgs::ImageConstPtr;
  using Sync =
      render::CompositorSync<ImagePtr, cv::Mat, fluid_in_video::VoxelGridConstPtr, fluid_in_video::MeshConstPtr>;
  static render::StampNs ns(const ros::Time& t) { return static_cast<render::StampNs>(t.toNSec()); }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    // Listening before the EGL set-up (seconds on llvmpipe): a /tf_static sent once meanwhile is kept.
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_, nh);
    Params params;
    if (!(stage_ = makeStage<render::CompositorStage>(pnh, getName(), "compositor", &params, &options_))) return;
    if (stage_->backend().empty())
      NODELET_ERROR("compositor: cannot render (%s). Every frame is passed through unchanged to composite/image "
                    "and counted as dropped.", stage_->eglError().c_str());
    else
      NODELET_INFO("compositor: %s", stage_->backend().c_str());
    sync_ = std::make_unique<Sync>(render::CompositorSyncOptions{options_.wait_for_fluid, options_.wait_for_depth,
                                                                 options_.sync_timeout, std::size_t(options_.queue_size),
                                                                 options_.chain_stages});
    front_.init(nh, pnh, getName(), "compositor");
    newest_.init(nh, &front_, &mutex_);
    live_.start(pnh, params, &stage_mutex_, stage_.get(), &front_);
    pub_ = nh.advertise<sensor_msgs::Image>("composite/image", 10);
    const uint32_t q = newest_.queueSize(static_cast<uint32_t>(options_.queue_size));
    using Self = CompositorNodelet;
    subs_ = {nh.subscribe("stereo/left/image_rect_color", q, &Self::onImage, this),
             nh.subscribe("stereo/left/camera_info", 2, &Self::onInfo, this),
             nh.subscribe("depth", q, &Self::onDepth, this),
             nh.subscribe("background/disparity", 1, &Self::onBackgroundDisparity, this),
             nh.subscribe("background/depth", 1, &Self::onBackgroundDepth, this),
             nh.subscribe("fluid/volume", q, &Self::onVolume, this),
             nh.subscribe("fluid/surface", q, &Self::onSurface, this),
             nh.subscribe("stats", 100, &Self::onStats, this)};
    timer_ = nh.createWallTimer(ros::WallDuration(0.05), [this](const ros::WallTimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      flushLocked();
    });
  }

  void onInfo(const sensor_msgs::CameraInfoConstPtr& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!cameraInfoToLeftCamera(*info, &camera_)) front_.error("stereo/left/camera_info is uncalibrated (P and K zero)", true);
    camera_frame_ = info->header.frame_id.empty() ? options_.camera_frame : info->header.frame_id;
  }

  void onStats(const fluid_in_video::StageStats::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sync_->drops.observe(m->stage, ns(m->header.stamp), m->frames_dropped, m->processing_ms)) flushLocked();
  }

  void onImage(const ImagePtr& msg) {
    if (newest_.live()) return newest_.submit(msg->header.stamp, [this, msg] { processLive(msg); });
    std::lock_guard<std::mutex> lock(mutex_);
    const auto release = [this](const ImagePtr& m, render::StampNs, bool) { process(m); };
    sync_->push(msg, ns(msg->header.stamp), ros::WallTime::now().toSec(), release);
    flushLocked();
  }

  void onDepth(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string why;
    const cv::Mat d = imageToFloat(msg, &why);
    if (d.empty()) return front_.error("depth ignored: " + why, true);
    sync_->depths.add(ns(msg->header.stamp), d.clone());
    flushLocked();
  }

  void onBackgroundDisparity(const stereo_msgs::DisparityImageConstPtr& msg) {
    auto g = std::make_shared<BackgroundGeometry>();
    std::string why;
    msgToBackgroundDisparity(*msg, g.get(), &why);
    setBackground(g, "background/disparity", why);
  }

  void onBackgroundDepth(const ImagePtr& msg) {
    auto g = std::make_shared<BackgroundGeometry>();
    std::string why;
    g->depth = imageToFloat(msg, &why).clone();
    setBackground(g, "background/depth", why);
  }

  void setBackground(const BackgroundGeometryPtr& g, const std::string& topic, const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!why.empty()) return front_.error(topic + " unusable: " + why);
    background_ = g;
    front_.info("background depth from " + topic);
  }

  void onVolume(const fluid_in_video::VoxelGridConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->quantity != "level_set" && msg->quantity != "density")
      return front_.warn("fluid/volume with quantity '" + msg->quantity + "' ignored (level_set, density)", true);
    (msg->quantity == "level_set" ? sync_->liquid : sync_->smoke).add(ns(msg->header.stamp), msg);
    flushLocked();
  }

  void onSurface(const fluid_in_video::MeshConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    sync_->surfaces.add(ns(msg->header.stamp), msg);
    flushLocked();
  }

  // Renders the waiting frames, oldest first, as soon as their inputs are there.
  void flushLocked() {
    sync_->flush(ros::WallTime::now().toSec(), [this](const ImagePtr& msg, render::StampNs stamp, bool timed_out) {
      if (timed_out && sync_->volumeMissing(stamp))
        front_.warn(formatNote("no fluid/volume stamped %.3f within %.1f s; using an older one",
                               msg->header.stamp.toSec(), options_.sync_timeout), true);
      process(msg);
    });
  }

  // Offline, in the callback under mutex_: every frame, in order.
  void process(const ImagePtr& msg) {
    front_.begin();
    const ros::Time stamp = msg->header.stamp;
    render::CompositorInput in;
    std::string why;
    in.frame = imageToRgb(msg, &why);
    if (in.frame.empty()) return front_.drop(stamp, "image unusable: " + why);
    in.stamp = stamp.toSec();
    in.camera = camera_;
    in.background = background_;
    if (const cv::Mat* fg = sync_->depths.at(ns(stamp))) in.foreground_depth = *fg;  // this frame's own only
    layers(layerSources(ns(stamp)), camera_frame_, &in.layers);
    const render::CompositorOutput out = render(in);
    pub_.publish(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::RGB8, out.composite).toImageMsg());
    front_.report(out, stamp);
    sync_->done(ns(stamp));
  }

  // Live, on newest_'s thread: mutex_ only to take the inputs and to report, so that the
  // callbacks (on the manager's shared workers) never wait for a render.
  void processLive(const ImagePtr& msg) {
    const ros::Time stamp = msg->header.stamp;
    render::CompositorInput in;
    LayerSources sources;
    std::string camera_frame;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      front_.begin();
      in.camera = camera_;
      in.background = background_;
      camera_frame = camera_frame_;
      // The depth lags the video by segmentation and stereo: the newest at or before the frame.
      if (const cv::Mat* fg = sync_->depths.atOrBefore(ns(stamp))) in.foreground_depth = *fg;
      sources = layerSources(ns(stamp));
    }
    std::string why;
    in.frame = imageToRgb(msg, &why);
    if (in.frame.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      return front_.drop(stamp, "image unusable: " + why);
    }
    in.stamp = stamp.toSec();
    layers(sources, camera_frame, &in.layers);
    const render::CompositorOutput out = render(in);
    pub_.publish(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::RGB8, out.composite).toImageMsg());
    std::lock_guard<std::mutex> lock(mutex_);
    front_.report(out, stamp);
    sync_->done(ns(stamp), /*keep_latest_depth=*/true);
  }

  render::CompositorOutput render(const render::CompositorInput& in) {
    std::lock_guard<std::mutex> lock(stage_mutex_);
    return stage_->process(in);
  }

  // The messages a frame's fluid comes from: the newest volumes at or before it and the surface.
  struct LayerSources {
    fluid_in_video::MeshConstPtr surface;
    fluid_in_video::VoxelGridConstPtr liquid, smoke;
  };
  LayerSources layerSources(render::StampNs stamp) const {
    LayerSources s;
    if (const auto* m = sync_->surfaces.atOrBefore(stamp)) s.surface = *m;
    if (const auto* v = sync_->liquid.atOrBefore(stamp)) s.liquid = *v;
    if (const auto* v = sync_->smoke.atOrBefore(stamp)) s.smoke = *v;
    return s;
  }

  // The fluid layers of a frame: the liquid volume (from the surface mesh when that is newer),
  // then the smoke. One that cannot be used carries why (the stage leaves it out and says so).
  void layers(const LayerSources& sources, const std::string& camera_frame, std::vector<render::FluidLayer>* out) {
    const fluid_in_video::MeshConstPtr& surface = sources.surface;
    for (const std::string quantity : {"level_set", "density"}) {
      const fluid_in_video::VoxelGrid* grid = (quantity == "level_set" ? sources.liquid : sources.smoke).get();
      const bool mesh = quantity == "level_set" && surface && (!grid || surface->header.stamp > grid->header.stamp);
      if (!grid && !mesh) continue;
      render::FluidLayer layer;
      layer.name = quantity;
      const std_msgs::Header& at = mesh ? surface->header : grid->header;
      if (mesh ? !msgToMesh(*surface, &layer.surface, &layer.error)
               : !msgToVoxelGrid(*grid, &layer.grid, &layer.error))
        layer.error = (mesh ? "bad fluid/surface: " : "bad fluid/volume: ") + layer.error;
      // The fluid's frame <- the camera, as published (docs/pipeline.md 'Parity'), inverted here.
      else if (!(layer.grid.data.empty() && layer.surface.empty()) &&  // empty: no fluid yet
               lookupPose(tf_, at.frame_id.empty() ? camera_frame : at.frame_id, camera_frame, at.stamp, 0.0,
                          &layer.camera_from_fluid, &layer.error))
        layer.camera_from_fluid = layer.camera_from_fluid.inverse();
      out->push_back(std::move(layer));
    }
  }

  std::mutex mutex_;        // callbacks, the flush timer, the sync and the front end
  std::mutex stage_mutex_;  // the stage: renders and reconfigure (taken after mutex_, never before)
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
  std::unique_ptr<Sync> sync_;
  NewestFrame newest_;  // last: its thread stops first
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CompositorNodelet, nodelet::Nodelet)
