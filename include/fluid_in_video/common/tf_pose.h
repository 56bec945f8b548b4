// A pose as tf carries it: the translation and the quaternion of the rotation. A transform
// published from T (tf2::eigenToTransform) comes back from a lookup in its own direction as
// exactly tfPose(T); a lookup in the other direction is tf2's own inverse, which differs from
// Eigen's in the last bits. The offline pipeline places the fluid with tfPose of its world pose
// and the compositor nodelet inverts the forward lookup, so both front ends compute the same
// numbers (docs/pipeline.md 'Parity').
#pragma once

#include <Eigen/Geometry>

namespace fiv {

inline Eigen::Isometry3d tfPose(const Eigen::Isometry3d& T) {
  return Eigen::Isometry3d(Eigen::Translation3d(T.translation()) * Eigen::Quaterniond(T.linear()));
}

}  // namespace fiv
