// Fluid stage (paper §5): the reconstructed objects push a simulated liquid or smoke
// (fluid_solver.h), one step per object mesh.
//
//   FluidStage stage(params);             // params: preset + overrides + scene (loadFluidStageParams)
//   FluidOutput out = stage.process(in);  // in: object mesh + its pose in the world frame, background
//
// Policies over time (owned here, the same for every front end):
//  - Simulation time = object-mesh stamp - first stamp; sub-steps by CFL inside the solver.
//  - A stamp that does not increase: with reset_on_time_jump and a jump back of more than 1 s
//    (a looped bag) the simulation restarts (scene, background, emitter edits re-applied);
//    otherwise the frame is dropped and the last state comes out again.
//  - max_frame_sim_time > 0: a longer stamp gap (live: pairs dropped upstream) advances the fluid
//    by that much only, so that a slow machine does not fall further behind each frame.
//  - live_pace (live_pace.h; off unless its target > 0, live runs only): the wall time of the
//    solver's steps per simulated second is measured over each window; when it is over the target,
//    the simulation restarts on a grid of cells an integer scale wider (the same domain and scene,
//    the surface's voxel scaled with it), said with the figures; so is the first measurement on
//    each grid that stays. Never finer.
//  - The static solid comes from the background geometry of the input (the first non-null
//    one, and again whenever the pointer changes); an open (2.5-D) background mesh is extruded
//    by background_thickness away from the camera into a closed solid.
//  - An unusable object mesh (in.error, or rejected by the solver) keeps the last valid solid;
//    the fluid still advances and the frame is dropped with the reason.
//  - A scene placed in the footage (anchored: anchor:, follow:, pool:, domain: {fit};
//    scene_placement.h) is placed at the anchors.min_object_frames-th object mesh: the solver
//    starts there (simulation time 0), one INFO note says where everything went; until then the
//    outputs are empty (kOk, a note while waiting). Following emitters move with the object.
#pragma once

