// fluid_in_video/completion: carries messages to and from the completion stage
// (fluid_in_video/completion/completion_stage.h: surface and velocity completion, shape
// prediction, the restart on stamp gaps live there).
//
// Subscribes (exact-time per stereo pair), the geometry by ~input:
//   scene_flow (default): scene_flow    Mesh: visible mesh, normals, velocities, visible = measured
//   visible_mesh:         visible_mesh  Mesh with normals (no velocities)
//   points:               points        PointCloud2 x y z normal_x normal_y normal_z (NaN points left out)
//   and left/mask, right/mask (mono8), stereo/left/camera_info, stereo/right/camera_info;
//   implicit:             ~implicit_topic   fluid_in_video/VoxelGrid (indicator or signed distance) alone.
// Publishes, stamp and frame of the input, one per input frame:
//   object_mesh          Mesh: closed, outward, every vertex with a velocity, visible flags; empty
//                            when the frame could not be completed ("no object this frame", logged)
//   markers/completion   MarkerArray (mesh + velocity arrows), only while someone subscribes
//   stats                StageStats ("completion")
// Parameters: config/completion.yaml.
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/newest_frame.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fiv_ros/stereo_messages.h"
#include "fluid_in_video/completion/completion_stage.h"

#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <memory>
#include <mutex>

namespace fiv {

class CompletionNodelet : public nodelet::Nodelet {
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using MeshPolicy = message_filters::sync_policies::ExactTime<fluid_in_video::Mesh, Image, Image, Info, Info>;
  using CloudPolicy = message_filters::sync_policies::ExactTime<sensor_msgs::PointCloud2, Image, Image, Info, Info>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    completion::CompletionStageParams params;
    if (!(stage_ = makeStage<completion::CompletionStage>(pnh, getName(), "completion", &params, &options_))) return;
    front_.init(nh, pnh, getName(), "completion");
    newest_.init(nh, &front_, &mutex_);
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("object_mesh", 5);
    pub_markers_ = nh.advertise<visualization_msgs::MarkerArray>("markers/completion", 2);
    if (options_.input == "implicit") {
      sub_field_ = nh.subscribe(options_.implicit_topic, 5, &CompletionNodelet::fieldCallback, this);
      NODELET_INFO("completion: input implicit (%s)", sub_field_.getTopic().c_str());
      return;
    }
    // Offline above the lockstep's frames in flight (pipeline.launch max_in_flight): while the stage
    // runs a frame in its callback, the later frames' messages wait in these queues.
    const uint32_t q = newest_.queueSize(10);
    sub_left_mask_.subscribe(nh, "left/mask", q);
    sub_right_mask_.subscribe(nh, "right/mask", q);
    sub_left_info_.subscribe(nh, "stereo/left/camera_info", q);
    sub_right_info_.subscribe(nh, "stereo/right/camera_info", q);
    const auto count = [this](const auto&) { ++received_; };
    if (options_.input == "points") {
      sub_cloud_.subscribe(nh, "points", q);
      sub_cloud_.registerCallback(boost::function<void(const sensor_msgs::PointCloud2ConstPtr&)>(count));
      cloud_sync_ = std::make_unique<message_filters::Synchronizer<CloudPolicy>>(
          CloudPolicy(options_.queue_size), sub_cloud_, sub_left_mask_, sub_right_mask_, sub_left_info_, sub_right_info_);
      cloud_sync_->registerCallback(&CompletionNodelet::cloudCallback, this);
    } else {
      sub_mesh_.subscribe(nh, options_.input == "scene_flow" ? "scene_flow" : "visible_mesh", q);
      sub_mesh_.registerCallback(boost::function<void(const fluid_in_video::MeshConstPtr&)>(count));
      mesh_sync_ = std::make_unique<message_filters::Synchronizer<MeshPolicy>>(
          MeshPolicy(options_.queue_size), sub_mesh_, sub_left_mask_, sub_right_mask_, sub_left_info_, sub_right_info_);
      mesh_sync_->registerCallback(&CompletionNodelet::meshCallback, this);
    }
    watchdog_ = nh.createWallTimer(ros::WallDuration(5.0), &CompletionNodelet::watchdogCb, this);
    NODELET_INFO("completion: input %s, grid %d, prediction %s, carving %s, volume preservation %s",
                 options_.input.c_str(), params.core.poisson.resolution, params.core.use_prediction ? "on" : "off",
                 params.core.carve ? "on" : "off", params.core.preserve_volume ? "on" : "off");
  }

  // Geometry that never finds its masks / camera_info (other stamps, a missing topic) would
  // vanish in the synchroniser without a word.
  void watchdogCb(const ros::WallTimerEvent&) {
    const long unmatched = static_cast<long>(received_) - static_cast<long>(synced_);
    if (unmatched > options_.queue_size + 2)
      NODELET_WARN_THROTTLE(30, "completion: %ld geometry messages without matching masks / camera_info (exact stamps) "
                                "so far: check left/mask, right/mask and stereo/*/camera_info", unmatched);
  }

