// A fluid scene placed once the footage has shown its anchors (anchored_scene.h): what a front
// end (the fluid nodelet, the fluid stage) keeps between frames.
//
//   ScenePlacement placement(scene);
//   placement.setBackground(background_mesh_camera, world_from_camera);   // when it arrives
//   per object frame:
//     placement.addObject(object_mesh_world, stamp);
//     if (!placement.placed() && placement.ready()) err = placement.place(base_params);  // then build the solver
//     for (const FollowedEmitter& f : placement.follow()) solver.moveEmitter(f.index, f.position, ...);
//
// A scene without anchors (every placement in world coordinates, no pool, no fitted domain) is
// ready at once and placed as given.
#pragma once

#include "fluid_in_video/fluid/anchored_scene.h"
#include "fluid_in_video/fluid/scene_anchors.h"

#include <string>
#include <vector>

namespace fiv {
namespace fluid {

class FluidSolver;

class ScenePlacement {
 public:
  explicit ScenePlacement(const AnchoredScene& scene = AnchoredScene(), const AnchorParams& anchors = AnchorParams());

  const AnchoredScene& scene() const { return scene_; }
  // The static scene in its own (camera) frame and its pose: the floor and the extent. Empty, or
  // why there is no floor (the extent is still used).
  std::string setBackground(const Mesh& camera_mesh, const Eigen::Isometry3d& world_from_camera);
  void addObject(const Mesh& world_mesh, double stamp);  // an empty mesh is ignored
  // The anchors the scene needs have been seen: the object in min_object_frames frames when it
  // needs one, the background when it has a pool or floor anchors (without a background the
  // object's lowest point stands in).
  bool ready() const;
  std::string waitingFor() const;  // what is missing, for a note while !ready()
  // Resolves the scene against the anchors seen so far (once; again after reset()). Empty, or why.
  std::string place(const FluidParams& base);
  bool placed() const { return placed_; }
  const ResolvedScene& resolved() const { return resolved_; }
  SceneAnchors anchors() const { return tracker_.anchors(); }
  // The following emitters' positions for the newest object frame (placed scenes only).
  std::vector<FollowedEmitter> follow() const;
  // A new sequence: the object frames and the placement are forgotten (the background is kept).
  void reset();

 private:
  AnchoredScene scene_;
  AnchorParams params_;
  AnchorTracker tracker_;
  ResolvedScene resolved_;
  bool placed_ = false;
  bool have_background_ = false;
};

// Adds a placed scene's volumes, emitters and drains to a solver. Empty, or the first refusal
// ("volumes[0]: ...").
std::string addScene(const ResolvedScene& scene, FluidSolver* solver);

}  // namespace fluid
}  // namespace fiv
