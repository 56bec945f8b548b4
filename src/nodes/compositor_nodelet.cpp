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
// Synchronisation: a frame waits for the volume and the depth with its own stamp, only for
// streams that have delivered before (no fluid node = no waiting) and at most ~sync_timeout wall
// seconds; then the newest older inputs are used. A frame a stage of ~chain_stages reported
// dropped gets neither depth nor fluid: it stops waiting at once. Frames leave in stamp order.
// Parameters: config/compositor.yaml; live: config/Compositor.cfg.
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/render/compositor_stage.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/CompositorConfig.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/StageStats.h>
#include <fluid_in_video/VoxelGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/image_encodings.h>
#include <stereo_msgs/DisparityImage.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

namespace fiv {

class CompositorNodelet : public nodelet::Nodelet {
  using Params = render::CompositorStageParams;
  using ImagePtr = sensor_msgs::ImageConstPtr;
  using Grids = std::map<std::string, fluid_in_video::VoxelGridConstPtr>;  // quantity -> grid of one stamp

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
    for (std::string s; chain >> s;) chain_stages_.insert(s);
    front_.init(nh, pnh, getName(), "compositor");
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_, nh);
    live_.start(
        pnh, params,
        [this](const Params& p) {
          std::lock_guard<std::mutex> lock(mutex_);
          return stage_->updateParams(p);
        },
        [this](const std::string& e) { NODELET_ERROR("compositor: reconfigure refused: %s", e.c_str()); });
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

