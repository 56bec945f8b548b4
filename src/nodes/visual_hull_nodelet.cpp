// Visual-hull nodelet (paper §7, issue 5 item 5a): N calibrated cameras -> silhouettes by
// per-pixel background subtraction against the median of each camera's first
// ~background_frames images (the empty room) -> voxel carving (fiv_core_completion
// visual_hull.h; a coarse pass over the box of the camera centres finds the object, a fine pass
// carves around it) -> closed mesh on object_mesh in ~world_frame.
//
// Inputs: /<cam>/image_raw (rgb8/bgr8), /<cam>/camera_info (raw K and D) for each name in
// ~cameras, and /tf(_static) world_frame -> <camera_info frame_id> (fiv_make_multicam_bag writes
// it). A stamp is processed once every camera's image with that stamp is in.
// Outputs: object_mesh (Mesh: closed, normals, velocities: with ~estimate_velocities the
// vertices the cameras see get theirs from per-camera optic flow back to the previous frame and
// the previous frame's hull (hull_velocity.h, dt < 0: no latency), velocity completion gives the
// rest, visible = measured; the first frame or a gap over ~max_velocity_gap: zero, logged),
// markers/completion (only with subscribers: the hull coloured measured green / not
// measured orange, ns visual_hull, + velocity arrows every ~marker_stride-th vertex, length
// v * ~marker_scale, ns object_velocity), stats.
// Bad input after the background period (a camera's silhouette empty while others see the
// object, an image of an unsupported encoding, camera_info or tf missing, a hull that carves to
// nothing): logged as an error with the reason, counted as dropped, and the previous frame's
// shape is kept (republished with this stamp, its velocities, visible = 0) when the last hull is
// at most ~max_hold_gap old; else an empty mesh. No foreground in any camera means no object:
// an empty mesh (not an error). One output per frame either way.
#include "fluid_in_video/completion/visual_hull.h"
#ifdef FIV_HAVE_HULL_VELOCITY
#include "fluid_in_video/completion/hull_velocity.h"
#endif
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;

struct VisualHullNodeParams {
  std::vector<std::string> cameras = {"cam1", "cam2", "cam3", "cam4"};
  std::string world_frame = "fiv_world";
  int background_frames = 30;     // leading frames per camera that show the empty scene
  double threshold = 30.0;        // grey levels: foreground when a channel differs more
  int morph_px = 2;               // pixels, opening + closing radius
  int min_area = 400;             // pixels: smaller silhouette blobs dropped
  double voxel_size = 0.03;       // m, fine pass
  double coarse_voxel_size = 0.08;  // m, coarse pass
  double margin = 0.2;            // m around the coarse result
  double floor_z = 0.0;           // m, lowest world z carved (world z up; shadows on the floor would extend the hull below it)
  int max_misses = 0;             // cameras allowed to disagree
  int max_pending = 20;           // stamps waiting for all cameras before the oldest is dropped
  bool estimate_velocities = true;  // flow + previous hull (needs the flow stage at build time)
  double max_velocity_gap = 1.0;  // s: a larger gap to the previous frame gives zero velocities
  double max_hold_gap = 1.0;      // s: a bad frame keeps the previous shape while the last hull is at most this old
  int marker_stride = 20;         // every n-th vertex gets a velocity arrow on markers/completion
  double marker_scale = 0.2;      // s: arrow length = velocity * scale (m)
  std::string validate() const {
    if (cameras.size() < 2) return "need at least 2 cameras";
    if (background_frames < 1) return "background_frames must be >= 1";
    if (!(voxel_size > 0) || !(coarse_voxel_size >= voxel_size)) return "voxel sizes must be > 0, coarse >= fine";
    if (max_misses < 0 || max_misses >= static_cast<int>(cameras.size())) return "max_misses must be in [0, cameras)";
    if (max_pending < 1) return "max_pending must be >= 1";
    if (!(max_hold_gap >= 0)) return "max_hold_gap must be >= 0 s";
    if (marker_stride < 1) return "marker_stride must be >= 1";
    return "";
  }
};

