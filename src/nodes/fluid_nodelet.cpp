// Fluid nodelet (paper §5): the reconstructed objects push a simulated liquid or smoke.
//   in:  /fiv/object_mesh (fluid_in_video/Mesh, closed, per-vertex velocities, any frame with tf
//        to fiv_world), /fiv/background/mesh (latched, static solid)
//   out: /fiv/fluid/surface (fluid_in_video/Mesh, liquid surface in the object mesh's frame, i.e.
//        stereo_left_optical; empty for smoke), /fiv/fluid/volume (fluid_in_video/VoxelGrid in
//        fiv_world: level_set or density), /fiv/markers/fluid (visualization_msgs/Marker),
//        /fiv/stats. Exactly one output of each per input object-mesh stamp, stamped with it.
//   in (authoring, optional): /fiv/fluid/emitters (visualization_msgs/MarkerArray from
//        fluid_in_video/EmitterMarkers): marker id i = emitter i, pose.position = position, the
//        orientation's x-axis = direction, action DELETE = disabled; applied to the running solver.
// Simulation time = object-mesh stamp - first stamp; sub-steps by CFL inside the solver. A scene
// placed in the footage (anchor:, pool:, domain: {fit: true}; anchored_scene.h) is resolved at the
// first object mesh from the background's floor and extent and the object's box; until then, and
// for every mesh without a fiv_world transform, the outputs are empty (published at once). All
// algorithms are in fiv_core_fluid; this file converts, transforms and publishes.
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/particle_surface.h"
#include "fluid_in_video/fluid/scene_placement.h"
#include "fluid_in_video/fluid/surface_shell.h"
#include "fiv_ros/xmlrpc_params.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <dynamic_reconfigure/server.h>
#include <fluid_in_video/FluidConfig.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <memory>
#include <mutex>
#include <set>
#include <sys/stat.h>

