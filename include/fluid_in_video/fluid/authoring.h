// Authoring of a fluid scene (paper §5, "simulation API"): initial fluid volumes, emitters (the
// paper's imaginary hose) and drains, all in the world frame of the solver.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <Eigen/Core>

#include <string>

namespace fiv {
namespace fluid {

enum class ShapeType { kBox, kSphere, kMesh };

struct Shape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d min_corner{0, 0, 0};  // m (box)
  Eigen::Vector3d max_corner{0, 0, 0};  // m (box)
  Eigen::Vector3d centre{0, 0, 0};      // m (sphere)
  double radius = 0.0;                  // m (sphere)
  Mesh mesh;                            // closed, world frame (mesh)
  bool contains(const Eigen::Vector3d& p) const;  // box / sphere only (mesh: false)
  std::string validate() const;
};

// Fluid present at t = 0 (liquid particles, or smoke density/temperature).
struct InitialVolume {
  Shape shape;
  Eigen::Vector3d velocity{0, 0, 0};  // m/s
  double density = 1.0;               // smoke only
  double temperature = 0.0;           // smoke only, K above ambient
};

// A disc of radius `radius` at `position` facing `direction` that emits fluid at `speed` along
// `direction`, `rate` m^3/s of liquid (or density per second for smoke), during
// [start, start + duration) seconds of simulation time (duration < 0: forever).
struct Emitter {
  Eigen::Vector3d position{0, 0, 1};  // m
  Eigen::Vector3d direction{0, 0, -1};
  double radius = 0.08;               // m
  double speed = 1.0;                 // m/s
  double rate = 0.01;                 // m^3/s (liquid) or density units * m^3 / s (smoke)
  double temperature = 10.0;          // smoke only, K above ambient
  double start = 0.0;                 // s
  double duration = -1.0;             // s, < 0 = forever
  std::string validate() const;
};

// Fluid entering the shape is removed (liquid particles deleted, smoke density zeroed).
struct Drain {
  Shape shape;
};

}  // namespace fluid
}  // namespace fiv
