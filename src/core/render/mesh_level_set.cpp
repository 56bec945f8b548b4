#include "fluid_in_video/render/mesh_level_set.h"

#include "fluid_in_video/common/closest_point.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace fiv {
namespace render {

namespace {

using Eigen::Vector3f;

}  // namespace

std::string meshToLevelSet(const Mesh& mesh, float voxel_size, int band_voxels, VoxelGrid* grid,
                           std::size_t max_voxels) {
  std::ostringstream err;
  if (mesh.empty()) return "empty mesh";
  const std::string merr = mesh.validate();
  if (!merr.empty()) return "mesh: " + merr;
  if (!(voxel_size > 0.f) || band_voxels < 1) return "voxel_size must be > 0 and band_voxels >= 1";
  for (const Vector3f& p : mesh.positions)
    if (!p.allFinite()) return "mesh has non-finite positions";
  const MeshTopology topo = analyzeTopology(mesh);
  if (!topo.closed()) {
    err << "mesh is not closed (" << topo.boundary_edges << " boundary, " << topo.non_manifold_edges
        << " non-manifold edges): inside and outside are undefined";
    return err.str();
  }
  Vector3f lo, hi;
  boundingBox(mesh, &lo, &hi);
  const float margin = (band_voxels + 1) * voxel_size;
  lo.array() -= margin;
  hi.array() += margin;
  const Eigen::Vector3i dims = (((hi - lo) / voxel_size).array().ceil() + 1.f).cast<int>();
  const std::size_t n = static_cast<std::size_t>(dims.x()) * dims.y() * dims.z();
  if (n > max_voxels) {
    err << "level set of " << dims.transpose() << " voxels exceeds " << max_voxels << " (voxel_size too small?)";
    return err.str();
  }
  VoxelGrid g;
  g.origin = lo;
  g.voxel_size = voxel_size;
  g.quantity = "level_set";
  const float band = band_voxels * voxel_size;
  g.background = band;
  g.resize(dims, band);

  // Inside / outside: parity of the crossings of each x row (y, z at cell centres) with the
  // triangles, found per triangle over the rows its y-z bounds cover.
  std::vector<std::vector<float>> crossings(static_cast<std::size_t>(dims.y()) * dims.z());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Vector3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const float ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    const float zmin = std::min({a.z(), b.z(), c.z()}), zmax = std::max({a.z(), b.z(), c.z()});
    const int y0 = std::max(0, int(std::ceil((ymin - lo.y()) / voxel_size)));
    const int y1 = std::min(dims.y() - 1, int(std::floor((ymax - lo.y()) / voxel_size)));
    const int z0 = std::max(0, int(std::ceil((zmin - lo.z()) / voxel_size)));
    const int z1 = std::min(dims.z() - 1, int(std::floor((zmax - lo.z()) / voxel_size)));
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y) {
        // 2D barycentric test of (y, z) in the triangle's y-z projection, half-open edges so
        // that a row through a shared edge or vertex counts once.
        const double py = lo.y() + double(y) * voxel_size, pz = lo.z() + double(z) * voxel_size;
        auto edge = [&](const Vector3f& p, const Vector3f& q) {
          return (double(q.y()) - p.y()) * (pz - p.z()) - (double(q.z()) - p.z()) * (py - p.y());
        };
        const double w0 = edge(b, c), w1 = edge(c, a), w2 = edge(a, b);
        const bool pos = w0 > 0 || (w0 == 0 && (c.y() > b.y() || (c.y() == b.y() && c.z() > b.z())));
        const bool pos1 = w1 > 0 || (w1 == 0 && (a.y() > c.y() || (a.y() == c.y() && a.z() > c.z())));
        const bool pos2 = w2 > 0 || (w2 == 0 && (b.y() > a.y() || (b.y() == a.y() && b.z() > a.z())));
        if (!((pos && pos1 && pos2) || (!pos && !pos1 && !pos2))) continue;
        const double sum = w0 + w1 + w2;
        if (sum == 0) continue;  // degenerate in projection
        const double x = (w0 * a.x() + w1 * b.x() + w2 * c.x()) / sum;
        crossings[static_cast<std::size_t>(z) * dims.y() + y].push_back(static_cast<float>(x));
      }
  }
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y) {
      std::vector<float>& xs = crossings[static_cast<std::size_t>(z) * dims.y() + y];
      std::sort(xs.begin(), xs.end());
      std::size_t k = 0;
      for (int x = 0; x < dims.x(); ++x) {
        const float px = lo.x() + x * voxel_size;
        while (k < xs.size() && xs[k] <= px) ++k;
        if (k % 2 == 1) g.at(x, y, z) = -band;
      }
    }

  // Exact distances within the band: each triangle updates the cells near it.
  std::vector<float> best(n, band * band);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Vector3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const Vector3f tlo = a.cwiseMin(b).cwiseMin(c).array() - band, thi = a.cwiseMax(b).cwiseMax(c).array() + band;
    const Eigen::Vector3i dmax = dims - Eigen::Vector3i::Ones();
    const Eigen::Vector3i i0 = Eigen::Vector3i(((tlo - lo) / voxel_size).array().ceil().cast<int>()).cwiseMax(0);
    const Eigen::Vector3i i1 = Eigen::Vector3i(((thi - lo) / voxel_size).array().floor().cast<int>()).cwiseMin(dmax);
    for (int z = i0.z(); z <= i1.z(); ++z)
      for (int y = i0.y(); y <= i1.y(); ++y)
        for (int x = i0.x(); x <= i1.x(); ++x) {
          const Vector3f q = g.centre(x, y, z);
          const float d2 = (q - closestPointOnTriangle(q, a, b, c)).squaredNorm();
          float& bd = best[g.index(x, y, z)];
          if (d2 < bd) bd = d2;
        }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (best[i] < band * band) g.data[i] = std::copysign(std::sqrt(best[i]), g.data[i]);
  *grid = std::move(g);
  return "";
}

}  // namespace render
}  // namespace fiv