VisualHullNodeParams loadVisualHullParams(const ros::NodeHandle& pnh) {
  VisualHullNodeParams p;
  pnh.param("cameras", p.cameras, p.cameras);
  pnh.param("world_frame", p.world_frame, p.world_frame);
  pnh.param("background_frames", p.background_frames, p.background_frames);
  pnh.param("threshold", p.threshold, p.threshold);
  pnh.param("morph_px", p.morph_px, p.morph_px);
  pnh.param("min_area", p.min_area, p.min_area);
  pnh.param("voxel_size", p.voxel_size, p.voxel_size);
  pnh.param("coarse_voxel_size", p.coarse_voxel_size, p.coarse_voxel_size);
  pnh.param("margin", p.margin, p.margin);
  pnh.param("floor_z", p.floor_z, p.floor_z);
  pnh.param("max_misses", p.max_misses, p.max_misses);
  pnh.param("max_pending", p.max_pending, p.max_pending);
  pnh.param("estimate_velocities", p.estimate_velocities, p.estimate_velocities);
  pnh.param("max_velocity_gap", p.max_velocity_gap, p.max_velocity_gap);
  pnh.param("max_hold_gap", p.max_hold_gap, p.max_hold_gap);
  pnh.param("marker_stride", p.marker_stride, p.marker_stride);
  pnh.param("marker_scale", p.marker_scale, p.marker_scale);
  return p;
}

class VisualHullNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    params_ = loadVisualHullParams(getPrivateNodeHandle());
    const std::string problem = params_.validate();
    if (!problem.empty()) {
      NODELET_FATAL("visual_hull: invalid parameters: %s; not starting", problem.c_str());
      return;
    }
    reporter_.init(nh, "visual_hull");
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("object_mesh", 5);
    pub_markers_ = nh.advertise<visualization_msgs::MarkerArray>("markers/completion", 2);
    const std::size_t n = params_.cameras.size();
    infos_.resize(n);
    backgrounds_.resize(n);
    bg_frames_.resize(n);
    for (std::size_t c = 0; c < n; ++c) {
      const std::string& name = params_.cameras[c];
      info_subs_.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
          "/" + name + "/camera_info", 5, [this, c](const sensor_msgs::CameraInfoConstPtr& m) {
            std::lock_guard<std::mutex> lock(mutex_);
            infos_[c] = m;
          }));
      image_subs_.push_back(nh.subscribe<sensor_msgs::Image>(
          "/" + name + "/image_raw", 5, [this, c](const sensor_msgs::ImageConstPtr& m) { imageCb(c, m); }));
    }
    NODELET_INFO("visual_hull: %zu cameras, world frame %s, %d background frames, voxel %.3f m", n,
                 params_.world_frame.c_str(), params_.background_frames, params_.voxel_size);
  }

  void imageCb(std::size_t c, const sensor_msgs::ImageConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& slot = pending_[msg->header.stamp];
    slot.resize(params_.cameras.size());
    slot[c] = msg;
    while (static_cast<int>(pending_.size()) > params_.max_pending) {
      NODELET_WARN_THROTTLE(10, "visual_hull: stamp %.3f never got all %zu cameras; dropped",
                            pending_.begin()->first.toSec(), params_.cameras.size());
      reporter_.dropped(pending_.begin()->first);
      pending_.erase(pending_.begin());
    }
    for (auto it = pending_.begin(); it != pending_.end();) {
      const bool complete = std::all_of(it->second.begin(), it->second.end(), [](const sensor_msgs::ImageConstPtr& p) { return p != nullptr; });
      if (!complete) { ++it; continue; }
      process(it->first, it->second);
      it = pending_.erase(it);
    }
  }

  static cv::Mat toBgr(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
    try {
      if (msg->encoding == enc::RGB8 || msg->encoding == enc::BGR8 || msg->encoding == enc::MONO8)
        return cv_bridge::toCvCopy(msg, enc::BGR8)->image;
    } catch (const cv_bridge::Exception& e) {
      *why = e.what();
      return cv::Mat();
    }
    *why = "unsupported encoding " + msg->encoding;
    return cv::Mat();
  }

  static cv::Mat median(const std::vector<cv::Mat>& frames) {
    cv::Mat out(frames[0].size(), frames[0].type());
    std::vector<std::uint8_t> v(frames.size());
    const int w = out.cols * out.channels();
    for (int y = 0; y < out.rows; ++y)
      for (int x = 0; x < w; ++x) {
        for (std::size_t k = 0; k < frames.size(); ++k) v[k] = frames[k].ptr<std::uint8_t>(y)[x];
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        out.ptr<std::uint8_t>(y)[x] = v[v.size() / 2];
      }
    return out;
  }

  void process(const ros::Time& stamp, const std::vector<sensor_msgs::ImageConstPtr>& images) {
    reporter_.begin();
    const std::size_t n = images.size();
    std::vector<cv::Mat> frames(n);
    for (std::size_t c = 0; c < n; ++c) {
      std::string why;
      frames[c] = toBgr(images[c], &why);
      if (frames[c].empty()) {
        if (background_count_ >= params_.background_frames) {
          fail(stamp, "image", params_.cameras[c] + " image: " + why);
        } else {
          NODELET_ERROR_THROTTLE(10, "visual_hull: %s at %.3f: %s; background frame dropped", params_.cameras[c].c_str(),
                                 stamp.toSec(), why.c_str());
          reporter_.dropped(stamp);
        }
        return;
      }
    }
    if (background_count_ < params_.background_frames) {
      for (std::size_t c = 0; c < n; ++c) bg_frames_[c].push_back(frames[c]);
      if (++background_count_ == params_.background_frames) {
        for (std::size_t c = 0; c < n; ++c) {
          backgrounds_[c] = median(bg_frames_[c]);
          bg_frames_[c].clear();
        }
        NODELET_INFO("visual_hull: background model from %d frames ready", background_count_);
      }
      reporter_.dropped(stamp);  // background frames carry no object
      return;
    }
    std::vector<fiv::completion::CalibratedCamera> cams(n);
    std::vector<cv::Mat> masks(n);
    for (std::size_t c = 0; c < n; ++c) {
      const sensor_msgs::CameraInfoConstPtr& info = infos_[c];
      if (!info || info->K[0] <= 0 || static_cast<int>(info->width) != frames[c].cols || static_cast<int>(info->height) != frames[c].rows) {
        fail(stamp, "camera_info", params_.cameras[c] + " camera_info missing, uncalibrated or of another size than its image");
        return;
      }
      fiv::completion::CalibratedCamera& cam = cams[c];
      cam.width = frames[c].cols;
      cam.height = frames[c].rows;
      for (int i = 0; i < 9; ++i) cam.K(i / 3, i % 3) = info->K[i];
      cam.distortion = cv::Mat(1, static_cast<int>(info->D.size()), CV_64F);
      for (std::size_t i = 0; i < info->D.size(); ++i) cam.distortion.at<double>(0, static_cast<int>(i)) = info->D[i];
      try {
        const geometry_msgs::TransformStamped T = tf_buffer_->lookupTransform(info->header.frame_id, params_.world_frame, ros::Time(0));
        const auto& q = T.transform.rotation;
        const Eigen::Matrix3d R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).toRotationMatrix();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) cam.R(i, j) = R(i, j);
        cam.t = cv::Vec3d(T.transform.translation.x, T.transform.translation.y, T.transform.translation.z);
      } catch (const tf2::TransformException& e) {
        fail(stamp, "tf", "no transform " + params_.world_frame + " -> " + info->header.frame_id + ": " + e.what());
        return;
      }
      masks[c] = fiv::completion::subtractBackground(backgrounds_[c], frames[c], params_.threshold, params_.morph_px, params_.min_area);
    }
    // Empty silhouettes: in every camera = no object (the scene is empty: an empty mesh, the
    // shape and the velocity history forgotten); in some = a segmentation fault of those cameras
    // (the hull would be carved to nothing): an error, the previous shape kept.
    std::string empty_names;
    std::size_t empty_count = 0;
    for (std::size_t c = 0; c < n; ++c)
      if (cv::countNonZero(masks[c]) == 0) {
        empty_names += (empty_count++ ? ", " : "") + params_.cameras[c];
      }
    if (empty_count == n) {
      NODELET_INFO_THROTTLE(10, "visual_hull: frame %.3f: no foreground in any camera: no object, empty mesh", stamp.toSec());
      reporter_.dropped(stamp);
      last_mesh_.reset();
#ifdef FIV_HAVE_HULL_VELOCITY
      have_prev_ = false;
#endif
      publishEmpty(stamp);
      return;
    }
    if (empty_count > 0) {
      fail(stamp, "silhouette", "empty silhouette in " + empty_names + " (" + std::to_string(empty_count) + " of " +
                                    std::to_string(n) + " cameras)");
      return;
    }
    Eigen::Vector3f lo = cams[0].centre().cast<float>(), hi = lo;
    for (const auto& c : cams) { lo = lo.cwiseMin(c.centre().cast<float>()); hi = hi.cwiseMax(c.centre().cast<float>()); }
    fiv::completion::VisualHullParams coarse;
    coarse.min_corner = Eigen::Vector3f(lo.x(), lo.y(), static_cast<float>(params_.floor_z));
    coarse.max_corner = Eigen::Vector3f(hi.x(), hi.y(), hi.z() + 0.2f);
    coarse.voxel_size = static_cast<float>(params_.coarse_voxel_size);
    coarse.smoothing_passes = 0;
    coarse.keep_largest = true;
    coarse.max_misses = params_.max_misses;
    const fiv::completion::VisualHullResult c0 = fiv::completion::visualHull(cams, masks, coarse);
    if (!c0.error.empty()) {
      fail(stamp, "hull", "coarse hull: " + c0.error);
      return;
    }
    fiv::completion::VisualHullParams fine = coarse;
    fiv::boundingBox(c0.mesh, &fine.min_corner, &fine.max_corner);
    fine.min_corner.array() -= static_cast<float>(params_.margin);
    fine.max_corner.array() += static_cast<float>(params_.margin);
    fine.min_corner.z() = std::max(fine.min_corner.z(), static_cast<float>(params_.floor_z));
    fine.voxel_size = static_cast<float>(params_.voxel_size);
    fine.smoothing_passes = 1;
    fiv::completion::VisualHullResult r = fiv::completion::visualHull(cams, masks, fine);
    if (!r.error.empty()) {
      fail(stamp, "hull", "hull: " + r.error);
      return;
    }
    r.mesh.velocities.assign(r.mesh.numVertices(), Eigen::Vector3f::Zero());
    r.mesh.visible.assign(r.mesh.numVertices(), 1);
    estimateVelocities(stamp, cams, frames, masks, &r);
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = params_.world_frame;
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    fiv::meshToMsg(r.mesh, msg.get());
    msg->header = h;
    pub_mesh_.publish(msg);
    last_mesh_ = msg;
    if (pub_markers_.getNumSubscribers() > 0) {
      visualization_msgs::MarkerArray arr;
      visualization_msgs::Marker m, arrows;
      fiv::meshToMarker(r.mesh, fiv::MeshColoring::kVisibility, 1, 1, 1, 0.9f, 1.f, &m);
      m.header = h;
      m.ns = "visual_hull";
      m.id = 0;
      fiv::velocitiesToMarker(r.mesh, params_.marker_stride, static_cast<float>(params_.marker_scale), &arrows);
      arrows.header = h;
      arrows.ns = "object_velocity";
      arrows.id = 1;
      arr.markers.push_back(m);
      arr.markers.push_back(arrows);
      pub_markers_.publish(arr);
    }
    reporter_.done(stamp);
  }

  // A frame after the background period that gives no hull (bad input): an error naming the
  // reason (throttled per kind of fault, so a new kind is always logged), counted as dropped;
  // the previous shape is kept (the last hull, republished with this stamp and its velocities,
  // visible = 0: nothing measured) while it is at most max_hold_gap old, else an empty mesh. The
  // velocity history stays with the last good frame.
  void fail(const ros::Time& stamp, const std::string& kind, const std::string& why) {
    reporter_.dropped(stamp);
    const double age = last_mesh_ ? (stamp - last_mesh_->header.stamp).toSec() : -1.0;
    const bool hold = last_mesh_ && age > 0 && age <= params_.max_hold_gap;
    const ros::WallTime now = ros::WallTime::now();
    auto last = last_error_log_.find(kind);
    if (last == last_error_log_.end() || (now - last->second).toSec() >= 10.0) {
      last_error_log_[kind] = now;
      NODELET_ERROR("visual_hull: frame %.3f: %s; %s", stamp.toSec(), why.c_str(),
                    hold ? "previous shape kept" : "empty mesh published (no previous shape within max_hold_gap)");
    }
    if (!hold) {
      publishEmpty(stamp);
      return;
    }
    auto msg = boost::make_shared<fluid_in_video::Mesh>(*last_mesh_);
    msg->header.stamp = stamp;
    msg->visible.assign(msg->positions.size() / 3, 0);
    pub_mesh_.publish(msg);
  }

  // One output per frame after the background period, also when a frame is dropped: an empty
  // mesh says "no object this frame" (the reason is in the log), so the fluid, the compositor
  // and a lockstep player never wait for a message that will not come.
  void publishEmpty(const ros::Time& stamp) {
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    msg->header.stamp = stamp;
    msg->header.frame_id = params_.world_frame;
    pub_mesh_.publish(msg);
  }

  // Velocities of this frame's hull from the previous frame (flow this -> previous, dt < 0).
  void estimateVelocities(const ros::Time& stamp, const std::vector<fiv::completion::CalibratedCamera>& cams,
                          const std::vector<cv::Mat>& frames, const std::vector<cv::Mat>& masks,
                          fiv::completion::VisualHullResult* r) {
    if (!params_.estimate_velocities) return;
#ifdef FIV_HAVE_HULL_VELOCITY
    const double dt = have_prev_ ? (prev_stamp_ - stamp).toSec() : 0.0;
    if (!have_prev_ || !(dt < 0) || -dt > params_.max_velocity_gap) {
      NODELET_INFO_THROTTLE(10, "visual_hull: frame %.3f: no previous frame within %.2f s: zero velocities", stamp.toSec(),
                            params_.max_velocity_gap);
    } else {
      const fiv::completion::HullVelocityResult v = fiv::completion::hullVelocities(
          r->mesh, prev_occupancy_, cams, frames, prev_frames_, masks, prev_masks_, dt, hull_velocity_params_);
      if (!v.error.empty()) {
        NODELET_ERROR_THROTTLE(10, "visual_hull: frame %.3f: velocities not estimated: %s", stamp.toSec(), v.error.c_str());
      } else {
        r->mesh.velocities = v.velocities;
        r->mesh.visible = v.measured;
        if (!v.note.empty()) NODELET_WARN_THROTTLE(10, "visual_hull: frame %.3f: %s", stamp.toSec(), v.note.c_str());
        NODELET_DEBUG("visual_hull: %.3f: %zu of %zu vertices measured, %.0f ms", stamp.toSec(), v.measured_vertices,
                      r->mesh.numVertices(), v.ms_total);
      }
    }
    have_prev_ = true;
    prev_stamp_ = stamp;
    prev_frames_ = frames;
    prev_masks_ = masks;
    prev_occupancy_ = r->occupancy;
#else
    (void)cams; (void)frames; (void)masks; (void)r;
    NODELET_WARN_ONCE("visual_hull: built without the flow stage: velocities are zero");
    (void)stamp;
#endif
  }

#ifdef FIV_HAVE_HULL_VELOCITY
  fiv::completion::HullVelocityParams hull_velocity_params_;
  bool have_prev_ = false;
  ros::Time prev_stamp_;
  std::vector<cv::Mat> prev_frames_, prev_masks_;
  fiv::VoxelGrid prev_occupancy_;
#endif
  VisualHullNodeParams params_;
  fiv::StageReporter reporter_;
  fluid_in_video::MeshConstPtr last_mesh_;                // last hull published (stamp = its frame's)
  std::map<std::string, ros::WallTime> last_error_log_;   // per kind of fault, for throttling
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher pub_mesh_, pub_markers_;
  std::vector<ros::Subscriber> info_subs_, image_subs_;
  std::vector<sensor_msgs::CameraInfoConstPtr> infos_;
  std::vector<cv::Mat> backgrounds_;
  std::vector<std::vector<cv::Mat>> bg_frames_;
  int background_count_ = 0;
  std::map<ros::Time, std::vector<sensor_msgs::ImageConstPtr>> pending_;
  std::mutex mutex_;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::VisualHullNodelet, nodelet::Nodelet)
