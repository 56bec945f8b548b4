// fluid_in_video/Fluid (fiv::FluidNodelet): carries messages to and from the fluid stage (paper §5;
// fluid_in_video/fluid/fluid_stage.h: simulation time from stamps, restarts on a bag loop,
// max_frame_sim_time, the static solid from the background, the scene placed in the footage,
// emitter edits and the rejection of bad meshes live there).
//
// Topics relative to the node's namespace (pipeline.launch ns, default fiv).
// Subscribes: object_mesh (Mesh, closed, velocities, any frame with tf to ~world_frame),
//   background/mesh (latched: the static solid; kept and retried before each object mesh
//   until its transform is on tf), fluid/emitters (MarkerArray of EmitterMarkers: marker
//   id i = emitter i, position, orientation x-axis = direction, DELETE = disabled).
// Publishes, one of each per object mesh, stamped with it:
//   fluid/volume    VoxelGrid in ~world_frame: liquid level set or smoke density
//   fluid/surface   Mesh, the liquid surface in ~surface_frame ("" = the object mesh's)
//   markers/fluid   Marker (surface or density cubes), only while someone subscribes
//   stats           StageStats ("fluid"), /diagnostics
// An object mesh without a ~world_frame transform gets empty outputs (no gravity: no fluid),
// counted dropped. ~output_dir: fluid_NNNNNN.vdb (+ .ply of the liquid) per simulated frame.
// Parameters: config/fluid.yaml, config/<preset>.yaml, the scene file; live: config/Fluid.cfg.
#include "fiv_ros/conversions.h"
#include "fiv_ros/emitter_messages.h"
#include "fiv_ros/newest_frame.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fiv_ros/tf_lookup.h"
#include "fluid_in_video/fluid/fluid_stage.h"

#include <fluid_in_video/FluidConfig.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>