namespace fluid_in_video {

namespace {

using fiv::fluid::FluidKind;
using fiv::readNum;
using fiv::readVec3;

struct NodeOptions {
  std::string world_frame = "fiv_world";
  std::string surface_frame = "";  // "" = the object mesh's frame (stereo_left_optical)
  std::string output_dir = "";     // .vdb + .ply per frame when set
  double tf_timeout = 0.5;         // s
  int queue_size = 30;             // object meshes buffered (offline runs must see every one)
  bool reset_on_time_jump = true;  // stamps going back by > 1 s (bag loop): restart the simulation
  double background_thickness = 0.3;  // m: an open (2.5-D) background mesh is extruded this far
                                      // away from the camera into a closed solid
  double max_frame_sim_time = 0.0;    // s of simulation per object mesh at most (0 = the whole stamp gap)
};

// Shape from a YAML dict {shape: box, min: [..], max: [..]} | {shape: sphere, centre: [..], radius: r}
// | {shape: mesh, ply: /abs/file.ply} (mesh vertices in the world frame).
std::string readShape(XmlRpc::XmlRpcValue& m, fiv::fluid::Shape* s) {
  const std::string type = m.hasMember("shape") ? static_cast<std::string>(m["shape"]) : std::string("box");
  if (type == "box") {
    s->type = fiv::fluid::ShapeType::kBox;
    if (!m.hasMember("min") || !m.hasMember("max") || !readVec3(m["min"], &s->min_corner) || !readVec3(m["max"], &s->max_corner))
      return "box needs min: [x, y, z] and max: [x, y, z]";
  } else if (type == "sphere") {
    s->type = fiv::fluid::ShapeType::kSphere;
    if (!m.hasMember("centre") || !readVec3(m["centre"], &s->centre)) return "sphere needs centre: [x, y, z]";
    s->radius = readNum(m, "radius", 0.0);
  } else if (type == "mesh") {
    s->type = fiv::fluid::ShapeType::kMesh;
    if (!m.hasMember("ply")) return "mesh shape needs ply: <file>";
    std::string err;
    if (!fiv::readPly(static_cast<std::string>(m["ply"]), &s->mesh, &err)) return "cannot read ply: " + err;
  } else {
    return "unknown shape '" + type + "' (box, sphere, mesh)";
  }
  return s->validate();
}

bool readAnchor(XmlRpc::XmlRpcValue& m, fiv::fluid::Anchor* a, std::string* err) {
  if (!m.hasMember("anchor")) return true;
  const std::string name = static_cast<std::string>(m["anchor"]);
  if (fiv::fluid::parseAnchor(name, a)) return true;
  *err = "anchor '" + name + "' (world, floor, object_top, object_centre, object_bottom)";
  return false;
}

bool readBool(XmlRpc::XmlRpcValue& m, const char* key, bool def) {
  if (!m.hasMember(key) || m[key].getType() != XmlRpc::XmlRpcValue::TypeBoolean) return def;
  return static_cast<bool>(m[key]);
}

// domain: {fit, margin, headroom, max_cells, clip_to_background}; pool: {anchor: floor, depth,
// around: object_path | background, velocity}. Absent maps keep the defaults (no fit, no pool).
bool readPlacement(ros::NodeHandle& pnh, fiv::fluid::AnchoredScene* s, std::string* err) {
  XmlRpc::XmlRpcValue m;
  if (pnh.getParam("domain", m)) {
    if (m.getType() != XmlRpc::XmlRpcValue::TypeStruct) return (*err = "domain must be a map", false);
    s->domain.fit = readBool(m, "fit", true);
    s->domain.margin = readNum(m, "margin", s->domain.margin);
    s->domain.headroom = readNum(m, "headroom", s->domain.headroom);
    s->domain.max_cells = static_cast<long>(readNum(m, "max_cells", double(s->domain.max_cells)));
    s->domain.clip_to_background = readBool(m, "clip_to_background", s->domain.clip_to_background);
  }
  if (pnh.getParam("pool", m)) {
    if (m.getType() != XmlRpc::XmlRpcValue::TypeStruct) return (*err = "pool must be a map", false);
    s->pool.enabled = true;
    if (m.hasMember("anchor") && static_cast<std::string>(m["anchor"]) != "floor")
      return (*err = "pool: anchor must be floor", false);
    s->pool.depth = readNum(m, "depth", s->pool.depth);
    const std::string around = m.hasMember("around") ? static_cast<std::string>(m["around"]) : "object_path";
    if (around != "object_path" && around != "background") return (*err = "pool: around object_path | background", false);
    s->pool.around_background = around == "background";
    if (m.hasMember("velocity") && !readVec3(m["velocity"], &s->pool.velocity)) return (*err = "pool: velocity", false);
  }
  return true;
}

}  // namespace

class FluidNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string err;
    if (!loadParams(pnh, &err)) {
      NODELET_FATAL("fluid: bad parameter: %s; the node does nothing", err.c_str());
      return;
    }
    fiv::fluid::AnchoredScene scene;
    if (!readScene(pnh, &scene, &err)) {
      NODELET_FATAL("fluid: bad scene (domain/pool/volumes/emitters/drains): %s; the node does nothing", err.c_str());
      return;
    }
    fiv::fluid::AnchorParams anchors;
    pnh.param("path_horizon", anchors.path_horizon, anchors.path_horizon);
    pnh.param("anchor_frames", anchors.min_object_frames, anchors.min_object_frames);
    placement_ = fiv::fluid::ScenePlacement(scene, anchors);
    if (!scene.anchored()) {
      if (!buildSolver(&err)) {
        NODELET_FATAL("fluid: %s; the node does nothing", err.c_str());
        return;
      }
    } else {
      NODELET_INFO("fluid: %s, scene placed in the footage at the first object mesh (the background's floor and "
                   "extent, the object's box and path)", params_.kind == FluidKind::kLiquid ? "liquid" : "smoke");
    }
    reporter_.init(nh, "fluid");
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<FluidConfig>>(reconfigure_mutex_, pnh);
    FluidConfig cfg;
    cfg.viscosity = params_.viscosity;
    cfg.flip_ratio = params_.flip_ratio;
    cfg.buoyancy_density = params_.buoyancy_density;
    cfg.buoyancy_temperature = params_.buoyancy_temperature;
    cfg.vorticity = params_.vorticity;
    cfg.density_dissipation = params_.density_dissipation;
    cfg.temperature_dissipation = params_.temperature_dissipation;
    cfg.cfl = params_.cfl;
    cfg.max_substeps = params_.max_substeps;
    cfg.pressure_tolerance = params_.pressure_tolerance;
    cfg.emitters_enabled = true;
    reconfigure_->updateConfig(cfg);
    reconfigure_->setCallback([this](FluidConfig& c, uint32_t) { onReconfigure(c); });

