// Helpers shared by the fluid solver's translation units (fluid_solver.cpp, fluid_liquid.cpp,
// fluid_smoke.cpp, fluid_solids.cpp); private to src/core/fluid.
#pragma once

#include "fluid_in_video/fluid/authoring.h"

#include <Eigen/Core>

#include <algorithm>
#include <limits>

namespace fiv {
namespace fluid {
namespace detail {

constexpr float kFar = 1e3f;  // signed distance (m) of "no solid"

// Seconds of [t, t + dt) during which the emitter is on.
inline double emitOverlap(const Emitter& em, double t, double dt) {
  const double end = em.duration < 0 ? std::numeric_limits<double>::infinity() : em.start + em.duration;
  return std::max(0.0, std::min(t + dt, end) - std::max(t, em.start));
}

// Face sample offsets in index space: component a sits at integer index along a, half elsewhere.
inline Eigen::Vector3d faceOffset(int a) {
  Eigen::Vector3d o(0.5, 0.5, 0.5);
  o[a] = 0.0;
  return o;
}

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
