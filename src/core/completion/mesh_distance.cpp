#include "fluid_in_video/completion/mesh_distance.h"

#include "fluid_in_video/common/closest_point.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace fiv {
namespace completion {

struct MeshDistance::Impl {
  std::vector<Eigen::Vector3d> pos;
  std::vector<Eigen::Vector3i> tri;
  Eigen::Vector3d lo;
  double cell = 1;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<std::vector<int>> cells;
  std::size_t index(int x, int y, int z) const { return x + static_cast<std::size_t>(dims.x()) * (y + static_cast<std::size_t>(dims.y()) * z); }
};

MeshDistance::MeshDistance(const Mesh& mesh) : impl_(new Impl) {
  Impl& m = *impl_;
  for (const auto& p : mesh.positions) m.pos.push_back(p.cast<double>());
  m.tri = mesh.triangles;
  if (m.tri.empty()) return;
  Eigen::Vector3d lo = m.pos[0], hi = m.pos[0];
  for (const auto& p : m.pos) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  const double side = std::max((hi - lo).maxCoeff(), 1e-9);
  // About 64 cells along the longest side (at most 262k cells): a query near the surface then
  // stops after the first ring of cells, which holds few triangles (docs/completion.md).
  m.cell = side / 64.0;
  m.lo = lo;
  m.dims = (((hi - lo) / m.cell).array().floor().cast<int>() + 1).matrix();
  m.cells.resize(static_cast<std::size_t>(m.dims.x()) * m.dims.y() * m.dims.z());
  for (std::size_t t = 0; t < m.tri.size(); ++t) {
    Eigen::Vector3d tl = m.pos[m.tri[t][0]], th = tl;
    for (int k = 1; k < 3; ++k) { tl = tl.cwiseMin(m.pos[m.tri[t][k]]); th = th.cwiseMax(m.pos[m.tri[t][k]]); }
    const Eigen::Vector3i a = ((tl - lo) / m.cell).array().floor().cast<int>().max(0).min(m.dims.array() - 1);
    const Eigen::Vector3i b = ((th - lo) / m.cell).array().floor().cast<int>().max(0).min(m.dims.array() - 1);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) m.cells[m.index(x, y, z)].push_back(static_cast<int>(t));
  }
}

MeshDistance::~MeshDistance() = default;

double MeshDistance::distance(const Eigen::Vector3f& pf) const {
  const Impl& m = *impl_;
  if (m.tri.empty()) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = pf.cast<double>();
  const Eigen::Vector3i c = ((p - m.lo) / m.cell).array().floor().cast<int>().max(0).min(m.dims.array() - 1);
  // Distance from p to the grid box (queries outside the box start searching at its border).
  const Eigen::Vector3d hi = m.lo + m.cell * m.dims.cast<double>();
  const double outside = (p.cwiseMax(m.lo).cwiseMin(hi) - p).norm();
  double best = std::numeric_limits<double>::infinity();
  const int max_r = m.dims.maxCoeff();
  for (int r = 0; r <= max_r; ++r) {
    for (int z = c.z() - r; z <= c.z() + r; ++z)
      for (int y = c.y() - r; y <= c.y() + r; ++y)
        for (int x = c.x() - r; x <= c.x() + r; ++x) {
          if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != r) continue;
          if (x < 0 || y < 0 || z < 0 || x >= m.dims.x() || y >= m.dims.y() || z >= m.dims.z()) continue;
          for (int t : m.cells[m.index(x, y, z)]) {
            const Eigen::Vector3i& tr = m.tri[t];
            best = std::min(best, (fiv::closestPointOnTriangle(p, m.pos[tr[0]], m.pos[tr[1]], m.pos[tr[2]]) - p).norm());
          }
        }
    // Every unsearched cell is at least r cells (minus the in-cell offset) away.
    if (best <= outside + r * m.cell) break;
  }
  return best;
}