    pub_surface_ = nh.advertise<fluid_in_video::Mesh>("/fiv/fluid/surface", 5);
    pub_volume_ = nh.advertise<fluid_in_video::VoxelGrid>("/fiv/fluid/volume", 5);
    pub_marker_ = nh.advertise<visualization_msgs::Marker>("/fiv/markers/fluid", 5);
    sub_background_ = nh.subscribe("/fiv/background/mesh", 1, &FluidNodelet::onBackground, this);
    sub_object_ = nh.subscribe("/fiv/object_mesh", opt_.queue_size, &FluidNodelet::onObject, this);
    sub_emitters_ = nh.subscribe("/fiv/fluid/emitters", 10, &FluidNodelet::onEmitters, this);
  }

  // Live emitter edits (authoring). Applied at once; kept to re-apply after a restart.
  void onEmitters(const visualization_msgs::MarkerArray::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    last_emitters_ = msg;
    const std::string err = applyEmitters(*msg);
    if (!err.empty()) {
      ++bad_emitter_edits_;
      NODELET_ERROR_THROTTLE(5, "fluid: /fiv/fluid/emitters edit rejected (%u so far), emitters unchanged: %s",
                             bad_emitter_edits_, err.c_str());
      reporter_.dropped(msg->markers.empty() ? ros::Time::now() : msg->markers.front().header.stamp);
    }
  }

  // A malformed message (id out of range, non-finite pose, no tf) changes nothing; an emitter the
  // solver rejects (e.g. moved outside the domain) keeps its state, the others are applied.
  // Empty on success, else the reasons.
  std::string applyEmitters(const visualization_msgs::MarkerArray& msg) {
    if (!solver_) return "no solver";
    const std::size_t n = solver_->emitters().size();
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pose(n);
    std::vector<int> on(n, -1);
    for (const auto& m : msg.markers) {
      if (m.id < 0 || std::size_t(m.id) >= n)
        return "marker id " + std::to_string(m.id) + " but the scene has " + std::to_string(n) + " emitters";
      Eigen::Vector3d p(m.pose.position.x, m.pose.position.y, m.pose.position.z);
      Eigen::Quaterniond q(m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z);
      if (!p.allFinite() || !q.coeffs().allFinite() || !(q.norm() > 1e-9)) return "non-finite or zero pose";
      Eigen::Vector3d d = q.normalized() * Eigen::Vector3d::UnitX();
      if (!m.header.frame_id.empty() && m.header.frame_id != opt_.world_frame) {
        geometry_msgs::TransformStamped tf;
        try {
          tf = tf_buffer_->lookupTransform(opt_.world_frame, m.header.frame_id, ros::Time(0));
        } catch (const tf2::TransformException& ex) {
          return "no transform " + opt_.world_frame + " <- " + m.header.frame_id + ": " + ex.what();
        }
        const Eigen::Isometry3d T = tf2::transformToEigen(tf);
        p = T * p;
        d = T.rotation() * d;
      }
      pose[m.id] = {p, d};
      on[m.id] = m.action == visualization_msgs::Marker::DELETE ? 0 : 1;
    }
    std::string errors;
    for (std::size_t i = 0; i < n; ++i) {
      if (on[i] < 0) continue;  // not in this message: unchanged
      std::string e = solver_->moveEmitter(i, pose[i].first, pose[i].second);
      if (e.empty()) e = solver_->setEmitterEnabled(i, on[i] == 1);
      if (!e.empty()) errors += (errors.empty() ? "" : "; ") + ("emitter " + std::to_string(i) + ": " + e);
    }
    return errors;
  }

  // The only place that reads parameters. Defaults are the C++ defaults (config/fluid.yaml).
  bool loadParams(ros::NodeHandle& pnh, std::string* err) {
    std::string preset;
    pnh.param<std::string>("preset", preset, "water");
    if (preset == "water") params_ = fiv::fluid::waterPreset();
    else if (preset == "honey") params_ = fiv::fluid::honeyPreset();
    else if (preset == "smoke") params_ = fiv::fluid::smokePreset();
    else {
      *err = "preset '" + preset + "' (water, honey, smoke)";
      return false;
    }
    std::string kind;
    pnh.param<std::string>("kind", kind, params_.kind == FluidKind::kLiquid ? "liquid" : "smoke");
    if (kind == "liquid") params_.kind = FluidKind::kLiquid;
    else if (kind == "smoke") params_.kind = FluidKind::kSmoke;
    else {
      *err = "kind '" + kind + "' (liquid, smoke)";
      return false;
    }
    XmlRpc::XmlRpcValue v;
    const auto vec = [&](const char* key, Eigen::Vector3d* out) {
      if (!pnh.getParam(key, v)) return true;
      if (readVec3(v, out)) return true;
      *err = std::string(key) + " must be a list of 3 numbers";
      return false;
    };
    if (!vec("domain_min", &params_.domain_min) || !vec("domain_max", &params_.domain_max) ||
        !vec("gravity", &params_.gravity))
      return false;
    pnh.param("voxel_size", params_.voxel_size, params_.voxel_size);
    pnh.param("open_top", params_.open_top, params_.open_top);
    pnh.param("density", params_.density, params_.density);
    pnh.param("cfl", params_.cfl, params_.cfl);
    pnh.param("max_substeps", params_.max_substeps, params_.max_substeps);
    pnh.param("min_substep", params_.min_substep, params_.min_substep);
    pnh.param("pressure_tolerance", params_.pressure_tolerance, params_.pressure_tolerance);
    pnh.param("pressure_max_iterations", params_.pressure_max_iterations, params_.pressure_max_iterations);
    std::string solver;
    pnh.param<std::string>("pressure_solver", solver, "mgpcg");
    if (solver == "mgpcg") params_.pressure_solver = fiv::fluid::PressureSolver::kMultigrid;
    else if (solver == "icpcg") params_.pressure_solver = fiv::fluid::PressureSolver::kIncompleteCholesky;
    else {
      *err = "pressure_solver '" + solver + "' (mgpcg, icpcg)";
      return false;
    }
    pnh.param("flip_ratio", params_.flip_ratio, params_.flip_ratio);
    pnh.param("viscosity", params_.viscosity, params_.viscosity);
    pnh.param("particles_per_axis", params_.particles_per_axis, params_.particles_per_axis);
    pnh.param("seed_jitter", params_.seed_jitter, params_.seed_jitter);
    pnh.param("density_correction", params_.density_correction, params_.density_correction);
    pnh.param("density_wall_release", params_.density_wall_release, params_.density_wall_release);
    pnh.param("volume_matched_surface", params_.volume_matched_surface, params_.volume_matched_surface);
    pnh.param("max_surface_shift", params_.max_surface_shift, params_.max_surface_shift);
    pnh.param("buoyancy_density", params_.buoyancy_density, params_.buoyancy_density);
    pnh.param("buoyancy_temperature", params_.buoyancy_temperature, params_.buoyancy_temperature);
    pnh.param("ambient_temperature", params_.ambient_temperature, params_.ambient_temperature);
    pnh.param("vorticity", params_.vorticity, params_.vorticity);
    pnh.param("density_dissipation", params_.density_dissipation, params_.density_dissipation);
    pnh.param("temperature_dissipation", params_.temperature_dissipation, params_.temperature_dissipation);
    pnh.param("maccormack", params_.maccormack, params_.maccormack);
    int seed = int(params_.seed);
    pnh.param("seed", seed, seed);
    params_.seed = unsigned(seed);
    pnh.param("world_frame", opt_.world_frame, opt_.world_frame);
    pnh.param("surface_frame", opt_.surface_frame, opt_.surface_frame);
    pnh.param("output_dir", opt_.output_dir, opt_.output_dir);
    pnh.param("tf_timeout", opt_.tf_timeout, opt_.tf_timeout);
    pnh.param("queue_size", opt_.queue_size, opt_.queue_size);
    pnh.param("reset_on_time_jump", opt_.reset_on_time_jump, opt_.reset_on_time_jump);
    pnh.param("background_thickness", opt_.background_thickness, opt_.background_thickness);
    pnh.param("max_frame_sim_time", opt_.max_frame_sim_time, opt_.max_frame_sim_time);
    if (opt_.max_frame_sim_time < 0) {
      *err = "max_frame_sim_time must be >= 0 (0 = off)";
      return false;
    }
    if (opt_.queue_size < 1) {
      *err = "queue_size must be >= 1";
      return false;
    }
    *err = params_.validate();
    if (!err->empty()) return false;
    if (!opt_.output_dir.empty()) ::mkdir(opt_.output_dir.c_str(), 0755);
    return true;
  }

  // volumes: [ {shape: box, min: [..], max: [..], velocity: [..], density, temperature, anchor}, ... ]
  // emitters: [ {position, direction, radius, speed, rate, temperature, start, duration, anchor, follow}, ... ]
  // drains: [ {shape: box|sphere, ..., anchor}, ... ]; domain: {...}, pool: {...} (readPlacement).
  // With an anchor, shape coordinates and emitter positions are offsets from it (anchored_scene.h).
  bool readScene(ros::NodeHandle& pnh, fiv::fluid::AnchoredScene* scene, std::string* err) {
    if (!readPlacement(pnh, scene, err)) return false;
    XmlRpc::XmlRpcValue list;
    if (pnh.getParam("volumes", list)) {
      if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) return (*err = "volumes must be a list", false);
      for (int i = 0; i < list.size(); ++i) {
        fiv::fluid::AnchoredVolume vol;
        *err = readShape(list[i], &vol.volume.shape);
        if (list[i].hasMember("velocity") && !readVec3(list[i]["velocity"], &vol.volume.velocity)) *err = "velocity: [x, y, z]";
        vol.volume.density = readNum(list[i], "density", vol.volume.density);
        vol.volume.temperature = readNum(list[i], "temperature", vol.volume.temperature);
        if (err->empty()) readAnchor(list[i], &vol.anchor, err);
        if (!err->empty()) return (*err = "volumes[" + std::to_string(i) + "]: " + *err, false);
        scene->volumes.push_back(vol);
      }
    }
    if (pnh.getParam("emitters", list)) {
      if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) return (*err = "emitters must be a list", false);
      for (int i = 0; i < list.size(); ++i) {
        fiv::fluid::AnchoredEmitter ae;
        fiv::fluid::Emitter& e = ae.emitter;
        if (list[i].hasMember("position")) readVec3(list[i]["position"], &e.position);
        if (list[i].hasMember("direction")) readVec3(list[i]["direction"], &e.direction);
        e.radius = readNum(list[i], "radius", e.radius);
        e.speed = readNum(list[i], "speed", e.speed);
        e.rate = readNum(list[i], "rate", e.rate);
        e.temperature = readNum(list[i], "temperature", e.temperature);
        e.start = readNum(list[i], "start", e.start);
        e.duration = readNum(list[i], "duration", e.duration);
        ae.follow = readBool(list[i], "follow", false);
        if (!readAnchor(list[i], &ae.anchor, err)) return (*err = "emitters[" + std::to_string(i) + "]: " + *err, false);
        scene->emitters.push_back(ae);
      }
    }
    if (pnh.getParam("drains", list)) {
      if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) return (*err = "drains must be a list", false);
      for (int i = 0; i < list.size(); ++i) {
        fiv::fluid::AnchoredDrain d;
        *err = readShape(list[i], &d.drain.shape);
        if (err->empty()) readAnchor(list[i], &d.anchor, err);
        if (!err->empty()) return (*err = "drains[" + std::to_string(i) + "]: " + *err, false);
        scene->drains.push_back(d);
      }
    }
    *err = scene->validate();
    return err->empty();
  }

  // The solver for the scene as placed now (at init for a scene without anchors, else at the
  // first object mesh): the fitted domain, the volumes and emitters, the background's solid and
  // the live emitter edits. False with the reason (no solver).
  bool buildSolver(std::string* err) {
    *err = placement_.place(params_);
    if (!err->empty()) return false;
    const fiv::fluid::ResolvedScene& r = placement_.resolved();
    auto solver = std::make_unique<fiv::fluid::FluidSolver>(r.params);
    if (!solver->ok()) return (*err = "invalid fluid parameters: " + solver->error(), false);
    *err = fiv::fluid::addScene(r, solver.get());
    if (!err->empty()) return (*err = "bad scene: " + *err, false);
    solver_ = std::move(solver);
    solver_->setEmittersEnabled(emitters_enabled_);
    if (have_background_) {
      const std::string e = solver_->setStaticSolid(background_);
      if (e.empty()) NODELET_INFO("fluid: static solid from /fiv/background/mesh (%zu triangles)", background_.numTriangles());
      else NODELET_ERROR("fluid: /fiv/background/mesh ignored (no static solid but the domain walls): %s", e.c_str());
    }
    if (last_emitters_) applyEmitters(*last_emitters_);  // the edits outlive a bag loop
    const auto& g = solver_->grid();
    NODELET_INFO("fluid: %s, grid %dx%dx%d of %.3f m over [%.2f %.2f %.2f]..[%.2f %.2f %.2f] in %s, %zu particles",
                 params_.kind == FluidKind::kLiquid ? "liquid" : "smoke", g.n.x(), g.n.y(), g.n.z(), g.dx,
                 r.params.domain_min.x(), r.params.domain_min.y(), r.params.domain_min.z(), r.params.domain_max.x(),
                 r.params.domain_max.y(), r.params.domain_max.z(), opt_.world_frame.c_str(),
                 solver_->particlePositions().size());
    if (placement_.scene().anchored()) {
      NODELET_INFO("fluid: %s; anchors: %s", r.summary.c_str(), placement_.anchors().describe().c_str());
      for (const std::string& n : r.notes) NODELET_WARN("fluid: scene placement: %s", n.c_str());
    }
    return true;
  }

  void onReconfigure(FluidConfig& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    fiv::fluid::FluidParams p = params_;
    p.viscosity = c.viscosity;
    p.flip_ratio = c.flip_ratio;
    p.buoyancy_density = c.buoyancy_density;
    p.buoyancy_temperature = c.buoyancy_temperature;
    p.vorticity = c.vorticity;
    p.density_dissipation = c.density_dissipation;
    p.temperature_dissipation = c.temperature_dissipation;
    p.cfl = c.cfl;
    p.max_substeps = c.max_substeps;
    p.pressure_tolerance = c.pressure_tolerance;
    const std::string e = solver_ ? solver_->updateParams(p) : p.validate();  // no solver yet: used when placed
    if (!e.empty()) {
      NODELET_ERROR("fluid: reconfigure rejected: %s", e.c_str());
      return;
    }
    params_ = p;
    emitters_enabled_ = c.emitters_enabled;
    if (solver_) solver_->setEmittersEnabled(emitters_enabled_);
  }

  // Mesh message -> core mesh in the world frame. False with the reason.
  bool toWorld(const fluid_in_video::Mesh& msg, fiv::Mesh* mesh, Eigen::Isometry3d* world_from_mesh, std::string* err,
               bool close_open_surface = false) {
    if (!fiv::msgToMesh(msg, mesh, err)) return false;
    if (close_open_surface && !mesh->empty() && !fiv::analyzeTopology(*mesh).closed()) {
      // The stereo stage's background is a 2.5-D surface in the camera frame: make it a solid.
      *mesh = fiv::fluid::extrudeAwayFromCamera(*mesh, opt_.background_thickness);
      NODELET_INFO("fluid: open background mesh extruded %.2f m away from the camera", opt_.background_thickness);
    }
    const std::string frame = msg.header.frame_id;
    if (frame.empty()) {
      *err = "mesh has an empty header.frame_id";
      return false;
    }
    if (frame == opt_.world_frame) {
      world_from_mesh->setIdentity();
      return true;
    }
    // fiv_world is static (/tf_static): the latest transform is as good as the stamp's. The wait
    // is in wall time (sim time stands still while the lockstep player waits for this frame) and
    // only until the transform has been missing once: a bag without it costs nothing per frame.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(world_missing_ ? 0.0 : opt_.tf_timeout);
    std::string tf_err;
    while (!tf_buffer_->canTransform(opt_.world_frame, frame, ros::Time(0), &tf_err) && ros::WallTime::now() < until)
      ros::WallDuration(0.01).sleep();
    geometry_msgs::TransformStamped tf;
    try {
      tf = tf_buffer_->lookupTransform(opt_.world_frame, frame, ros::Time(0));
      world_missing_ = false;
    } catch (const tf2::TransformException& ex) {
      world_missing_ = true;
      *err = "no transform " + opt_.world_frame + " <- " + frame + ": " + ex.what();
      return false;
    }
    *world_from_mesh = tf2::transformToEigen(tf);
    fiv::transformMesh(world_from_mesh->rotation().cast<float>(), world_from_mesh->translation().cast<float>(), mesh);
    return true;
  }

  void onBackground(const fluid_in_video::Mesh::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_background_.reset();
    applyBackground(msg, true);
  }

  // The latched background arrives once. When its transform is not on tf yet (fiv_world
  // estimated by the floor-plane nodelet from this same mesh: it publishes after its RANSAC and
  // wait_existing, i.e. later than tf_timeout), it is kept and retried before every object mesh
  // instead of being lost (floor_plane_nodelet.test measures the delay).
  void applyBackground(const fluid_in_video::Mesh::ConstPtr& msg, bool first_try) {
    if (!first_try && !tf_buffer_->canTransform(opt_.world_frame, msg->header.frame_id, ros::Time(0))) return;
    fiv::Mesh mesh;
    Eigen::Isometry3d T;
    std::string err;
    if (!toWorld(*msg, &mesh, &T, &err, true)) {
      if (err.rfind("no transform", 0) == 0) {
        if (first_try)  // fiv_world may come from this very mesh (the floor-plane nodelet)
          NODELET_INFO("fluid: /fiv/background/mesh waits for its transform (retried before each object mesh): %s",
                       err.c_str());
        pending_background_ = msg;
        return;
      }
      NODELET_ERROR("fluid: /fiv/background/mesh ignored: %s", err.c_str());
      return;
    }
    if (!first_try) NODELET_INFO("fluid: /fiv/background/mesh transform now on tf");
    const fluid_in_video::Mesh::ConstPtr keep = msg;  // msg may be pending_background_ itself
    pending_background_.reset();
    if (placement_.scene().anchored()) {
      fiv::Mesh camera_mesh;
      if (fiv::msgToMesh(*keep, &camera_mesh, &err)) {
        const std::string why = placement_.setBackground(camera_mesh, T);
        if (!why.empty()) NODELET_WARN("fluid: scene placement: %s", why.c_str());
      }
    }
    background_ = mesh;
    have_background_ = true;
    if (!solver_) return;  // set when the solver is built
    err = solver_->setStaticSolid(mesh);
    if (!err.empty()) {
      NODELET_ERROR("fluid: /fiv/background/mesh ignored (no static solid but the domain walls): %s", err.c_str());
      have_background_ = false;
      return;
    }
    NODELET_INFO("fluid: static solid from /fiv/background/mesh (%zu triangles)", mesh.numTriangles());
  }

  void onObject(const fluid_in_video::Mesh::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    if (pending_background_) applyBackground(pending_background_, false);
    const ros::Time stamp = msg->header.stamp;
    if (!solver_ && !placeScene(*msg)) return;
    if (have_start_ && stamp <= last_stamp_) {
      if (opt_.reset_on_time_jump && stamp + ros::Duration(1.0) < last_stamp_) {
        NODELET_WARN("fluid: object mesh stamps jumped back %.3f s -> %.3f s: restarting the simulation",
                     last_stamp_.toSec(), stamp.toSec());
        restart();
        if (!solver_ && !placeScene(*msg)) return;
      } else {
        NODELET_ERROR_THROTTLE(5, "fluid: object mesh stamp %.6f does not increase (last %.6f): republishing the last state",
                               stamp.toSec(), last_stamp_.toSec());
        publish(*msg, last_world_from_camera_, stamp);
        reporter_.dropped(stamp);
        return;
      }
    }
    if (!have_start_) {
      start_ = stamp;
      have_start_ = true;
      last_t_ = 0.0;
    } else if (opt_.max_frame_sim_time > 0 && (stamp - start_).toSec() - last_t_ > opt_.max_frame_sim_time) {
      // Live: pairs were dropped upstream. Simulating the whole gap would take longer than the
      // gap itself on a slow machine, so the next gap would be longer still; instead this frame
      // advances the fluid by max_frame_sim_time (the fluid runs slower than the video).
      const double gap = (stamp - start_).toSec() - last_t_;
      start_ += ros::Duration(gap - opt_.max_frame_sim_time);
      NODELET_WARN_THROTTLE(10, "fluid: %.3f s since the last object mesh: simulating %.3f s of it (max_frame_sim_time)",
                            gap, opt_.max_frame_sim_time);
    }
    const double t = (stamp - start_).toSec();
    last_t_ = t;
    fiv::Mesh mesh;
    Eigen::Isometry3d world_from_mesh = last_world_from_camera_;
    std::string err;
    bool good = toWorld(*msg, &mesh, &world_from_mesh, &err);
    if (!good && world_missing_) {  // no gravity: no fluid for this frame, said once
      sayOnce(err, true);
      publishEmpty(*msg, stamp);
      reporter_.dropped(stamp);
      return;
    }
    if (good && stamp != anchored_stamp_) placement_.addObject(mesh, stamp.toSec());
    for (const fiv::fluid::FollowedEmitter& f : placement_.follow())
      solver_->moveEmitter(f.index, f.position, solver_->emitters()[f.index].direction);
    if (good) {
      last_world_from_camera_ = world_from_mesh;
      have_camera_tf_ = true;
      err = solver_->addMovingSolidKeyframe(mesh, t);
      good = err.empty();
    }
    if (!good) {
      ++bad_meshes_;
      // The first mesh of each kind of fault is logged at once, repeats throttled.
      const std::string kind = err.substr(0, err.find_first_of("(:0123456789"));
      if (reject_kinds_.insert(kind).second)
        NODELET_ERROR("fluid: object mesh at %.3f s rejected (%u so far), keeping the last valid solid: %s",
                      stamp.toSec(), bad_meshes_, err.c_str());
      else
        NODELET_ERROR_THROTTLE(5, "fluid: object mesh at %.3f s rejected (%u so far), keeping the last valid solid: %s",
                               stamp.toSec(), bad_meshes_, err.c_str());
    }
    const fiv::fluid::StepReport r = solver_->advanceTo(t);
    if (!r.converged)
      NODELET_WARN_THROTTLE(5, "fluid: pressure solve did not converge within %d iterations", params_.pressure_max_iterations);
    NODELET_DEBUG("fluid: t=%.3f s, %d sub-steps (dt %.4f..%.4f s), %d pressure iterations max, %zu particles", t,
                  r.substeps, r.dt_min, r.dt_max, r.pressure_iterations_max, r.particles);
    last_stamp_ = stamp;
    publish(*msg, world_from_mesh, stamp);
    exportFrame();
    if (good) reporter_.done(stamp);
    else reporter_.dropped(stamp);
  }

  void restart() {
    have_start_ = false;
    frame_index_ = 0;
    std::string err;
    if (placement_.scene().anchored()) {  // placed again at the next object mesh
      placement_.reset();
      solver_.reset();
    } else if (!buildSolver(&err)) {
      NODELET_ERROR("fluid: restart failed: %s", err.c_str());
    }
  }

  // No solver yet (a scene placed in the footage): tracks the anchors and builds the solver once
  // they are there. False when this mesh got empty outputs (published here).
  bool placeScene(const fluid_in_video::Mesh& msg) {
    fiv::Mesh mesh;
    Eigen::Isometry3d world_from_mesh;
    std::string why;
    const bool good = toWorld(msg, &mesh, &world_from_mesh, &why);
    if (good) {
      last_world_from_camera_ = world_from_mesh;
      have_camera_tf_ = true;
      placement_.addObject(mesh, msg.header.stamp.toSec());
      anchored_stamp_ = msg.header.stamp;
      if (placement_.ready()) {
        if (buildSolver(&why)) {
          have_start_ = false;  // the simulation starts at this mesh
          return true;
        }
        why = "the scene cannot be placed: " + why;
      } else {
        why = "the scene waits for " + placement_.waitingFor();
      }
    }
    // Before the background has come, fiv_world may still be estimated from it: not a warning yet.
    sayOnce(why, good ? placement_.ready() : (have_background_ || pending_background_ != nullptr));
    publishEmpty(msg, msg.header.stamp);
    if (good) reporter_.done(msg.header.stamp);
    else reporter_.dropped(msg.header.stamp);
    return false;
  }

  // A reason for empty outputs, logged when it changes (warnings) or once (waiting).
  void sayOnce(const std::string& why, bool warn) {
    if (why == last_empty_reason_) return;
    last_empty_reason_ = why;
    if (warn) NODELET_WARN("fluid: no fluid from here on while: %s", why.c_str());
    else NODELET_INFO("fluid: no fluid yet: %s", why.c_str());
  }

  // One output of each kind for this stamp, without fluid (the compositor passes the frame on).
  void publishEmpty(const fluid_in_video::Mesh& in, const ros::Time& stamp) {
    fluid_in_video::Mesh surface;
    surface.header.stamp = stamp;
    surface.header.frame_id = in.header.frame_id.empty() ? opt_.world_frame : in.header.frame_id;
    pub_surface_.publish(surface);
    fiv::VoxelGrid grid;
    grid.voxel_size = float(params_.voxel_size);
    grid.quantity = params_.kind == FluidKind::kLiquid ? "level_set" : "density";
    fluid_in_video::VoxelGrid vol;
    fiv::voxelGridToMsg(grid, &vol);
    vol.header.stamp = stamp;
    vol.header.frame_id = opt_.world_frame;
    pub_volume_.publish(vol);
  }

  void publish(const fluid_in_video::Mesh& in, const Eigen::Isometry3d& world_from_camera, const ros::Time& stamp) {
    // The liquid the compositor renders: the particles' surface (particle_surface.h); smoke: the density.
    std::string serr;
    fiv::VoxelGrid grid = params_.kind == FluidKind::kLiquid
                              ? fiv::fluid::liquidSurfaceLevelSet(*solver_, fiv::fluid::ParticleSurfaceParams(), &serr)
                              : solver_->smokeDensity();
    if (!serr.empty()) {
      NODELET_ERROR_THROTTLE(10, "fluid: particle surface failed (%s); the solver's level set is published", serr.c_str());
      grid = solver_->liquidLevelSet();
    }
    // Surface: in the object mesh's frame (stereo_left_optical) for the compositor.
    fiv::Mesh surface = params_.kind == FluidKind::kLiquid ? fiv::fluid::levelSetSurface(grid) : fiv::Mesh();
    std::string frame = opt_.surface_frame.empty() ? in.header.frame_id : opt_.surface_frame;
    if (frame.empty() || !have_camera_tf_) frame = opt_.world_frame;
    if (frame != opt_.world_frame) {
      const Eigen::Isometry3d cam_from_world = world_from_camera.inverse();
      fiv::transformMesh(cam_from_world.rotation().cast<float>(), cam_from_world.translation().cast<float>(), &surface);
    }
    fluid_in_video::Mesh out;
    fiv::meshToMsg(surface, &out);
    out.header.stamp = stamp;
    out.header.frame_id = frame;
    pub_surface_.publish(out);

    fluid_in_video::VoxelGrid vol;
    fiv::voxelGridToMsg(grid, &vol);
    vol.header.stamp = stamp;
    vol.header.frame_id = opt_.world_frame;
    pub_volume_.publish(vol);

    visualization_msgs::Marker mk;
    if (params_.kind == FluidKind::kLiquid) {
      fiv::meshToMarker(surface, fiv::MeshColoring::kUniform, 0.2f, 0.45f, 0.95f, 0.7f, 1.f, &mk);
      mk.header.frame_id = frame;
    } else {
      mk.type = visualization_msgs::Marker::CUBE_LIST;
      mk.scale.x = mk.scale.y = mk.scale.z = grid.voxel_size;
      mk.pose.orientation.w = 1.0;
      mk.color.r = mk.color.g = mk.color.b = 0.8f;
      mk.color.a = 0.3f;
      for (int k = 0; k < grid.dims.z(); ++k)
        for (int j = 0; j < grid.dims.y(); ++j)
          for (int i = 0; i < grid.dims.x(); ++i) {
            const float d = grid.at(i, j, k);
            if (d < 0.05f) continue;
            const Eigen::Vector3f c = grid.centre(i, j, k);
            geometry_msgs::Point p;
            p.x = c.x(); p.y = c.y(); p.z = c.z();
            mk.points.push_back(p);
            std_msgs::ColorRGBA col;
            col.r = col.g = col.b = 0.85f;
            col.a = std::min(0.8f, 0.2f * d);
            mk.colors.push_back(col);
          }
      mk.header.frame_id = opt_.world_frame;
    }
    mk.header.stamp = stamp;
    mk.ns = "fluid";
    mk.id = 0;
    mk.action = visualization_msgs::Marker::ADD;
    pub_marker_.publish(mk);
  }

  void exportFrame() {
    if (opt_.output_dir.empty()) return;
    char name[64];
    std::snprintf(name, sizeof(name), "/fluid_%06d", frame_index_++);
    const std::string base = opt_.output_dir + name;
    const std::string e = solver_->writeVdb(base + ".vdb");
    if (!e.empty()) NODELET_ERROR_THROTTLE(10, "fluid: export failed: %s", e.c_str());
    if (params_.kind == FluidKind::kLiquid) {
      std::string perr;
      if (!fiv::writePly(base + ".ply", solver_->liquidSurface(), false, &perr))
        NODELET_ERROR_THROTTLE(10, "fluid: %s.ply not written: %s", base.c_str(), perr.c_str());
    }
  }

  fiv::fluid::FluidParams params_;
  NodeOptions opt_;
  std::unique_ptr<fiv::fluid::FluidSolver> solver_;
  std::mutex mutex_;  // callbacks and reconfigure (a multi-threaded manager may run them at once)
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<FluidConfig>> reconfigure_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber sub_object_, sub_background_, sub_emitters_;
  visualization_msgs::MarkerArray::ConstPtr last_emitters_;
  unsigned bad_emitter_edits_ = 0;
  ros::Publisher pub_surface_, pub_volume_, pub_marker_;
  fiv::StageReporter reporter_;
  fiv::fluid::ScenePlacement placement_;
  bool world_missing_ = false;      // fiv_world <- the mesh frame was not on tf at the last look
  ros::Time anchored_stamp_;        // the object mesh placeScene() gave the anchors
  std::string last_empty_reason_;   // why the last empty outputs were published (logged on change)
  fiv::Mesh background_;
  bool have_background_ = false;
  fluid_in_video::Mesh::ConstPtr pending_background_;  // waiting for its transform
  std::set<std::string> reject_kinds_;                 // kinds of bad object meshes logged so far
  bool have_start_ = false;
  bool have_camera_tf_ = false;
  bool emitters_enabled_ = true;
  ros::Time start_, last_stamp_;
  double last_t_ = 0.0;  // s, simulation time of the last object mesh
  Eigen::Isometry3d last_world_from_camera_ = Eigen::Isometry3d::Identity();
  unsigned bad_meshes_ = 0;
  int frame_index_ = 0;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::FluidNodelet, nodelet::Nodelet)
