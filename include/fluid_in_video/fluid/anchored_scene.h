// A fluid scene placed relative to anchors found in the footage (scene_anchors.h): the floor,
// the object's box over the sequence (top, centre, bottom, path) and the background's extent,
// with the simulation domain fitted around what is placed.
//
//   AnchoredScene scene;                       // e.g. config/scene_default.yaml:
//   scene.domain.fit = true;                   //   domain: {fit: true, margin: 0.5}
//   scene.pool.enabled = true;                 //   pool: {anchor: floor, depth: 0.12}
//   scene.emitters.push_back({Anchor::kObjectTop, pour, true});  // 0.5 m above the top, down, following
//   ResolvedScene r;
//   std::string err = resolveScene(scene, tracker.anchors(), waterPreset(), &r);
//   // r.params: the domain and voxel size; r.volumes / r.emitters / r.drains in the world frame
//
// Why the pool fills the domain's floor: the compositor continues the liquid across the side
// faces of the domain (they are not real surfaces), so a pool that reaches them reads as water
// going on along the floor, hidden by the real walls where there are walls. A pool that stopped
// short of them would spread into the gap as a wave. The domain's bottom is the floor, its top
// above everything placed, so no liquid meets the bottom or top faces except on the real floor.
#pragma once

#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/fluid_params.h"
#include "fluid_in_video/fluid/scene_anchors.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace fiv {
namespace fluid {

// The point a placement is relative to (world frame, z up). kWorld: absolute coordinates.
// kFloor: x, y absolute, z above the floor (below x, y). kObjectTop / kObjectCentre /
// kObjectBottom: on the object's largest part over the frames seen (a following emitter: in the
// newest frame), where it is highest at its top z / its box centre / below the centre at its
// lowest z (SceneAnchors::objectTop ...).
enum class Anchor { kWorld, kFloor, kObjectTop, kObjectCentre, kObjectBottom };
const char* toString(Anchor a);
bool parseAnchor(const std::string& name, Anchor* a);  // world, floor, object_top, object_centre, object_bottom
bool isObjectAnchor(Anchor a);

struct DomainFit {
  bool fit = false;               // false: FluidParams' domain as given
  double margin = 0.5;            // m, horizontally around the object's path and everything placed
  double headroom = 0.25;         // m above the highest thing placed (emitters, volumes, the object's top)
  long max_cells = 160000;        // the voxel size grows (cubically) when the box would hold more cells
  int object_cells = 0;           // > 0: the voxel is at most the object's width / object_cells (its largest
                                  // part's wider horizontal side in the newest frame), max_cells not applied:
                                  // the contact resolved, at a cost ~ (1 / voxel)^4 (docs/fluid.md)
  bool clip_to_background = true; // horizontally inside the background's extent (the room), never
                                  // inside the object's box over the frames seen
  std::string validate() const;
};

struct PoolSpec {
  bool enabled = false;
  double depth = 0.12;            // m of liquid above the floor, over the whole domain floor
  bool around_background = false; // true: the domain (and pool) span the background's extent
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  std::string validate() const;
};

// Shape coordinates (box corners, sphere centre, mesh vertices) are offsets from the anchor point.
struct AnchoredVolume {
  Anchor anchor = Anchor::kWorld;
  InitialVolume volume;
};

// position is the offset from the anchor point; direction, speed, rate ... as in Emitter.
// follow: the position moves with the anchor of each new object frame (followEmitters()).
struct AnchoredEmitter {
  Anchor anchor = Anchor::kWorld;
  Emitter emitter;
  bool follow = false;
};

struct AnchoredDrain {
  Anchor anchor = Anchor::kWorld;
  Drain drain;
};

struct AnchoredScene {
  DomainFit domain;
  PoolSpec pool;
  std::vector<AnchoredVolume> volumes;
  std::vector<AnchoredEmitter> emitters;
  std::vector<AnchoredDrain> drains;

  // Something needs measured anchors (a fitted domain, a pool, an anchor other than kWorld).
  bool anchored() const;
  // Something needs the object (an object anchor, a following emitter, a fitted domain).
  bool needsObject() const;
  std::string validate() const;
};

struct ResolvedScene {
  FluidParams params;                  // the base with domain_min / domain_max / voxel_size set
  std::vector<InitialVolume> volumes;  // world frame
  std::vector<Emitter> emitters;
  std::vector<Drain> drains;
  std::vector<std::string> notes;      // what was adjusted (voxel grown, emitter moved inside, ...)
  std::string summary;                 // one line: domain, cells, pool, emitters
};

// Places the scene for these anchors. Empty on success, else why not (an anchor that is not
// measured: "object_top needs an object mesh"; the floor falls back to the object's lowest
// point when no floor was found, with a note).
std::string resolveScene(const AnchoredScene& scene, const SceneAnchors& anchors, const FluidParams& base,
                         ResolvedScene* out);

// The new positions of the following emitters for the newest object frame (anchors.object_last),
// kept inside the resolved domain; index = position in scene.emitters.
struct FollowedEmitter {
  std::size_t index = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};
std::vector<FollowedEmitter> followEmitters(const AnchoredScene& scene, const SceneAnchors& anchors,
                                            const ResolvedScene& resolved);

}  // namespace fluid
}  // namespace fiv