  void meshCallback(const fluid_in_video::MeshConstPtr& mesh, const sensor_msgs::ImageConstPtr& lm,
                    const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                    const sensor_msgs::CameraInfoConstPtr& ri) {
    ++synced_;
    newest_.submit(mesh->header.stamp, [=] { meshFrame(mesh, lm, rm, li, ri); });
  }

  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& cloud, const sensor_msgs::ImageConstPtr& lm,
                     const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                     const sensor_msgs::CameraInfoConstPtr& ri) {
    ++synced_;
    newest_.submit(cloud->header.stamp, [=] { cloudFrame(cloud, lm, rm, li, ri); });
  }

  void meshFrame(const fluid_in_video::MeshConstPtr& mesh, const sensor_msgs::ImageConstPtr& lm,
                 const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                 const sensor_msgs::CameraInfoConstPtr& ri) {
    completion::CompletionInput in;
    std::string why;
    if (!msgToMesh(*mesh, &in.geometry, &why)) in.error = "invalid geometry mesh: " + why;
    process(mesh->header, &in, lm, rm, li, ri);
  }

  void cloudFrame(const sensor_msgs::PointCloud2ConstPtr& cloud, const sensor_msgs::ImageConstPtr& lm,
                  const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                  const sensor_msgs::CameraInfoConstPtr& ri) {
    completion::CompletionInput in;
    CloudRead read;
    std::string why;
    if (!pointCloudToOrientedPoints(*cloud, &in.points.points, &in.points.normals, &read, &why)) in.error = why;
    if (read.nan_points + read.nan_normals > 0) {
      const std::size_t kept = in.points.size();
      const char* kind = kept == 0 ? "all" : read.nan_points && read.nan_normals ? "points and normals"
                                           : read.nan_points ? "points" : "normals";
      char line[256];
      std::snprintf(line, sizeof(line), "frame %.3f: points has %zu of %zu points with NaN/Inf coordinates and %zu "
                    "with a NaN/Inf or zero normal (NaN %s): left out, %zu kept", cloud->header.stamp.toSec(),
                    read.nan_points, kept + read.nan_points + read.nan_normals, read.nan_normals, kind, kept);
      front_.warn(line, true);
    }
    process(cloud->header, &in, lm, rm, li, ri);
  }

  void process(const std_msgs::Header& header, completion::CompletionInput* in, const sensor_msgs::ImageConstPtr& lm,
               const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
               const sensor_msgs::CameraInfoConstPtr& ri) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    std::string why;
    if (!cameraInfoToStereoCamera(*li, *ri, &in->camera, &why)) {
      front_.drop(header.stamp, "camera_info unusable: " + why);
      return publish(header, Mesh());
    }
    in->stamp = header.stamp.toSec();
    // A mask that cannot be read is left empty (no carving by it): said, not fatal.
    if ((in->left_mask = imageToMask(lm, &why)).empty()) front_.error("left " + why, true);
    if ((in->right_mask = imageToMask(rm, &why)).empty()) front_.error("right " + why, true);
    const completion::CompletionStageOutput out = stage_->process(*in);
    front_.report(out, header.stamp);
    publish(header, out.mesh);  // empty when dropped: nothing downstream waits for a frame that never comes
  }

  void fieldCallback(const fluid_in_video::VoxelGridConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    VoxelGrid grid;
    std::string why;
    if (!msgToVoxelGrid(*msg, &grid, &why)) {
      front_.drop(msg->header.stamp, "invalid VoxelGrid: " + why);
      return publish(msg->header, Mesh());
    }
    const completion::CompletionStageOutput out = stage_->processField(grid, msg->header.stamp.toSec());
    front_.report(out, msg->header.stamp);
    publish(msg->header, out.mesh);
  }

  void publish(std_msgs::Header h, const Mesh& mesh) {
    if (h.frame_id.empty()) h.frame_id = "stereo_left_optical";
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    meshToMsg(mesh, msg.get());
    msg->header = h;
    pub_mesh_.publish(msg);
    if (mesh.empty() || pub_markers_.getNumSubscribers() == 0) return;
    pub_markers_.publish(objectMarkers(mesh, h, "object_mesh", options_.marker_stride,
                                       static_cast<float>(options_.marker_scale)));
  }

  std::mutex mutex_;
  CompletionNodeOptions options_;
  std::unique_ptr<completion::CompletionStage> stage_;
  StageFrontEnd front_;
  ros::Publisher pub_mesh_, pub_markers_;
  ros::Subscriber sub_field_;
  message_filters::Subscriber<fluid_in_video::Mesh> sub_mesh_;
  message_filters::Subscriber<sensor_msgs::PointCloud2> sub_cloud_;
  message_filters::Subscriber<Image> sub_left_mask_, sub_right_mask_;
  message_filters::Subscriber<Info> sub_left_info_, sub_right_info_;
  std::unique_ptr<message_filters::Synchronizer<MeshPolicy>> mesh_sync_;
  std::unique_ptr<message_filters::Synchronizer<CloudPolicy>> cloud_sync_;
  ros::WallTimer watchdog_;
  std::atomic<unsigned long> received_{0}, synced_{0};
  NewestFrame newest_;  // last: its thread stops first
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::CompletionNodelet, nodelet::Nodelet)
