// fluid_in_video/scene_flow: carries messages to and from the partial scene flow stage
// (fluid_in_video/flow/scene_flow_stage.h: optical flow per camera lifted to vertex velocities;
// the backward / forward difference and the sequence gaps live there).
//
// Subscribes (exact-time, one set per stereo pair): stereo/{left,right}/image_rect_color
//   (rgb8 / bgr8 / rgba8 / bgra8 / mono8), stereo/{left,right}/camera_info, {left,right}/mask
//   (mono8), depth (32FC1, m, left), visible_mesh (Mesh).
// Publishes:
//   scene_flow        Mesh: the visible mesh, velocities (m/s), visible = measured, one per pair
//                         (difference forward: when the next pair is in, or ~flush_timeout wall
//                         seconds after the last one, or at shutdown, unmeasured)
//   left/flow, right/flow   32FC2, pixels t -> t+1, stamped t
//   markers/scene_flow          LINE_LIST velocity arrows, only while someone subscribes
//   stats                       StageStats ("scene_flow")
// Parameters: config/scene_flow.yaml; live: config/SceneFlow.cfg.
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/newest_frame.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/flow/scene_flow_stage.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/SceneFlowConfig.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <visualization_msgs/Marker.h>

#include <memory>
#include <mutex>

namespace fiv {

namespace enc = sensor_msgs::image_encodings;

class SceneFlowNodelet : public nodelet::Nodelet {
 public:
  ~SceneFlowNodelet() override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stage_ && stage_->pending() && ros::ok()) publish(stage_->flush("shutdown"));
  }

 private:
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using Params = flow::SceneFlowStageParams;
  using Policy = message_filters::sync_policies::ExactTime<Image, Image, Image, Image, Image, fluid_in_video::Mesh,
                                                           Info, Info>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    Params params;
    if (!(stage_ = makeStage<flow::SceneFlowStage>(pnh, getName(), "scene_flow", &params, &options_))) return;
    front_.init(nh, pnh, getName(), "scene_flow");
    newest_.init(nh, &front_, &mutex_);
    live_.start(pnh, params, &mutex_, stage_.get(), &front_);
    pub_scene_flow_ = nh.advertise<fluid_in_video::Mesh>("scene_flow", 5);
    pub_left_flow_ = nh.advertise<Image>("left/flow", 5);
    pub_right_flow_ = nh.advertise<Image>("right/flow", 5);
    pub_marker_ = nh.advertise<visualization_msgs::Marker>("markers/scene_flow", 2);
    // Offline above the lockstep's frames in flight (pipeline.launch max_in_flight): while the stage
    // runs a frame in its callback, the later frames' messages wait in these queues.
    const uint32_t q = newest_.queueSize(10);
    sub_left_.subscribe(nh, "stereo/left/image_rect_color", q);
    sub_right_.subscribe(nh, "stereo/right/image_rect_color", q);
    sub_left_mask_.subscribe(nh, "left/mask", q);
    sub_right_mask_.subscribe(nh, "right/mask", q);
    sub_depth_.subscribe(nh, "depth", q);
    sub_mesh_.subscribe(nh, "visible_mesh", q);
    sub_left_info_.subscribe(nh, "stereo/left/camera_info", q);
    sub_right_info_.subscribe(nh, "stereo/right/camera_info", q);
    sync_ = std::make_unique<message_filters::Synchronizer<Policy>>(
        Policy(options_.queue_size), sub_left_, sub_right_, sub_left_mask_, sub_right_mask_, sub_depth_, sub_mesh_,
        sub_left_info_, sub_right_info_);
    sync_->registerCallback(&SceneFlowNodelet::callback, this);
    if (params.difference == "forward")
      flush_timer_ = nh.createWallTimer(ros::WallDuration(options_.flush_timeout), &SceneFlowNodelet::flushCb, this,
                                        /*oneshot=*/true, /*autostart=*/false);
    NODELET_INFO("scene_flow: flow %s, mask_mode %s, %s difference", params.flow.method.c_str(),
                 params.flow.mask_mode.c_str(), params.difference.c_str());
  }

  // 8-bit colour as RGB, or mono8 as it is.
  static cv::Mat toImage(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
    if (msg->encoding != enc::MONO8) return imageToRgb(msg, why);
    return cv_bridge::toCvShare(msg)->image;
  }

  void callback(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right,
                const sensor_msgs::ImageConstPtr& left_mask, const sensor_msgs::ImageConstPtr& right_mask,
                const sensor_msgs::ImageConstPtr& depth, const fluid_in_video::MeshConstPtr& mesh,
                const sensor_msgs::CameraInfoConstPtr& left_info, const sensor_msgs::CameraInfoConstPtr& right_info) {
    newest_.submit(mesh->header.stamp,
                   [=] { process(left, right, left_mask, right_mask, depth, mesh, left_info, right_info); });
  }

  void process(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right,
               const sensor_msgs::ImageConstPtr& left_mask, const sensor_msgs::ImageConstPtr& right_mask,
               const sensor_msgs::ImageConstPtr& depth, const fluid_in_video::MeshConstPtr& mesh,
               const sensor_msgs::CameraInfoConstPtr& left_info, const sensor_msgs::CameraInfoConstPtr& right_info) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    const ros::Time stamp = mesh->header.stamp;
    flow::SceneFlowInput in;
    in.stamp = stamp.toSec();
    std::string why;
    if (!msgToMesh(*mesh, &in.mesh, &why)) return front_.drop(stamp, "invalid visible_mesh: " + why);
    frame_id_ = mesh->header.frame_id.empty() ? "stereo_left_optical" : mesh->header.frame_id;
    // An unusable input still gives its mesh, unmeasured (the stage says why).
    if (!cameraInfoToStereoCamera(*left_info, *right_info, &in.camera, &why) ||
        (in.left = toImage(left, &why)).empty() || (in.right = toImage(right, &why)).empty() ||
        (in.left_mask = imageToMask(left_mask, &why)).empty() ||
        (in.right_mask = imageToMask(right_mask, &why)).empty() || (in.depth = imageToFloat(depth, &why)).empty())
      in.error = why;
    const flow::SceneFlowOutput out = stage_->process(in);
    publish(out);
    front_.report(out, stamp);
    if (flush_timer_.isValid()) {
      flush_timer_.stop();
      flush_timer_.setPeriod(ros::WallDuration(options_.flush_timeout));
      flush_timer_.start();
    }
  }

  void flushCb(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stage_->pending()) return;
    NODELET_INFO("scene_flow: no pair for %.1f s: the last frame is flushed unmeasured", options_.flush_timeout);
    publish(stage_->flush("flush timeout"));
  }

  void publish(const flow::SceneFlowOutput& out) {
    if (!out.emitted) return;
    std_msgs::Header h;
    h.stamp.fromSec(out.stamp);
    h.frame_id = frame_id_;
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    meshToMsg(out.mesh, msg.get());
    msg->header = h;
    pub_scene_flow_.publish(msg);
    std_msgs::Header fh = h;
    fh.stamp.fromSec(out.flow_stamp);
    fh.frame_id = "stereo_left_optical";
    if (!out.left_flow.empty()) pub_left_flow_.publish(cv_bridge::CvImage(fh, enc::TYPE_32FC2, out.left_flow).toImageMsg());
    fh.frame_id = "stereo_right_optical";
    if (!out.right_flow.empty())
      pub_right_flow_.publish(cv_bridge::CvImage(fh, enc::TYPE_32FC2, out.right_flow).toImageMsg());
    if (pub_marker_.getNumSubscribers() == 0) return;
    Mesh measured;
    for (std::size_t i = 0; i < out.mesh.positions.size(); ++i)
      if (out.mesh.visible[i]) {
        measured.positions.push_back(out.mesh.positions[i]);
        measured.velocities.push_back(out.mesh.velocities[i]);
      }
    visualization_msgs::Marker m;
    velocitiesToMarker(measured, options_.marker_stride, static_cast<float>(options_.marker_scale), &m);
    m.header = h;
    m.ns = "scene_flow";
    pub_marker_.publish(m);
  }

  std::mutex mutex_;
  SceneFlowNodeOptions options_;
  std::unique_ptr<flow::SceneFlowStage> stage_;
  StageFrontEnd front_;
  LiveParams<fluid_in_video::SceneFlowConfig, Params> live_;
  std::string frame_id_ = "stereo_left_optical";
  ros::Publisher pub_scene_flow_, pub_left_flow_, pub_right_flow_, pub_marker_;
  message_filters::Subscriber<Image> sub_left_, sub_right_, sub_left_mask_, sub_right_mask_, sub_depth_;
  message_filters::Subscriber<fluid_in_video::Mesh> sub_mesh_;
  message_filters::Subscriber<Info> sub_left_info_, sub_right_info_;
  std::unique_ptr<message_filters::Synchronizer<Policy>> sync_;
  ros::WallTimer flush_timer_;
  NewestFrame newest_;  // last: its thread stops first
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::SceneFlowNodelet, nodelet::Nodelet)
