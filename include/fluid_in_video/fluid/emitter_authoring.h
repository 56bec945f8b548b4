// An authoring session over a scene's emitters (the rviz interactive markers of
// fluid_in_video/EmitterMarkers): each emitter on or off, moved and turned by hand, its position
// kept inside the fluid domain when one is given. The fluid stage applies the result as
// EmitterEdits (fluid_stage.h).
#pragma once

#include "fluid_in_video/fluid/authoring.h"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace fiv {
namespace fluid {

class EmitterAuthoring {
 public:
  struct Item {
    Emitter emitter;  // position and direction (unit) as edited
    bool enabled = true;
  };
  enum class Change { kNone, kMoved, kClamped };  // kClamped: moved, the position put back into the domain

  // The scene's emitters (readFluidScene), each direction made unit.
  explicit EmitterAuthoring(std::vector<Emitter> emitters = {});
  // Positions are clamped into [min, max] from now on.
  void setDomain(const Eigen::Vector3d& min, const Eigen::Vector3d& max);

  const std::vector<Item>& items() const { return items_; }
  // On <-> off; the new state.
  bool toggle(std::size_t i);
  // A new pose from the user: the position and the direction (any length > 0). kNone when it
  // does not move the emitter, or when it is not finite (then `why` says so).
  Change move(std::size_t i, const Eigen::Vector3d& position, const Eigen::Vector3d& direction, std::string* why);

 private:
  std::vector<Item> items_;
  bool have_domain_ = false;
  Eigen::Vector3d min_ = Eigen::Vector3d::Zero(), max_ = Eigen::Vector3d::Zero();
};

}  // namespace fluid
}  // namespace fiv
