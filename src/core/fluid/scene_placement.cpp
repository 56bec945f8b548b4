#include "fluid_in_video/fluid/scene_placement.h"

#include "fluid_in_video/fluid/fluid_solver.h"

namespace fiv {
namespace fluid {

namespace {

bool usesFloor(const AnchoredScene& s) {
  if (s.pool.enabled || s.domain.fit) return true;
  for (const AnchoredVolume& v : s.volumes)
    if (v.anchor == Anchor::kFloor) return true;
  for (const AnchoredEmitter& e : s.emitters)
    if (e.anchor == Anchor::kFloor) return true;
  for (const AnchoredDrain& d : s.drains)
    if (d.anchor == Anchor::kFloor) return true;
  return false;
}

}  // namespace

ScenePlacement::ScenePlacement(const AnchoredScene& scene, const AnchorParams& anchors)
    : scene_(scene), params_(anchors), tracker_(anchors) {}

std::string ScenePlacement::setBackground(const Mesh& camera_mesh, const Eigen::Isometry3d& world_from_camera) {
  have_background_ = true;
  return tracker_.setBackground(camera_mesh, world_from_camera);
}

void ScenePlacement::addObject(const Mesh& world_mesh, double stamp) { tracker_.addObject(world_mesh, stamp); }

bool ScenePlacement::ready() const { return waitingFor().empty(); }

std::string ScenePlacement::waitingFor() const {
  if (!scene_.anchored()) return std::string();
  const SceneAnchors a = tracker_.anchors();
  if (scene_.needsObject() && a.object_frames < params_.min_object_frames) {
    const int n = params_.min_object_frames - a.object_frames;
    return std::to_string(n) + " more object mesh" + (n > 1 ? "es" : "") + " (the object's box and heading)";
  }
  // The background comes with the end of the background period, before any object frame; a
  // front end that never gets one still places the scene on the object's lowest point.
  if (usesFloor(scene_) && !have_background_ && !a.have_object) return "the background mesh (the floor)";
  return std::string();
}

std::string ScenePlacement::place(const FluidParams& base) {
  if (placed_) return std::string();
  const std::string why = waitingFor();
  if (!why.empty()) return "the scene waits for " + why;
  const std::string err = resolveScene(scene_, tracker_.anchors(), base, &resolved_);
  if (!err.empty()) return err;
  placed_ = true;
  return std::string();
}

std::vector<FollowedEmitter> ScenePlacement::follow() const {
  if (!placed_) return {};
  return followEmitters(scene_, tracker_.anchors(), resolved_);
}

void ScenePlacement::reset() {
  tracker_.reset();
  placed_ = false;
  resolved_ = ResolvedScene();
}

std::string addScene(const ResolvedScene& scene, FluidSolver* solver) {
  for (std::size_t i = 0; i < scene.volumes.size(); ++i) {
    const std::string e = solver->addVolume(scene.volumes[i]);
    if (!e.empty()) return "volumes[" + std::to_string(i) + "]: " + e;
  }
  for (std::size_t i = 0; i < scene.emitters.size(); ++i) {
    const std::string e = solver->addEmitter(scene.emitters[i]);
    if (!e.empty()) return "emitters[" + std::to_string(i) + "]: " + e;
  }
  for (std::size_t i = 0; i < scene.drains.size(); ++i) {
    const std::string e = solver->addDrain(scene.drains[i]);
    if (!e.empty()) return "drains[" + std::to_string(i) + "]: " + e;
  }
  return std::string();
}

}  // namespace fluid
}  // namespace fiv
