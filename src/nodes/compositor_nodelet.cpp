// fluid_in_video/Compositor (paper §6): renders the simulated fluid into the left video.
//
// Subscribes  /stereo/left/image_rect_color (rgb8/bgr8/mono8), /stereo/left/camera_info,
//             /fiv/depth (32FC1 foreground depth, NaN elsewhere, stamped like the image),
//             /fiv/background/disparity (stereo_msgs/DisparityImage, latched) or
//             /fiv/background/depth (32FC1, latched): scene depth = min(background, foreground),
//             /fiv/fluid/volume (fluid_in_video/VoxelGrid: level_set = liquid, density = smoke;
//             both may come with one stamp: liquid rendered first, smoke over it; others ignored),
//             /fiv/fluid/surface (fluid_in_video/Mesh, closed): the liquid when it is newer than
//             the level_set volume (made a level set of surface_voxel_size by meshToLevelSet),
//             tf: the volume's frame -> the camera frame.
// Publishes   /fiv/composite/image (rgb8, the input image's header) for EVERY input frame: the
//             frame unchanged when there is no fluid (yet), when the compositor has no EGL
//             display, or when an input is bad (reason logged, counted as dropped in /fiv/stats).
//             The MP4 is written by fluid_in_video/VideoWriter (launch/compositor.launch).
// Synchronisation: a frame waits for the volume and the foreground depth with its own stamp,
// but only for streams that have delivered before (so no fluid node = no waiting) and at most
// ~sync_timeout wall seconds; then it is rendered with the newest older inputs. A frame that a
// stage at the head of the chain (~chain_stages: segmentation, stereo) reported dropped on
// /fiv/stats gets neither depth nor fluid: it stops waiting at once. Frames leave in stamp order. Parameters: config/compositor.yaml (documented there and in docs/render.md).
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/mesh_level_set.h"
#include "fluid_in_video/render/scene_depth.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <fluid_in_video/CompositorConfig.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/StageStats.h>
#include <fluid_in_video/VoxelGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <stereo_msgs/DisparityImage.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <opencv2/imgproc.hpp>

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>

