// Floor-plane nodelet (gravity): estimates gravity from the background's dominant floor
// plane and publishes it as the gravity-aligned frame fiv_world (z up, origin on the floor below
// the camera) on /tf_static.
//   in:  background/mesh (fluid_in_video/Mesh, latched; the stereo stage's 2.5-D background
//        or any mesh of the static scene), frame = the camera's (stereo_left_optical)
//   out: /tf_static  world_frame -> mesh frame; stats (stage "floor")
// When the tf tree already holds world_frame -> mesh frame (a bag that carries it, e.g.
// bags/walker.bag), nothing is published unless ~override_existing is true; the angle between
// the existing and the estimated up vector is logged. One line says where fiv_world comes from
// (fiv::fluid::decideWorldFrame): the input, the floor plane found, or an ERROR naming the
// missing frame and the launch arguments that give it (~how_to_give). The algorithm is
// fiv::fluid::estimateFloorPlane (fiv_core_fluid_floor); this file converts and publishes.
#include "fluid_in_video/fluid/floor_plane.h"
#include "fluid_in_video/fluid/world_frame.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"
#include "fiv_ros/xmlrpc_params.h"

#include <fluid_in_video/Mesh.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <cmath>
#include <memory>

namespace fiv {

class FloorPlaneNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    // The only place that reads parameters; defaults = FloorPlaneParams (launch/fluid.launch).
    pnh.param<std::string>("world_frame", world_frame_, world_frame_);
    pnh.param("override_existing", override_existing_, override_existing_);
    pnh.param("wait_existing", wait_existing_, wait_existing_);
    pnh.param("how_to_give", how_to_give_, how_to_give_);
    XmlRpc::XmlRpcValue v;
    if (pnh.getParam("down_hint", v) && !fiv::readVec3(v, &params_.down_hint)) {
      NODELET_FATAL("floor: down_hint must be a list of 3 numbers; the node does nothing");
      return;
    }
    pnh.param("max_angle_deg", params_.max_angle_deg, params_.max_angle_deg);
    pnh.param("distance_threshold", params_.distance_threshold, params_.distance_threshold);
    pnh.param("max_iterations", params_.max_iterations, params_.max_iterations);
    pnh.param("max_planes", params_.max_planes, params_.max_planes);
    pnh.param("min_support", params_.min_support, params_.min_support);
    pnh.param("mesh_samples", params_.mesh_samples, params_.mesh_samples);
    const std::string err = params_.validate();
    if (!err.empty()) {
      NODELET_FATAL("floor: bad parameter: %s; the node does nothing", err.c_str());
      return;
    }
    reporter_.init(nh, "floor");
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    sub_ = nh.subscribe("background/mesh", 1, &FloorPlaneNodelet::onMesh, this);
    NODELET_INFO("floor: estimating %s from background/mesh (down hint %.2f %.2f %.2f, override_existing %d)",
                 world_frame_.c_str(), params_.down_hint.x(), params_.down_hint.y(), params_.down_hint.z(),
                 int(override_existing_));
  }

  void onMesh(const fluid_in_video::Mesh::ConstPtr& msg) {
    reporter_.begin();
    const ros::Time stamp = msg->header.stamp;
    fiv::Mesh mesh;
    std::string err;
    if (!fiv::msgToMesh(*msg, &mesh, &err) || mesh.empty()) {
      NODELET_ERROR_THROTTLE(5, "floor: background/mesh ignored: %s", err.empty() ? "empty mesh" : err.c_str());
      reporter_.dropped(stamp);
      return;
    }
    const std::string frame = msg->header.frame_id;
    // Is the frame already on tf (the input's /tf_static)? Waited for in wall time: sim time stands
    // still while the lockstep player waits for this frame.
    const Eigen::Isometry3d* from_input = nullptr;
    Eigen::Isometry3d T_input;
    if (!override_existing_ && !published_) {
      const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(wait_existing_);
      while (!tf_buffer_->canTransform(world_frame_, frame, ros::Time(0)) && ros::WallTime::now() < until)
        ros::WallDuration(0.02).sleep();
      if (tf_buffer_->canTransform(world_frame_, frame, ros::Time(0))) {
        T_input = tf2::transformToEigen(tf_buffer_->lookupTransform(world_frame_, frame, ros::Time(0)));
        from_input = &T_input;
      }
    }
    // The camera must be the mesh frame's origin for camera_facing_only: true for the stereo stage.
    fiv::fluid::WorldFrameParams wp;
    wp.floor = params_;
    wp.world_frame = world_frame_;
    wp.camera_frame = frame;
    wp.how_to_give = how_to_give_;
    const fiv::fluid::WorldFrameDecision d = fiv::fluid::decideWorldFrame(from_input, &mesh, wp);
    if (d.error) {
      NODELET_ERROR("floor: %s", d.line.c_str());
      reporter_.dropped(stamp);
      return;
    }
    NODELET_INFO("floor: %s", d.line.c_str());
    if (d.source == fiv::fluid::WorldFrameDecision::Source::kInput) {
      reporter_.done(stamp);
      return;
    }
    geometry_msgs::TransformStamped t = tf2::eigenToTransform(d.world_from_camera);
    t.header.stamp = stamp;
    t.header.frame_id = world_frame_;
    t.child_frame_id = frame;
    broadcaster_.sendTransform(t);
    published_ = true;
    reporter_.done(stamp);
  }

  std::string world_frame_ = "fiv_world";
  bool override_existing_ = false;  // publish even when world_frame -> mesh frame exists
  double wait_existing_ = 1.0;      // s (wall) to wait for an existing transform before publishing ours
  std::string how_to_give_ = "a fiv_world -> stereo_left_optical transform in the input's /tf_static";
  bool published_ = false;
  fiv::fluid::FloorPlaneParams params_;
  ros::Subscriber sub_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  tf2_ros::StaticTransformBroadcaster broadcaster_;
  fiv::StageReporter reporter_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::FloorPlaneNodelet, nodelet::Nodelet)
