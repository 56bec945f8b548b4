// A liquid emitter's jet in free flight (no pressure, no air): every particle flies its own
// parabola from its point of the nozzle's disc, so the jet is that disc carried along the
// centre's parabola. The disc keeps the nozzle's orientation while the path turns under gravity:
// across the path, in the plane of the bend, the jet is radius x |cos(turn)| thick. What a
// jet's coverage is measured against (fiv_liquid_look, test_particle_surface). Only Eigen here.
#pragma once

#include "fluid_in_video/fluid/authoring.h"

#include <Eigen/Core>

namespace fiv {
namespace fluid {

class FreeJet {
 public:
  FreeJet(const Emitter& emitter, const Eigen::Vector3d& gravity);
  // The disc's centre and its velocity t seconds after leaving the nozzle.
  Eigen::Vector3d centre(double t) const { return p0_ + v0_ * t + 0.5 * g_ * t * t; }
  Eigen::Vector3d velocity(double t) const { return v0_ + g_ * t; }
  // The point at angle a (rad) on the disc's rim at time t.
  Eigen::Vector3d rim(double t, double a) const;

 private:
  Eigen::Vector3d p0_, v0_, g_, e1_, e2_;  // e1, e2: the nozzle's disc
  double radius_;
};

}  // namespace fluid
}  // namespace fiv
