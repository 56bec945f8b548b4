// The liquid's particles as float arrays, one per coordinate of position and velocity (structure
// of arrays): 24 bytes a particle instead of two Eigen::Vector3d (48), so that the sort and the
// particle passes move half the bytes and read each coordinate as one contiguous stream. The
// passes compute in double and round once when they store.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace fiv {
namespace fluid {

struct ParticleArrays {
  std::vector<float> x[3], v[3];  // position (m) and velocity (m/s), per axis

  std::size_t size() const { return x[0].size(); }
  bool empty() const { return x[0].empty(); }
  void resize(std::size_t n) {
    for (int a = 0; a < 3; ++a) x[a].resize(n), v[a].resize(n);
  }
  void swap(ParticleArrays& o) {
    for (int a = 0; a < 3; ++a) x[a].swap(o.x[a]), v[a].swap(o.v[a]);
  }
  Eigen::Vector3d position(std::size_t p) const { return {x[0][p], x[1][p], x[2][p]}; }
  Eigen::Vector3d velocity(std::size_t p) const { return {v[0][p], v[1][p], v[2][p]}; }
  void setPosition(std::size_t p, const Eigen::Vector3d& q) {
    for (int a = 0; a < 3; ++a) x[a][p] = float(q[a]);
  }
  void setVelocity(std::size_t p, const Eigen::Vector3d& q) {
    for (int a = 0; a < 3; ++a) v[a][p] = float(q[a]);
  }
  void push(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity) {
    for (int a = 0; a < 3; ++a) x[a].push_back(float(position[a])), v[a].push_back(float(velocity[a]));
  }
  // Particle `from` copied over particle `to` (compaction).
  void copy(std::size_t from, std::size_t to) {
    for (int a = 0; a < 3; ++a) x[a][to] = x[a][from], v[a][to] = v[a][from];
  }
  std::vector<Eigen::Vector3d> positions() const {
    std::vector<Eigen::Vector3d> out(size());
    for (std::size_t p = 0; p < out.size(); ++p) out[p] = position(p);
    return out;
  }
  std::vector<Eigen::Vector3d> velocities() const {
    std::vector<Eigen::Vector3d> out(size());
    for (std::size_t p = 0; p < out.size(); ++p) out[p] = velocity(p);
    return out;
  }
};

}  // namespace fluid
}  // namespace fiv
