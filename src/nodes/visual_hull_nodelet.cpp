// fluid_in_video/VisualHull: carries messages to and from the visual-hull stage
// (fluid_in_video/completion/visual_hull_stage.h: the per-camera segmentation, its background
// period, the carving, the velocities and the hold policy live there).
//
// Subscribes, for each name in ~cameras, under ~camera_namespace: <name>/image_raw (rgb8 / bgr8 /
// rgba8 / bgra8 / mono8), <name>/camera_info (raw K and D), and tf ~world_frame -> <camera_info frame_id>
// (fiv_make_multicam_bag writes it). A stamp is processed once every camera's image with that
// stamp is in (at most ~max_pending stamps wait).
// Publishes, stamped as the input, one per frame after the background period:
//   object_mesh          Mesh in ~world_frame: closed, normals, velocities, visible = measured; the
//                            previous shape (visible 0) or an empty mesh when the frame was dropped
//   markers/completion   MarkerArray (ns visual_hull + object_velocity), only while someone subscribes
//   stats                StageStats ("visual_hull"); /diagnostics
// Parameters: config/visual_hull.yaml (the stage's keys and VisualHullNodeOptions).
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/completion/visual_hull_stage.h"

#include <fluid_in_video/Mesh.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fiv {

class VisualHullNodelet : public nodelet::Nodelet {
  using Images = std::vector<sensor_msgs::ImageConstPtr>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    completion::VisualHullStageParams params;
    if (!(stage_ = makeStage<completion::VisualHullStage>(pnh, getName(), "visual_hull", &params, &options_))) return;
    front_.init(nh, pnh, getName(), "visual_hull");
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("object_mesh", 5);
    pub_markers_ = nh.advertise<visualization_msgs::MarkerArray>("markers/completion", 2);
    std::string ns = options_.camera_namespace;
    if (!ns.empty() && ns.back() != '/') ns += '/';
    const std::size_t n = params.cameras.size();
    infos_.resize(n);
    for (std::size_t c = 0; c < n; ++c) {
      const std::string name = ns + params.cameras[c];
      info_subs_.push_back(nh.subscribe<sensor_msgs::CameraInfo>(
          name + "/camera_info", 5, [this, c](const sensor_msgs::CameraInfoConstPtr& m) {
            stage_->observeStamp(m->header.stamp.toSec());
            std::lock_guard<std::mutex> lock(mutex_);
            infos_[c] = m;
          }));
      image_subs_.push_back(nh.subscribe<sensor_msgs::Image>(
          name + "/image_raw", 5, [this, c](const sensor_msgs::ImageConstPtr& m) { imageCb(c, m); }));
    }
    NODELET_INFO("visual_hull: %zu cameras, world frame %s, silhouettes %s, %d background frames, voxel %.3f m", n,
                 options_.world_frame.c_str(), params.backend.c_str(), params.background.frames, params.voxel_size);
  }

  void imageCb(std::size_t c, const sensor_msgs::ImageConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    Images& slot = pending_[msg->header.stamp];
    slot.resize(infos_.size());
    slot[c] = msg;
    while (static_cast<int>(pending_.size()) > options_.max_pending) {
      front_.begin();
      front_.drop(pending_.begin()->first, "never got all " + std::to_string(infos_.size()) + " cameras");
      pending_.erase(pending_.begin());
    }
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (std::any_of(it->second.begin(), it->second.end(), [](const sensor_msgs::ImageConstPtr& p) { return !p; })) {
        ++it;
        continue;
      }
      process(it->first, it->second);
      it = pending_.erase(it);
    }
  }

  // camera_info (raw K, D) and tf world -> camera as the stage's camera; false with *why.
  bool camera(std::size_t c, completion::CalibratedCamera* cam, std::string* why) {
    const sensor_msgs::CameraInfoConstPtr& info = infos_[c];
    if (!info || info->K[0] <= 0) {
      *why = "camera_info missing or uncalibrated";
      return false;
    }
    cam->width = static_cast<int>(info->width);
    cam->height = static_cast<int>(info->height);
    for (int i = 0; i < 9; ++i) cam->K(i / 3, i % 3) = info->K[i];
    cam->distortion = cv::Mat(1, static_cast<int>(info->D.size()), CV_64F);
    for (std::size_t i = 0; i < info->D.size(); ++i) cam->distortion.at<double>(0, static_cast<int>(i)) = info->D[i];
    try {
      const geometry_msgs::TransformStamped T =
          tf_buffer_->lookupTransform(info->header.frame_id, options_.world_frame, ros::Time(0));
      const auto& q = T.transform.rotation;
      const Eigen::Matrix3d R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).toRotationMatrix();
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) cam->R(i, j) = R(i, j);
      cam->t = cv::Vec3d(T.transform.translation.x, T.transform.translation.y, T.transform.translation.z);
    } catch (const tf2::TransformException& e) {
      *why = "no transform " + options_.world_frame + " -> " + info->header.frame_id + ": " + e.what();
      return false;
    }
    return true;
  }

  void process(const ros::Time& stamp, const Images& images) {
    front_.begin();
    const std::size_t n = images.size();
    completion::VisualHullInput in;
    in.stamp = stamp.toSec();
    in.images.resize(n);
    in.cameras.resize(n);
    in.errors.resize(n);
    for (std::size_t c = 0; c < n; ++c) {
      std::string why;
      in.images[c] = imageToRgb(images[c], &why);
      if (in.images[c].empty()) in.errors[c] = "image: " + why;
      else if (!camera(c, &in.cameras[c], &why)) in.errors[c] = why;
    }
    const completion::VisualHullOutput out = stage_->process(in);
    if (out.background_period && !out.dropped()) return front_.noOutput(out, stamp, "background frame");
    front_.report(out, stamp);
    if (out.background_period) return;  // background frames carry no object
    // One mesh per frame, also when dropped (the previous shape or empty), so that nothing
    // downstream waits for a frame that will not come.
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = options_.world_frame;
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    meshToMsg(out.mesh, msg.get());
    msg->header = h;
    pub_mesh_.publish(msg);
    if (out.dropped() || out.mesh.empty() || pub_markers_.getNumSubscribers() == 0) return;
    pub_markers_.publish(objectMarkers(out.mesh, h, "visual_hull", options_.marker_stride,
                                       static_cast<float>(options_.marker_scale)));
  }

  VisualHullNodeOptions options_;
  std::unique_ptr<completion::VisualHullStage> stage_;
  StageFrontEnd front_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher pub_mesh_, pub_markers_;
  std::vector<ros::Subscriber> info_subs_, image_subs_;
  std::vector<sensor_msgs::CameraInfoConstPtr> infos_;
  std::map<ros::Time, Images> pending_;
  std::mutex mutex_;  // callbacks of a multi-threaded manager
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::VisualHullNodelet, nodelet::Nodelet)