namespace fiv {

struct CompositorNodeParams {
  render::CompositorParams render;
  std::string egl_platform = "auto";
  std::string camera_frame = "stereo_left_optical";
  bool wait_for_fluid = true;
  bool wait_for_depth = true;
  double sync_timeout = 5.0;  // s, wall (below the lockstep player's 10 s timeout)
  int queue_size = 10;
  double background_min_disparity = 0.0;  // px
  double surface_voxel_size = 0.02;       // m, level set made from /fiv/fluid/surface
  int surface_band_voxels = 3;            // voxels, its exact-distance band
};

namespace {

Eigen::Vector3f vec3Param(const ros::NodeHandle& pnh, const std::string& name, const Eigen::Vector3f& def) {
  std::vector<double> v;
  if (!pnh.getParam(name, v)) return def;
  if (v.size() != 3) {
    ROS_ERROR("compositor: parameter %s must have 3 values, has %zu; using the default", name.c_str(), v.size());
    return def;
  }
  return Eigen::Vector3f(float(v[0]), float(v[1]), float(v[2]));
}

// The one place that reads the compositor's parameters.
CompositorNodeParams loadCompositorParams(const ros::NodeHandle& pnh) {
  CompositorNodeParams p;
  render::CompositorParams& r = p.render;
  auto f = [&](const char* name, float* v) { *v = static_cast<float>(pnh.param<double>(name, *v)); };
  auto i = [&](const char* name, int* v) { *v = pnh.param<int>(name, *v); };
  pnh.param<std::string>("egl_platform", p.egl_platform, p.egl_platform);
  pnh.param<std::string>("camera_frame", p.camera_frame, p.camera_frame);
  pnh.param("wait_for_fluid", p.wait_for_fluid, p.wait_for_fluid);
  pnh.param("wait_for_depth", p.wait_for_depth, p.wait_for_depth);
  pnh.param("sync_timeout", p.sync_timeout, p.sync_timeout);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("background_min_disparity", p.background_min_disparity, p.background_min_disparity);
  pnh.param("surface_voxel_size", p.surface_voxel_size, p.surface_voxel_size);
  pnh.param("surface_band_voxels", p.surface_band_voxels, p.surface_band_voxels);
  f("ior", &r.ior);
  r.absorption = vec3Param(pnh, "absorption", r.absorption);
  f("reflection_scale", &r.reflection_scale);
  f("specular", &r.specular);
  f("shininess", &r.shininess);
  i("max_trace_steps", &r.max_trace_steps);
  f("min_step_voxels", &r.min_step_voxels);
  i("max_internal_bounces", &r.max_internal_bounces);
  f("march_step", &r.march_step);
  f("march_step_px", &r.march_step_px);
  i("max_march_steps", &r.max_march_steps);
  i("bisection_steps", &r.bisection_steps);
  pnh.param("discontinuity_bias", r.discontinuity_bias, r.discontinuity_bias);
  f("discontinuity_threshold", &r.discontinuity_threshold);
  f("far_side_offset_px", &r.far_side_offset_px);
  f("near_plane", &r.near_plane);
  f("smoke_extinction", &r.smoke_extinction);
  f("smoke_albedo", &r.smoke_albedo);
  r.smoke_rgb = vec3Param(pnh, "smoke_rgb", r.smoke_rgb);
  f("smoke_ambient", &r.smoke_ambient);
  f("smoke_step_voxels", &r.smoke_step_voxels);
  i("smoke_light_resolution", &r.smoke_light_resolution);
  r.light_direction = vec3Param(pnh, "light_direction", r.light_direction);
  r.light_rgb = vec3Param(pnh, "light_rgb", r.light_rgb);
  return p;
}

void applyConfig(const fluid_in_video::CompositorConfig& c, render::CompositorParams* r) {
  r->ior = float(c.ior);
  r->reflection_scale = float(c.reflection_scale);
  r->specular = float(c.specular);
  r->shininess = float(c.shininess);
  r->max_trace_steps = c.max_trace_steps;
  r->min_step_voxels = float(c.min_step_voxels);
  r->max_internal_bounces = c.max_internal_bounces;
  r->march_step = float(c.march_step);
  r->march_step_px = float(c.march_step_px);
  r->max_march_steps = c.max_march_steps;
  r->bisection_steps = c.bisection_steps;
  r->discontinuity_bias = c.discontinuity_bias;
  r->discontinuity_threshold = float(c.discontinuity_threshold);
  r->far_side_offset_px = float(c.far_side_offset_px);
  r->smoke_extinction = float(c.smoke_extinction);
  r->smoke_albedo = float(c.smoke_albedo);
  r->smoke_ambient = float(c.smoke_ambient);
  r->smoke_step_voxels = float(c.smoke_step_voxels);
  r->smoke_light_resolution = c.smoke_light_resolution;
}

template <typename T>
void keepNewest(std::map<ros::Time, T>* m, std::size_t n) {
  while (m->size() > n) m->erase(m->begin());
}

// The entry with this stamp, else the newest one before it; null if none.
template <typename T>
const T* atOrBefore(const std::map<ros::Time, T>& m, const ros::Time& stamp) {
  auto it = m.upper_bound(stamp);
  if (it == m.begin()) return nullptr;
  return &std::prev(it)->second;
}

}  // namespace

class CompositorNodelet : public nodelet::Nodelet {
 private:
  struct Pending {
    sensor_msgs::ImageConstPtr image;
    ros::WallTime arrival;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadCompositorParams(pnh);
    const std::string perr = params_.render.validate();
    if (!perr.empty()) {
      NODELET_FATAL("compositor: invalid parameters: %s; not starting", perr.c_str());
      return;
    }
    render::EglPlatform platform;
    if (!render::parseEglPlatform(params_.egl_platform, &platform)) {
      NODELET_FATAL("compositor: egl_platform must be auto, device or surfaceless, is '%s'", params_.egl_platform.c_str());
      return;
    }
    std::string err;
    compositor_ = render::Compositor::create(&err, platform);
    if (compositor_)
      NODELET_INFO("compositor: %s", compositor_->backend().summary().c_str());
    else
      NODELET_ERROR("compositor: cannot render (%s). Every frame is passed through unchanged to "
                    "/fiv/composite/image and counted as dropped.", err.c_str());
    reporter_.init(nh, "compositor");
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<fluid_in_video::CompositorConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](fluid_in_video::CompositorConfig& c, uint32_t) {
      render::CompositorParams r = params_.render;
      applyConfig(c, &r);
      const std::string e = r.validate();
      if (!e.empty()) {
        NODELET_ERROR("compositor: reconfigure rejected: %s", e.c_str());
        return;
      }
      std::lock_guard<std::mutex> lock(params_mutex_);
      params_.render = r;
    });