#include "fluid_in_video/common/background_geometry.h"
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/fluid_params.h"
#include "fluid_in_video/fluid/live_pace.h"
#include "fluid_in_video/fluid/scene_placement.h"

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace fluid {

class FluidSolver;
struct StepReport;

struct FluidScene {
  std::vector<InitialVolume> volumes;
  std::vector<Emitter> emitters;
  std::vector<Drain> drains;
};

struct FluidStageParams {
  std::string preset = "water";       // water | honey | smoke: the starting values of `fluid`
  FluidParams fluid;
  FluidScene scene;
  // A scene placed in the footage (when anchored.anchored(): it holds every placement, and
  // `scene` is empty); anchors: how the footage is measured.
  AnchoredScene anchored;
  AnchorParams anchors;
  std::string world_frame = "fiv_world";  // gravity-aligned frame (z up) of the grid
  double background_thickness = 0.3;  // m: an open background mesh is extruded this far from the camera
  double max_frame_sim_time = 0.0;    // s simulated per object mesh at most, 0 = the whole stamp gap
  bool reset_on_time_jump = true;     // stamps jumping back > 1 s (bag loop) restart the simulation
  bool emitters_enabled = true;       // all emitters on / off (live)
  LivePaceParams live_pace;           // live runs: a coarser grid when the steps cannot keep pace (off: target 0)
  std::string validate() const;
};

FluidParams presetParams(const std::string& preset, bool* ok = nullptr);

// Keys: preset, kind, the FluidParams fields (domain_min ... seed), world_frame,
// background_thickness, max_frame_sim_time, reset_on_time_jump, emitters_enabled, live_pace_target,
// live_max_cell_scale, live_pace_window. The scene
// (volumes, emitters, drains) are lists of maps, read by readFluidScene.
void describe(FluidStageParams* p, ParamList* list);

// volumes: [{shape: box, min: [..], max: [..] | shape: sphere, centre: [..], radius: r |
//            shape: mesh, ply: file; velocity: [..], density, temperature}, ...]
// emitters: [{position, direction, radius, speed, rate, temperature, start, duration}, ...]
// drains: [{shape ...}, ...]. Absent lists are empty. Empty, or the first problem.
std::string readFluidScene(const ParamValue& volumes, const ParamValue& emitters, const ParamValue& drains,
                           FluidScene* scene);

// The scene lists with anchors (anchor:, follow: per entry; world when absent), the maps
// domain: {fit, margin, headroom, max_cells, clip_to_background} and pool: {anchor: floor, depth,
// around: object_path | background, velocity}, and path_horizon, anchor_frames (anchored_scene.h).
// Empty, or the first problem.
std::string readAnchoredScene(const ParamSource& source, AnchoredScene* scene, AnchorParams* anchors);

// The preset first (key "preset", default p->preset), then every key of the list over it,
// then the scene: into `anchored` when it places anything in the footage, else into `scene`.
// Empty, or the first problem.
std::string loadFluidStageParams(const ParamSource& source, FluidStageParams* p);

struct FluidInput {
  double stamp = 0.0;                     // s
  Mesh object;                            // closed object mesh, velocities (its own frame)
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  std::string error;                      // non-empty: no usable object mesh this frame (why)
  BackgroundGeometryPtr background;       // the static scene (mesh used), or null
  Eigen::Isometry3d world_from_background = Eigen::Isometry3d::Identity();
  bool want_volume = true;                // fill output.volume
  bool want_surface = true;               // fill output.surface (liquid)
};

struct FluidOutput : StageReport {
  double sim_time = 0.0;                  // s, simulation time after this frame
  int substeps = 0;
  bool converged = true;
  VoxelGrid volume;                       // liquid level set or smoke density (world frame)
  Mesh surface;                           // liquid surface (world frame); empty for smoke
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();  // the last valid pose
  bool have_object_pose = false;          // a valid object pose has been seen
};

// The output's liquid surface in the object's frame (its last pose inverted): the frame the
// compositor renders the object's footage in.
Mesh surfaceInObjectFrame(const FluidOutput& out);

// A live edit of emitter `index` (world frame): new position and direction, on/off.
struct EmitterEdit {
  int index = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  bool enabled = true;
};

class FluidStage {
 public:
  explicit FluidStage(const FluidStageParams& params = FluidStageParams());
  ~FluidStage();
  // False when the params or the scene are invalid (error() says why): process() then drops.
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const FluidStageParams& params() const { return params_; }
  // The live pace's cell scale: 1, or the integer the voxel was multiplied by (live_pace).
  int cellScale() const { return cell_scale_; }
  // placed() false: a scene placed in the footage still waits for its anchors (no solver yet).
  const FluidSolver& solver() const { return *solver_; }
  bool placed() const { return solver_ != nullptr; }
  const ScenePlacement& placement() const { return placement_; }

  FluidOutput process(const FluidInput& in);
  // The live physical parameters (viscosity, flip ratio, buoyancy, cfl, tolerances, emitters on
  // or off); the domain, voxel size, kind and scene are kept. Empty, or why refused.
  std::string updateParams(const FluidStageParams& params);
  void reset();  // a new simulation: scene, background and emitter edits re-applied
  // Applied at once and kept (re-applied after a restart). An edit the solver refuses keeps that
  // emitter's state; an index out of range or a non-finite pose changes nothing. Empty, or why.
  std::string editEmitters(const std::vector<EmitterEdit>& edits);
  // What runs, for the start-up line: the preset, kind, grid, particles and emitters, or where
  // the scene waits to be placed.
  std::string summary() const;
  // An empty grid of the stage's quantity (level_set or density) and voxel size: what a frame
  // without fluid (yet) publishes.
  VoxelGrid emptyVolume() const;
  // <base>.vdb of the solver's grids and, for a liquid, <base>.ply of its surface. Empty, or why.
  std::string writeFrame(const std::string& base) const;
  std::size_t emitterCount() const {
    return params_.anchored.anchored() ? params_.anchored.emitters.size() : params_.scene.emitters.size();
  }

 private:
  bool build();
  std::string buildSolver();
  bool place(const FluidInput& in, FluidOutput* out);
  std::string applyEdits(const std::vector<EmitterEdit>& edits);
  void applyBackground(const FluidInput& in, FluidOutput* out);
  // The static solid of static_surface_ for the solver's grid: empty, or why it was refused.
  std::string setStaticSolid(std::size_t* triangles = nullptr);
  void fillOutputs(const FluidInput& in, FluidOutput* out) const;
  // Wall s of one state (live_pace): the solver's steps, the object's solid, the outputs, all of it.
  struct PaceWall {
    double step = 0, solid = 0, outputs = 0, total = 0;
  };
  // live_pace: adds one state (simulated s, its wall times); at the end of a window, a coarser
  // grid when the steps are over the target.
  void measurePace(double sim, const PaceWall& wall, FluidOutput* out);

  FluidStageParams params_;
  std::string error_;
  std::unique_ptr<FluidSolver> solver_;
  BackgroundGeometryPtr background_;       // the one applied
  Eigen::Isometry3d world_from_background_ = Eigen::Isometry3d::Identity();
  Mesh static_surface_;                    // its mesh (its frame; empty when refused)
  bool static_open_ = false;               // that mesh is open (2.5-D): extruded into a solid
  ScenePlacement placement_;
  std::string waiting_;                    // the last "waits for" note
  std::vector<EmitterEdit> edits_;
  bool have_start_ = false;
  double start_ = 0.0, last_stamp_ = 0.0, last_t_ = 0.0;
  Eigen::Isometry3d world_from_object_ = Eigen::Isometry3d::Identity();
  bool have_object_pose_ = false;
  unsigned bad_meshes_ = 0;
  bool object_in_view_ = false, said_nothing_in_view_ = false;
  int cell_scale_ = 1;                     // kept over a restart (the machine's pace, not the scene's)
  double pace_sim_ = 0.0;                  // simulated s of the window so far, and its wall times
  PaceWall pace_wall_;
  int pace_states_ = 0;
  bool pace_said_ = false;
};

}  // namespace fluid
}  // namespace fiv