DistanceStats distanceStats(std::vector<double> d) {
  DistanceStats s;
  s.count = d.size();
  if (d.empty()) return s;
  double sum = 0;
  for (double v : d) { sum += v; s.max = std::max(s.max, v); }
  s.mean = sum / d.size();
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  s.median = d[d.size() / 2];
  return s;
}

double hausdorffVertices(const Mesh& a, const Mesh& b) {
  const MeshDistance da(a), db(b);
  double h = 0;
  for (const auto& p : a.positions) h = std::max(h, db.distance(p));
  for (const auto& p : b.positions) h = std::max(h, da.distance(p));
  return h;
}

std::vector<ObjectScore> scoreObjects(const Mesh& result, const Mesh& truth, double margin) {
  std::vector<ObjectScore> out;
  std::vector<int> comp;
  const int nc = vertexComponents(truth, &comp);
  if (nc == 0) return out;
  std::vector<Eigen::Vector3f> lo(nc, Eigen::Vector3f::Constant(1e30f)), hi(nc, Eigen::Vector3f::Constant(-1e30f));
  for (std::size_t i = 0; i < truth.positions.size(); ++i) {
    lo[comp[i]] = lo[comp[i]].cwiseMin(truth.positions[i]);
    hi[comp[i]] = hi[comp[i]].cwiseMax(truth.positions[i]);
  }
  // Union-find over components whose grown boxes overlap.
  std::vector<int> parent(nc);
  for (int c = 0; c < nc; ++c) parent[c] = c;
  std::function<int(int)> root = [&](int c) { return parent[c] == c ? c : parent[c] = root(parent[c]); };
  const float m = static_cast<float>(margin);
  for (int a = 0; a < nc; ++a)
    for (int b = a + 1; b < nc; ++b)
      if (((lo[a].array() - m) <= (hi[b].array() + m)).all() && ((lo[b].array() - m) <= (hi[a].array() + m)).all())
        parent[root(a)] = root(b);
  std::vector<int> object_of(nc, -1);
  int no = 0;
  for (int c = 0; c < nc; ++c) if (object_of[root(c)] < 0) object_of[root(c)] = no++;
  std::vector<Mesh> parts(no);
  std::vector<int> remap(truth.positions.size());
  for (std::size_t i = 0; i < truth.positions.size(); ++i) {
    Mesh& pm = parts[object_of[root(comp[i])]];
    remap[i] = static_cast<int>(pm.positions.size());
    pm.positions.push_back(truth.positions[i]);
  }
  for (const Eigen::Vector3i& t : truth.triangles)
    parts[object_of[root(comp[t[0]])]].triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  out.resize(no);
  std::vector<std::unique_ptr<MeshDistance>> dist;
  for (int o = 0; o < no; ++o) {
    dist.emplace_back(new MeshDistance(parts[o]));
    boundingBox(parts[o], &out[o].lo, &out[o].hi);
    out[o].size = (out[o].hi - out[o].lo).maxCoeff();
  }
  std::vector<std::vector<double>> vis(no), hid(no);
  for (std::size_t k = 0; k < result.positions.size(); ++k) {
    int best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (int o = 0; o < no; ++o) {
      const double d = dist[o]->distance(result.positions[k]);
      if (d < bd) { bd = d; best = o; }
    }
    const bool visible = result.hasVisibility() && result.visible[k];
    (visible ? vis : hid)[best].push_back(bd);
  }
  const MeshDistance mr(result);
  for (int o = 0; o < no; ++o) {
    ObjectScore& s = out[o];
    s.visible_vertices = vis[o].size();
    s.vertices = vis[o].size() + hid[o].size();
    s.visible_median = distanceStats(vis[o]).median;
    const DistanceStats h = distanceStats(hid[o]);
    s.hidden_max = h.max;
    s.hidden_median = h.median;
    for (const auto& p : parts[o].positions) s.truth_to_mesh_max = std::max(s.truth_to_mesh_max, mr.distance(p));
  }
  return out;
}

}  // namespace completion
}  // namespace fiv