    pub_ = nh.advertise<sensor_msgs::Image>("/fiv/composite/image", 10);
    const uint32_t q = static_cast<uint32_t>(std::max(1, params_.queue_size));
    sub_image_ = nh.subscribe("/stereo/left/image_rect_color", q, &CompositorNodelet::onImage, this);
    sub_info_ = nh.subscribe("/stereo/left/camera_info", 2, &CompositorNodelet::onInfo, this);
    sub_depth_ = nh.subscribe("/fiv/depth", q, &CompositorNodelet::onDepth, this);
    sub_bg_disp_ = nh.subscribe("/fiv/background/disparity", 1, &CompositorNodelet::onBackgroundDisparity, this);
    sub_bg_depth_ = nh.subscribe("/fiv/background/depth", 1, &CompositorNodelet::onBackgroundDepth, this);
    sub_volume_ = nh.subscribe("/fiv/fluid/volume", q, &CompositorNodelet::onVolume, this);
    sub_surface_ = nh.subscribe("/fiv/fluid/surface", q, &CompositorNodelet::onSurface, this);
    std::vector<std::string> chain;
    if (!pnh.getParam("chain_stages", chain)) chain = {"segmentation", "stereo", "stereo_sgbm"};
    chain_stages_.insert(chain.begin(), chain.end());
    sub_stats_ = nh.subscribe("/fiv/stats", 100, &CompositorNodelet::onStats, this);
    timer_ = nh.createWallTimer(ros::WallDuration(0.05), [this](const ros::WallTimerEvent&) { flush(); });
  }

  void onInfo(const sensor_msgs::CameraInfoConstPtr& info) {
    StereoCamera c;
    c.fx = info->P[0] != 0.0 ? info->P[0] : info->K[0];
    c.fy = info->P[5] != 0.0 ? info->P[5] : info->K[4];
    c.cx = info->P[0] != 0.0 ? info->P[2] : info->K[2];
    c.cy = info->P[5] != 0.0 ? info->P[6] : info->K[5];
    c.cx_right = c.cx;
    c.baseline = 1.0;  // unused by the compositor (left view only)
    c.width = static_cast<int>(info->width);
    c.height = static_cast<int>(info->height);
    camera_ = c;
    camera_frame_ = info->header.frame_id.empty() ? params_.camera_frame : info->header.frame_id;
    have_camera_ = c.fx > 0 && c.fy > 0;
    if (!have_camera_) NODELET_ERROR_THROTTLE(10, "compositor: /stereo/left/camera_info is uncalibrated (P and K zero)");
  }

  // These stages publish nothing for a frame they drop: nothing downstream comes for it.
  void onStats(const fluid_in_video::StageStats::ConstPtr& m) {
    if (!chain_stages_.count(m->stage)) return;
    auto it = dropped_counts_.find(m->stage);
    // A dropped frame's report carries no processing time and one more drop.
    const bool dropped = it == dropped_counts_.end() ? m->frames_dropped > 0 && m->processing_ms == 0.f
                                                     : m->frames_dropped > it->second;
    if (dropped) {
      dropped_upstream_.insert(m->header.stamp);
      while (dropped_upstream_.size() > 1000) dropped_upstream_.erase(dropped_upstream_.begin());
      flush();
    }
    dropped_counts_[m->stage] = m->frames_dropped;
  }

  void onImage(const sensor_msgs::ImageConstPtr& msg) {
    pending_.push_back({msg, ros::WallTime::now()});
    // Live input faster than rendering: the oldest frames stop waiting (never dropped).
    while (pending_.size() > static_cast<std::size_t>(std::max(1, params_.queue_size))) {
      process(pending_.front().image);
      pending_.pop_front();
    }
    flush();
  }

  void onDepth(const sensor_msgs::ImageConstPtr& msg) {
    if (msg->encoding != sensor_msgs::image_encodings::TYPE_32FC1) {
      NODELET_ERROR_THROTTLE(10, "compositor: /fiv/depth has encoding %s, expected 32FC1 (metres); ignored",
                             msg->encoding.c_str());
      return;
    }
    depths_[msg->header.stamp] = cv_bridge::toCvShare(msg)->image.clone();
    keepNewest(&depths_, 30);
    depth_active_ = true;
    flush();
  }

  void onBackgroundDisparity(const stereo_msgs::DisparityImageConstPtr& msg) {
    if (msg->image.encoding != sensor_msgs::image_encodings::TYPE_32FC1 || msg->f <= 0 || msg->T <= 0) {
      NODELET_ERROR_THROTTLE(10, "compositor: /fiv/background/disparity unusable (encoding %s, f %.1f, T %.3f)",
                             msg->image.encoding.c_str(), msg->f, msg->T);
      return;
    }
    const cv::Mat1f disp = cv_bridge::toCvCopy(msg->image)->image;
    background_depth_ = render::disparityToDepth(disp, msg->f, msg->T, 0.0,
                                                 std::max<double>(msg->min_disparity, params_.background_min_disparity));
    NODELET_INFO("compositor: background depth from /fiv/background/disparity (%dx%d)", disp.cols, disp.rows);
  }

  void onBackgroundDepth(const sensor_msgs::ImageConstPtr& msg) {
    if (msg->encoding != sensor_msgs::image_encodings::TYPE_32FC1) {
      NODELET_ERROR_THROTTLE(10, "compositor: /fiv/background/depth has encoding %s, expected 32FC1", msg->encoding.c_str());
      return;
    }
    background_depth_ = cv_bridge::toCvCopy(msg)->image;
    NODELET_INFO("compositor: background depth from /fiv/background/depth");
  }

  void onVolume(const fluid_in_video::VoxelGridConstPtr& msg) {
    if (msg->quantity != "level_set" && msg->quantity != "density") {
      NODELET_WARN_THROTTLE(30, "compositor: /fiv/fluid/volume with quantity '%s' ignored (renders level_set and density)",
                            msg->quantity.c_str());
      return;
    }
    volumes_[msg->header.stamp][msg->quantity] = msg;  // a liquid and a smoke grid may share a stamp
    keepNewest(&volumes_, 10);
    volume_active_ = true;
    flush();
  }

  void onSurface(const fluid_in_video::MeshConstPtr& msg) {
    surfaces_[msg->header.stamp] = msg;
    keepNewest(&surfaces_, 10);
    surface_active_ = true;
    flush();
  }

  // Renders and publishes pending frames, oldest first, as soon as their inputs are there.
  void flush() {
    while (!pending_.empty()) {
      const Pending& f = pending_.front();
      const ros::Time stamp = f.image->header.stamp;
      auto ready = [&](bool wait, bool active, const auto& m) {
        return !wait || !active || m.count(stamp) || (!m.empty() && m.rbegin()->first > stamp);
      };
      const bool timed_out = (ros::WallTime::now() - f.arrival).toSec() > params_.sync_timeout;
      const bool broken = dropped_upstream_.count(stamp) > 0;
      if (!timed_out && !broken && !(ready(params_.wait_for_fluid, volume_active_, volumes_) &&
                          ready(params_.wait_for_fluid, surface_active_, surfaces_) &&
                          ready(params_.wait_for_depth, depth_active_, depths_)))
        return;
      if (timed_out && volume_active_ && !volumes_.count(stamp))
        NODELET_WARN_THROTTLE(10, "compositor: no /fiv/fluid/volume stamped %.3f within %.1f s; using an older one",
                              stamp.toSec(), params_.sync_timeout);
      process(f.image);
      pending_.pop_front();
    }
  }

  void process(const sensor_msgs::ImageConstPtr& msg) {
    reporter_.begin();
    cv::Mat frame;
    try {
      const cv_bridge::CvImageConstPtr cv = cv_bridge::toCvShare(msg);
      if (msg->encoding == sensor_msgs::image_encodings::RGB8) frame = cv->image;
      else if (msg->encoding == sensor_msgs::image_encodings::BGR8) cv::cvtColor(cv->image, frame, cv::COLOR_BGR2RGB);
      else if (msg->encoding == sensor_msgs::image_encodings::MONO8) cv::cvtColor(cv->image, frame, cv::COLOR_GRAY2RGB);
      else frame = cv_bridge::toCvShare(msg, sensor_msgs::image_encodings::RGB8)->image;
    } catch (const std::exception& e) {
      NODELET_ERROR_THROTTLE(10, "compositor: image with encoding %s cannot be converted to rgb8 (%s); frame dropped",
                             msg->encoding.c_str(), e.what());
      reporter_.dropped(msg->header.stamp);
      return;
    }
    const ros::Time stamp = msg->header.stamp;
    std::string why;
    cv::Mat composite;
    if (!compositor_) {
      why = "no EGL display";
    } else {
      const auto* vols = atOrBefore(volumes_, stamp);
      const auto* surface = atOrBefore(surfaces_, stamp);
      for (const char* quantity : {"level_set", "density"}) {  // liquid first, smoke over it
        auto it = vols ? vols->find(quantity) : std::map<std::string, fluid_in_video::VoxelGridConstPtr>::const_iterator();
        // The liquid comes from the newer of the level_set volume and the surface mesh.
        if (vols && it != vols->end() && surface && std::string(quantity) == "level_set" &&
            (*surface)->header.stamp > it->second->header.stamp)
          it = vols->end();
        std::string e;
        VoxelGrid grid;
        std::string grid_frame;
        ros::Time grid_stamp;
        if (vols && it != vols->end()) {
          if (!msgToVoxelGrid(*it->second, &grid, &e)) e = "bad /fiv/fluid/volume: " + e;
          grid_frame = it->second->header.frame_id;
          grid_stamp = it->second->header.stamp;
        } else if (std::string(quantity) == "level_set" && surface) {  // liquid given as a mesh only
          Mesh mesh;
          if (!msgToMesh(**surface, &mesh, &e)) e = "bad /fiv/fluid/surface: " + e;
          else e = render::meshToLevelSet(mesh, float(params_.surface_voxel_size), params_.surface_band_voxels, &grid);
          if (!e.empty()) e = "/fiv/fluid/surface: " + e;
          grid_frame = (*surface)->header.frame_id;
          grid_stamp = (*surface)->header.stamp;
        } else {
          continue;
        }
        cv::Mat layer;
        if (e.empty()) e = renderFluid(composite.empty() ? frame : composite, stamp, grid, grid_frame, grid_stamp, &layer);
        if (!e.empty()) why += (why.empty() ? "" : "; ") + std::string(quantity) + ": " + e;
        else if (!layer.empty()) composite = layer;
      }
    }
    if (composite.empty()) composite = frame;  // no fluid (yet), or an error: the frame itself
    cv_bridge::CvImage out(msg->header, sensor_msgs::image_encodings::RGB8, composite);
    pub_.publish(out.toImageMsg());
    if (why.empty()) {
      reporter_.done(stamp);
    } else {
      NODELET_ERROR_THROTTLE(10, "compositor: frame %.3f published without fluid: %s", stamp.toSec(), why.c_str());
      reporter_.dropped(stamp);
    }
    // Inputs older than this frame are no longer needed.
    depths_.erase(depths_.begin(), depths_.lower_bound(stamp));
    auto keep = volumes_.upper_bound(stamp);  // keep the newest volume at or before this frame
    if (keep != volumes_.begin()) volumes_.erase(volumes_.begin(), std::prev(keep));
    auto keep_surface = surfaces_.upper_bound(stamp);
    if (keep_surface != surfaces_.begin()) surfaces_.erase(surfaces_.begin(), std::prev(keep_surface));
  }

  // Empty on success (*composite set), else the reason the fluid was not rendered.
  std::string renderFluid(const cv::Mat& frame, const ros::Time& stamp, const VoxelGrid& grid,
                          const std::string& frame_id, const ros::Time& grid_stamp, cv::Mat* composite) {
    if (!have_camera_) return "no valid /stereo/left/camera_info yet";
    if (camera_.width != frame.cols || camera_.height != frame.rows) {
      std::ostringstream s;
      s << "camera_info is " << camera_.width << "x" << camera_.height << ", the image " << frame.cols << "x" << frame.rows;
      return s.str();
    }
    std::string err;
    if (grid.data.empty()) return "";
    render::FluidVolume fluid;
    fluid.grid = &grid;
    const std::string& grid_frame = frame_id.empty() ? camera_frame_ : frame_id;
    if (grid_frame != camera_frame_) {
      geometry_msgs::TransformStamped tf;
      try {
        tf = tf_buffer_->lookupTransform(camera_frame_, grid_frame, grid_stamp);
      } catch (const tf2::TransformException&) {
        try {
          tf = tf_buffer_->lookupTransform(camera_frame_, grid_frame, ros::Time(0));
        } catch (const tf2::TransformException& e) {
          return "no tf " + grid_frame + " -> " + camera_frame_ + " (" + e.what() + ")";
        }
      }
      const Eigen::Isometry3d T = tf2::transformToEigen(tf);
      fluid.rotation = T.rotation().cast<float>();
      fluid.translation = T.translation().cast<float>();
    }
    cv::Mat1f scene;
    const auto fg = depths_.find(stamp);  // the foreground depth of this very frame only
    const cv::Mat fg_depth = fg != depths_.end() ? fg->second : cv::Mat();
    if (!render::combineSceneDepth(background_depth_, fg_depth, &scene, &err)) return "scene depth: " + err;
    render::CompositorParams params;
    {
      std::lock_guard<std::mutex> lock(params_mutex_);
      params = params_.render;
    }
    if (!compositor_->render(frame, scene, camera_, fluid, params, composite, &err)) {
      composite->release();
      return err;
    }
    return "";
  }

  CompositorNodeParams params_;
  std::mutex params_mutex_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<fluid_in_video::CompositorConfig>> reconfigure_;
  std::unique_ptr<render::Compositor> compositor_;
  StageReporter reporter_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher pub_;
  ros::Subscriber sub_image_, sub_info_, sub_depth_, sub_bg_disp_, sub_bg_depth_, sub_volume_, sub_surface_;
  ros::WallTimer timer_;
  StereoCamera camera_;
  std::string camera_frame_ = "stereo_left_optical";
  bool have_camera_ = false;
  cv::Mat background_depth_;
  std::map<ros::Time, cv::Mat> depths_;
  std::set<std::string> chain_stages_;               // stages whose dropped frames get nothing downstream
  std::map<std::string, unsigned> dropped_counts_;   // their frames_dropped seen so far
  std::set<ros::Time> dropped_upstream_;             // stamps one of them dropped
  ros::Subscriber sub_stats_;
  std::map<ros::Time, std::map<std::string, fluid_in_video::VoxelGridConstPtr>> volumes_;  // stamp -> quantity -> grid
  std::map<ros::Time, fluid_in_video::MeshConstPtr> surfaces_;
  bool depth_active_ = false, volume_active_ = false, surface_active_ = false;
  std::deque<Pending> pending_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CompositorNodelet, nodelet::Nodelet)
