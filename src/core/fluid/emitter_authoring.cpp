#include "fluid_in_video/fluid/emitter_authoring.h"

namespace fiv {
namespace fluid {

EmitterAuthoring::EmitterAuthoring(std::vector<Emitter> emitters) {
  for (Emitter& e : emitters) {
    if (e.direction.norm() > 1e-9) e.direction.normalize();
    items_.push_back({e, true});
  }
}

void EmitterAuthoring::setDomain(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  have_domain_ = true;
  min_ = min;
  max_ = max;
}

bool EmitterAuthoring::toggle(std::size_t i) { return items_[i].enabled = !items_[i].enabled; }

EmitterAuthoring::Change EmitterAuthoring::move(std::size_t i, const Eigen::Vector3d& position,
                                                const Eigen::Vector3d& direction, std::string* why) {
  if (!position.allFinite() || !direction.allFinite() || !(direction.norm() > 1e-9)) {
    *why = "non-finite pose";
    return Change::kNone;
  }
  Eigen::Vector3d p = position;
  bool clamped = false;
  if (have_domain_) {
    const Eigen::Vector3d c = p.cwiseMax(min_).cwiseMin(max_);
    clamped = (c - p).norm() > 0;
    p = c;
  }
  const Eigen::Vector3d d = direction.normalized();
  Emitter& e = items_[i].emitter;
  if ((p - e.position).norm() < 1e-9 && (d - e.direction).norm() < 1e-9) return Change::kNone;
  e.position = p;
  e.direction = d;
  return clamped ? Change::kClamped : Change::kMoved;
}

}  // namespace fluid
}  // namespace fiv
