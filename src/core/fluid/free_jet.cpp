#include "fluid_in_video/fluid/free_jet.h"

#include <Eigen/Geometry>

#include <cmath>

namespace fiv {
namespace fluid {

FreeJet::FreeJet(const Emitter& e, const Eigen::Vector3d& gravity)
    : p0_(e.position), v0_(e.speed * e.direction.normalized()), g_(gravity), radius_(e.radius) {
  const Eigen::Vector3d d = e.direction.normalized();
  e1_ = d.unitOrthogonal();
  e2_ = d.cross(e1_);
}

Eigen::Vector3d FreeJet::rim(double t, double a) const {
  return centre(t) + radius_ * (std::cos(a) * e1_ + std::sin(a) * e2_);
}

}  // namespace fluid
}  // namespace fiv