namespace fiv {

class FluidNodelet : public nodelet::Nodelet {
  using Params = fluid::FluidStageParams;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    const RosParamSource source(pnh);
    Params params;
    ParamList options;
    describe(&options_, &options);
    std::string err = loadFluidStageParams(source, &params);  // the preset first, then the keys, then the scene
    if (err.empty()) err = options.load(source);
    if (err.empty()) stage_ = std::make_unique<fluid::FluidStage>(params);
    if (err.empty() && !stage_->ok()) err = stage_->error();
    if (!err.empty()) {
      NODELET_FATAL("fluid: invalid parameter or scene: %s; not starting", err.c_str());
      return;
    }
    if (!options_.output_dir.empty()) std::filesystem::create_directories(options_.output_dir);
    NODELET_INFO("fluid: %s", stage_->summary().c_str());
    front_.init(nh, pnh, getName(), "fluid");
    newest_.init(nh, &front_, &mutex_);
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_);
    live_.start(pnh, params, &mutex_, stage_.get(), &front_);
    pub_volume_ = nh.advertise<fluid_in_video::VoxelGrid>("fluid/volume", 5);
    pub_surface_ = nh.advertise<fluid_in_video::Mesh>("fluid/surface", 5);
    pub_marker_ = nh.advertise<visualization_msgs::Marker>("markers/fluid", 5);
    sub_background_ = nh.subscribe("background/mesh", 1, &FluidNodelet::onBackground, this);
    sub_object_ = nh.subscribe<fluid_in_video::Mesh>(
        "object_mesh", newest_.queueSize(options_.queue_size),
        [this](const fluid_in_video::Mesh::ConstPtr& m) { newest_.submit(m->header.stamp, [this, m] { onObject(m); }); });
    sub_emitters_ = nh.subscribe("fluid/emitters", 10, &FluidNodelet::onEmitters, this);
  }

  const std::string& world() const { return stage_->params().world_frame; }

  // world <- frame (fiv_world is static: the latest transform is the stamp's). The wait is only
  // until the transform has been missing once: a bag without it costs nothing per frame.
  bool lookup(const std::string& frame, Eigen::Isometry3d* T, std::string* why) {
    if (frame.empty() || frame == world()) return lookupPose(tf_, world(), frame, ros::Time(0), 0.0, T, why);
    world_missing_ = !lookupPose(tf_, world(), frame, ros::Time(0), world_missing_ ? 0.0 : options_.tf_timeout, T, why);
    return !world_missing_;
  }

  void onBackground(const fluid_in_video::Mesh::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    background_msg_ = msg;
    background_.reset();
    applyBackground(true);
  }

  // fiv_world may be estimated from this very mesh (fluid_in_video/FloorPlaneNodelet publishes
  // later than tf_timeout): then it waits and is retried before every object mesh.
  void applyBackground(bool first_try) {
    if (!first_try && !tf_.canTransform(world(), background_msg_->header.frame_id, ros::Time(0))) return;
    auto g = std::make_shared<BackgroundGeometry>();
    g->stamp = background_msg_->header.stamp.toSec();
    std::string why;
    if (!msgToMesh(*background_msg_, &g->mesh, &why)) {
      background_msg_.reset();
      return front_.error("background/mesh ignored: " + why);
    }
    if (!lookup(background_msg_->header.frame_id, &world_from_background_, &why)) {
      if (first_try) front_.info("background/mesh waits for its transform (retried before each object mesh): " + why);
      return;
    }
    if (!first_try) front_.info("background/mesh: its transform is on tf now");
    background_ = g;
    background_msg_.reset();
  }

  void onObject(const fluid_in_video::Mesh::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    if (background_msg_) applyBackground(false);
    fluid::FluidInput in;
    std::string why;
    if (!lookup(msg->header.frame_id, &in.world_from_object, &why)) {  // no gravity: no fluid this frame
      front_.drop(msg->header.stamp, why + " (no fluid)");
      return publish(fluid::FluidOutput(), msg->header);
    }
    in.stamp = msg->header.stamp.toSec();
    if (!msgToMesh(*msg, &in.object, &why)) in.error = why;
    in.background = background_;
    in.world_from_background = world_from_background_;
    in.want_surface = pub_surface_.getNumSubscribers() > 0 || pub_marker_.getNumSubscribers() > 0;
    const fluid::FluidOutput out = stage_->process(in);
    front_.report(out, msg->header.stamp);
    publish(out, msg->header);
    if (options_.output_dir.empty() || !stage_->placed()) return;
    char name[32];
    std::snprintf(name, sizeof(name), "/fluid_%06d", frame_index_++);
    const std::string e = stage_->writeFrame(options_.output_dir + name);
    if (!e.empty()) front_.error("export failed: " + e, true);
  }

  void publish(const fluid::FluidOutput& out, const std_msgs::Header& object) {
    std_msgs::Header h;
    h.stamp = object.stamp;
    h.frame_id = world();
    auto volume = boost::make_shared<fluid_in_video::VoxelGrid>();
    voxelGridToMsg(out.volume.data.empty() ? stage_->emptyVolume() : out.volume, volume.get());
    volume->header = h;
    pub_volume_.publish(volume);
    auto mesh = boost::make_shared<fluid_in_video::Mesh>();
    mesh->header = h;
    mesh->header.frame_id = options_.surface_frame.empty() ? object.frame_id : options_.surface_frame;
    if (mesh->header.frame_id.empty() || !out.have_object_pose) mesh->header.frame_id = world();
    const Mesh surface = mesh->header.frame_id == world() ? out.surface : fluid::surfaceInObjectFrame(out);
    meshToMsg(surface, mesh.get());
    pub_surface_.publish(mesh);
    if (!stage_->placed() || pub_marker_.getNumSubscribers() == 0) return;
    visualization_msgs::Marker mk;
    if (stage_->params().fluid.kind == fluid::FluidKind::kLiquid) {
      meshToMarker(surface, MeshColoring::kUniform, 0.2f, 0.45f, 0.95f, 0.7f, 1.f, &mk);
      mk.header = mesh->header;
    } else {
      densityToMarker(out.volume, 0.05f, &mk);
      mk.header = h;
    }
    mk.ns = "fluid";
    pub_marker_.publish(mk);
  }

  // Live emitter edits (authoring), each marker's pose into the world frame; applied at once and
  // kept over a restart. A malformed message changes nothing.
  void onEmitters(const visualization_msgs::MarkerArray::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<fluid::EmitterEdit> edits;
    std::string why;
    for (const auto& m : msg->markers) {
      fluid::EmitterEdit e;
      e.index = m.id;
      e.enabled = m.action != visualization_msgs::Marker::DELETE;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      if (!m.header.frame_id.empty() && !lookup(m.header.frame_id, &T, &why)) break;
      if (!poseToEmitter(m.pose, &e.position, &e.direction)) {
        why = "marker " + std::to_string(m.id) + ": non-finite pose";
        break;
      }
      e.position = T * e.position;
      e.direction = T.rotation() * e.direction;
      edits.push_back(e);
    }
    if (why.empty()) why = stage_->editEmitters(edits);
    if (!why.empty()) front_.error("fluid/emitters edit refused, emitters unchanged: " + why, true);
  }

  std::mutex mutex_;  // callbacks and reconfigure (a multi-threaded manager may run them at once)
  FluidNodeOptions options_;
  std::unique_ptr<fluid::FluidStage> stage_;
  StageFrontEnd front_;
  LiveParams<fluid_in_video::FluidConfig, Params> live_;
  tf2_ros::Buffer tf_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  bool world_missing_ = false;  // the world transform was missing at the last look
  ros::Subscriber sub_object_, sub_background_, sub_emitters_;
  ros::Publisher pub_volume_, pub_surface_, pub_marker_;
  fluid_in_video::Mesh::ConstPtr background_msg_;  // waiting for its transform
  BackgroundGeometryPtr background_;
  Eigen::Isometry3d world_from_background_ = Eigen::Isometry3d::Identity();
  int frame_index_ = 0;
  NewestFrame newest_;  // last: its thread stops first
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::FluidNodelet, nodelet::Nodelet)
