// Internal to fiv_core_completion: nearest-point queries within a fixed radius on a hashed
// uniform grid (cell = radius), shared by shape prediction and the implicit input.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <unordered_map>
#include <vector>

namespace fiv {
namespace completion {

class PointIndex {
 public:
  // Indexes pts[id] for every id in ids; pts must outlive the index. cell: side of the grid
  // cells (0 = radius); a cell much smaller than a large radius keeps the queries cheap, as they
  // search rings of cells outwards and stop once nothing unsearched can be nearer.
  PointIndex(const std::vector<Eigen::Vector3f>& pts, const std::vector<int>& ids, float radius, float cell = 0.f)
      : pts_(pts), radius_(radius), cell_(cell > 0.f && cell < radius ? cell : radius) {
    for (int id : ids) cells_[key(cellOf(pts_[id]))].push_back(id);
  }
  // Indexes every point.
  PointIndex(const std::vector<Eigen::Vector3f>& pts, float radius) : pts_(pts), radius_(radius), cell_(radius) {
    for (std::size_t i = 0; i < pts.size(); ++i) cells_[key(cellOf(pts[i]))].push_back(static_cast<int>(i));
  }
  // Index of the nearest point within the radius, or -1; its squared distance in *d2 if given.
  int nearest(const Eigen::Vector3f& p, float* d2 = nullptr) const {
    const Eigen::Vector3i c = cellOf(p);
    int best = -1;
    float best_d2 = radius_ * radius_;
    const int rings = static_cast<int>(std::ceil(radius_ / cell_ - 1e-4f));
    for (int k = 1; k <= rings; ++k) {
      // Cells at Chebyshev distance k - 1 < ring <= k (the first ring: the 3x3x3 block).
      const int lo = k == 1 ? 0 : k;
      for (int dz = -k; dz <= k; ++dz)
        for (int dy = -k; dy <= k; ++dy)
          for (int dx = -k; dx <= k; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) < lo) continue;
            const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == cells_.end()) continue;
            for (int id : it->second) {
              const float dist2 = (pts_[id] - p).squaredNorm();
              if (dist2 <= best_d2) { best_d2 = dist2; best = id; }
            }
          }
      // Every point outside the rings searched is farther than k cells.
      if (best >= 0 && best_d2 <= (k * cell_) * (k * cell_)) break;
    }
    if (d2) *d2 = best_d2;
    return best;
  }

 private:
  Eigen::Vector3i cellOf(const Eigen::Vector3f& p) const { return (p / cell_).array().floor().cast<int>(); }
  static std::int64_t key(const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x() + (1 << 20)) << 42) ^ (static_cast<std::int64_t>(c.y() + (1 << 20)) << 21) ^
           static_cast<std::int64_t>(c.z() + (1 << 20));
  }
  const std::vector<Eigen::Vector3f>& pts_;
  float radius_, cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

}  // namespace completion
}  // namespace fiv