  // These stages publish nothing for a frame they drop: nothing downstream comes for it.
  void onStats(const fluid_in_video::StageStats::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!chain_stages_.count(m->stage)) return;
    auto it = dropped_counts_.find(m->stage);
    // A dropped frame's report carries no processing time and one more drop.
    const bool dropped = it == dropped_counts_.end() ? m->frames_dropped > 0 && m->processing_ms == 0.f
                                                     : m->frames_dropped > it->second;
    dropped_counts_[m->stage] = m->frames_dropped;
    if (!dropped) return;
    dropped_upstream_.insert(m->header.stamp);
    while (dropped_upstream_.size() > 1000) dropped_upstream_.erase(dropped_upstream_.begin());
    flushLocked();
  }

  void onImage(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.push_back({msg, ros::WallTime::now()});
    // Live input faster than rendering: the oldest frames stop waiting (never dropped).
    while (pending_.size() > static_cast<std::size_t>(options_.queue_size)) {
      process(pending_.front().first);
      pending_.pop_front();
    }
    flushLocked();
  }

  void onDepth(const ImagePtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string why;
    const cv::Mat d = imageToFloat(msg, &why);
    if (d.empty()) return front_.error("depth ignored: " + why, true);
    depths_[msg->header.stamp] = d.clone();
    keepNewest(&depths_, 30);
    depth_active_ = true;
    flushLocked();
  }

  void onBackgroundDisparity(const stereo_msgs::DisparityImageConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->image.encoding != sensor_msgs::image_encodings::TYPE_32FC1 || !(msg->f > 0) || !(msg->T > 0))
      return front_.error("background/disparity unusable (encoding " + msg->image.encoding + ", f or T not > 0)");
    auto g = std::make_shared<BackgroundGeometry>();
    g->disparity = cv_bridge::toCvCopy(msg->image)->image;
    g->camera.fx = msg->f;
    g->camera.baseline = msg->T;
    g->min_disparity = static_cast<int>(msg->min_disparity);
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
    volumes_[msg->header.stamp][msg->quantity] = msg;
    keepNewest(&volumes_, 10);
    volume_active_ = true;
    flushLocked();
  }

  void onSurface(const fluid_in_video::MeshConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    surfaces_[msg->header.stamp] = msg;
    keepNewest(&surfaces_, 10);
    surface_active_ = true;
    flushLocked();
  }

  void flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    flushLocked();
  }

  // Renders the pending frames, oldest first, as soon as their inputs are there.
  void flushLocked() {
    while (!pending_.empty()) {
      const ros::Time stamp = pending_.front().first->header.stamp;
      auto ready = [&](bool wait, bool active, const auto& m) {
        return !wait || !active || m.count(stamp) || (!m.empty() && m.rbegin()->first > stamp);
      };
      const bool timed_out = (ros::WallTime::now() - pending_.front().second).toSec() > options_.sync_timeout;
      if (!timed_out && !dropped_upstream_.count(stamp) &&
          !(ready(options_.wait_for_fluid, volume_active_, volumes_) &&
            ready(options_.wait_for_fluid, surface_active_, surfaces_) &&
            ready(options_.wait_for_depth, depth_active_, depths_)))
        return;
      if (timed_out && volume_active_ && !volumes_.count(stamp))
        front_.warn(formatNote("no fluid/volume stamped %.3f within %.1f s; using an older one", stamp.toSec(),
                               options_.sync_timeout), true);
      process(pending_.front().first);
      pending_.pop_front();
    }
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
    const auto fg = depths_.find(stamp);  // this very frame's foreground only
    if (fg != depths_.end()) in.foreground_depth = fg->second;
    const std::string problems = layers(stamp, &in.layers);
    render::CompositorOutput out = stage_->process(in);
    if (!problems.empty()) out.drop(out.dropped() ? out.reason + "; " + problems : "published without fluid: " + problems);
    pub_.publish(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::RGB8, out.composite).toImageMsg());
    front_.report(out, stamp);
    // Inputs older than this frame are no longer needed (the newest fluid at or before it stays).
    depths_.erase(depths_.begin(), depths_.lower_bound(stamp));
    eraseBefore(&volumes_, stamp);
    eraseBefore(&surfaces_, stamp);
  }

  // The fluid layers of this frame: the newest volume at or before it (the liquid from the surface
  // mesh when that is newer), then the smoke; empty ones (no fluid yet) left out. Empty, or what
  // could not be used.
  std::string layers(const ros::Time& stamp, std::vector<render::FluidLayer>* out) {
    const Grids* grids = atOrBefore(volumes_, stamp);
    const fluid_in_video::MeshConstPtr* surface = atOrBefore(surfaces_, stamp);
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
      if (why.empty()) cameraFrom(at.frame_id.empty() ? camera_frame_ : at.frame_id, at.stamp, &layer.camera_from_fluid, &why);
      if (why.empty()) out->push_back(std::move(layer));
      else problems += (problems.empty() ? "" : "; ") + layer.name + ": " + why;
    }
    return problems;
  }

  bool cameraFrom(const std::string& frame, const ros::Time& stamp, Eigen::Isometry3d* T, std::string* why) {
    if (frame == camera_frame_) return (T->setIdentity(), true);
    for (const ros::Time t : {stamp, ros::Time(0)}) {
      try {
        *T = tf2::transformToEigen(tf_.lookupTransform(camera_frame_, frame, t));
        return true;
      } catch (const tf2::TransformException& e) {
        *why = "no tf " + frame + " -> " + camera_frame_ + " (" + e.what() + ")";
      }
    }
    return false;
  }

  template <typename T>
  static void keepNewest(std::map<ros::Time, T>* m, std::size_t n) {
    while (m->size() > n) m->erase(m->begin());
  }
  template <typename T>
  static void eraseBefore(std::map<ros::Time, T>* m, const ros::Time& stamp) {
    auto keep = m->upper_bound(stamp);
    if (keep != m->begin()) m->erase(m->begin(), std::prev(keep));
  }
  // The entry with this stamp, else the newest one before it; null if none.
  template <typename T>
  static const T* atOrBefore(const std::map<ros::Time, T>& m, const ros::Time& stamp) {
    auto it = m.upper_bound(stamp);
    return it == m.begin() ? nullptr : &std::prev(it)->second;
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
  std::map<ros::Time, cv::Mat> depths_;
  std::map<ros::Time, Grids> volumes_;
  std::map<ros::Time, fluid_in_video::MeshConstPtr> surfaces_;
  bool depth_active_ = false, volume_active_ = false, surface_active_ = false;
  std::deque<std::pair<ImagePtr, ros::WallTime>> pending_;
  std::set<std::string> chain_stages_;              // stages whose dropped frames get nothing downstream
  std::map<std::string, unsigned> dropped_counts_;  // their frames_dropped seen so far
  std::set<ros::Time> dropped_upstream_;            // stamps one of them dropped
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CompositorNodelet, nodelet::Nodelet)
