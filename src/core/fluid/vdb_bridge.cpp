// All OpenVDB use of the fluid stage (one translation unit: OpenVDB headers cost ~1 min each).
#include "fluid_in_video/fluid/vdb_bridge.h"

#include "fluid_in_video/common/closest_point.h"
#include "vdb_mesh.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>

namespace fiv {
namespace fluid {
namespace detail {

void initVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

Mesh meshZeroLevelSet(const openvdb::FloatGrid& grid, const Eigen::Vector3f* lo, const Eigen::Vector3f* hi) {
  std::vector<openvdb::Vec3s> pts;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, pts, tris, quads, 0.0, 0.0, true);
  Mesh m;
  m.positions.reserve(pts.size());
  for (const auto& p : pts) {
    Eigen::Vector3f v(p[0], p[1], p[2]);
    if (lo && hi) v = v.cwiseMax(*lo).cwiseMin(*hi);
    m.positions.push_back(v);
  }
  for (const auto& t : tris) m.triangles.emplace_back(int(t[0]), int(t[1]), int(t[2]));
  for (const auto& q : quads) {
    m.triangles.emplace_back(int(q[0]), int(q[1]), int(q[2]));
    m.triangles.emplace_back(int(q[0]), int(q[2]), int(q[3]));
  }
  if (!m.triangles.empty() && signedVolume(m) < 0.0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  computeVertexNormals(&m);
  return m;
}

}  // namespace detail

namespace {

using detail::initVdb;

std::string checkMesh(const Mesh& mesh) {
  if (mesh.empty()) return "empty mesh (no vertices or no triangles)";
  const std::string bad = mesh.validate();
  if (!bad.empty()) return "invalid mesh: " + bad;
  for (const auto& p : mesh.positions)
    if (!p.allFinite()) return "mesh has non-finite vertex positions";
  if (mesh.hasVelocities())
    for (const auto& v : mesh.velocities)
      if (!v.allFinite()) return "mesh has non-finite (NaN/inf) vertex velocities";
  const MeshTopology topo = analyzeTopology(mesh);
  if (!topo.closed()) {
    std::ostringstream s;
    s << "mesh is not closed (" << topo.boundary_edges << " boundary edges, " << topo.non_manifold_edges
      << " non-manifold edges): a solid needs a closed surface";
    return s.str();
  }
  return "";
}

openvdb::FloatGrid::Ptr meshSdf(const Mesh& mesh, const Eigen::Vector3d& index_origin, double dx, float ex_band,
                                openvdb::Int32Grid* index_grid) {
  std::vector<openvdb::Vec3s> pts(mesh.positions.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d q = (mesh.positions[i].cast<double>() - index_origin) / dx;
    pts[i] = openvdb::Vec3s(float(q.x()), float(q.y()), float(q.z()));
  }
  std::vector<openvdb::Vec3I> tris(mesh.triangles.size());
  for (std::size_t t = 0; t < tris.size(); ++t)
    tris[t] = openvdb::Vec3I(mesh.triangles[t].x(), mesh.triangles[t].y(), mesh.triangles[t].z());
  auto xform = openvdb::math::Transform::createLinearTransform(dx);
  xform->postTranslate(openvdb::Vec3d(index_origin.x(), index_origin.y(), index_origin.z()));
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(pts, tris);
  return openvdb::tools::meshToVolume<openvdb::FloatGrid>(adapter, *xform, ex_band,
                                                           std::numeric_limits<float>::max(), 0, index_grid);
}

bool overlapsGrid(const Mesh& mesh, const GridSpec& grid) {
  Eigen::Vector3f lo, hi;
  if (!boundingBox(mesh, &lo, &hi)) return false;
  const Eigen::Vector3d glo = grid.origin, ghi = grid.maxCorner();
  for (int a = 0; a < 3; ++a)
    if (hi[a] < glo[a] || lo[a] > ghi[a]) return false;
  return true;
}

}  // namespace

std::string rasterizeSolid(const Mesh& mesh, const GridSpec& grid, SolidField* out, int band_voxels) {
  initVdb();
  std::string err = checkMesh(mesh);
  if (!err.empty()) return err;
  if (!overlapsGrid(mesh, grid)) return "mesh lies entirely outside the fluid domain";
  const double dx = grid.dx;
  const float band = float(std::max(band_voxels, 2));
  openvdb::Int32Grid::Ptr index_grid = openvdb::Int32Grid::create(-1);
  openvdb::FloatGrid::Ptr sdf = meshSdf(mesh, grid.origin, dx, band, index_grid.get());
  if (!sdf || sdf->activeVoxelCount() == 0) return "mesh produced an empty signed distance field";

  SolidField f;
  const float far = float(band * dx);
  f.clear(grid, far);
  {
    auto acc = sdf->getConstAccessor();
    for (int k = 0; k <= grid.n.z(); ++k)
      for (int j = 0; j <= grid.n.y(); ++j)
        for (int i = 0; i <= grid.n.x(); ++i) f.phi(i, j, k) = acc.getValue(openvdb::Coord(i, j, k));
  }

  // Velocity extension: boundary values from the closest triangle of each surface point.
  const bool has_vel = mesh.hasVelocities();
  if (has_vel) {
    auto index_acc = index_grid->getConstAccessor();
    std::mutex acc_mutex;  // ValueAccessor caches are not thread-safe; FastSweeping runs in TBB
    const auto op = [&](const openvdb::Vec3R& xyz_index) -> openvdb::Vec3f {
      // OpenVDB 10.0.1 passes index-space coordinates here (ros-on-debian.md item 8).
      const openvdb::Coord ijk = openvdb::Coord::round(xyz_index);
      int tri = -1;
      {
        std::lock_guard<std::mutex> lock(acc_mutex);
        tri = index_acc.getValue(ijk);
        for (int d = 0; d < 27 && tri < 0; ++d) {
          const openvdb::Coord nb = ijk.offsetBy(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);
          tri = index_acc.getValue(nb);
        }
      }
      if (tri < 0 || tri >= int(mesh.triangles.size())) return openvdb::Vec3f(0.f);
      const Eigen::Vector3i t = mesh.triangles[std::size_t(tri)];
      const Eigen::Vector3d p = grid.origin + dx * Eigen::Vector3d(xyz_index[0], xyz_index[1], xyz_index[2]);
      Eigen::Vector3d bc;
      closestPointOnTriangle(p, Eigen::Vector3d(mesh.positions[t[0]].cast<double>()),
                             Eigen::Vector3d(mesh.positions[t[1]].cast<double>()),
                             Eigen::Vector3d(mesh.positions[t[2]].cast<double>()), &bc);
      if (!bc.allFinite()) bc = Eigen::Vector3d(1, 0, 0);  // degenerate triangle
      const Eigen::Vector3f v = float(bc[0]) * mesh.velocities[t[0]] + float(bc[1]) * mesh.velocities[t[1]] +
                                float(bc[2]) * mesh.velocities[t[2]];
      return openvdb::Vec3f(v.x(), v.y(), v.z());
    };
    auto result = openvdb::tools::sdfToSdfAndExt(*sdf, op, openvdb::Vec3f(0.f), 0.f, 1);
    openvdb::Vec3fGrid::Ptr ext = result.second;
    if (!ext) return "velocity extension failed";
    ext->setTransform(sdf->transform().copy());  // OpenVDB 10.0.1 returns an identity transform
    openvdb::tools::GridSampler<openvdb::Vec3fGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(
        ext->getConstAccessor(), ext->transform());
    const auto sample = [&](double i, double j, double k) { return sampler.isSample(openvdb::Vec3d(i, j, k)); };
    for (int k = 0; k < grid.n.z(); ++k)
      for (int j = 0; j < grid.n.y(); ++j)
        for (int i = 0; i <= grid.n.x(); ++i) f.u(i, j, k) = sample(i, j + 0.5, k + 0.5)[0];
    for (int k = 0; k < grid.n.z(); ++k)
      for (int j = 0; j <= grid.n.y(); ++j)
        for (int i = 0; i < grid.n.x(); ++i) f.v(i, j, k) = sample(i + 0.5, j, k + 0.5)[1];
    for (int k = 0; k <= grid.n.z(); ++k)
      for (int j = 0; j < grid.n.y(); ++j)
        for (int i = 0; i < grid.n.x(); ++i) f.w(i, j, k) = sample(i + 0.5, j + 0.5, k)[2];
  }
  // FastSweeping leaves +-inf where it cannot reach; a solid must never inject non-finite values.
  for (Array3f* a : {&f.u, &f.v, &f.w})
    for (float& x : a->a)
      if (!std::isfinite(x)) x = 0.f;
  for (float& x : f.phi.a)
    if (!std::isfinite(x)) x = far;
  *out = std::move(f);
  return "";
}

std::string meshInsideCells(const Mesh& mesh, const GridSpec& grid, Array3<unsigned char>* inside) {
  initVdb();
  std::string err = checkMesh(mesh);
  if (!err.empty()) return err;
  if (!overlapsGrid(mesh, grid)) return "mesh lies entirely outside the fluid domain";
  const Eigen::Vector3d centre0 = grid.origin + Eigen::Vector3d::Constant(0.5 * grid.dx);
  openvdb::FloatGrid::Ptr sdf = meshSdf(mesh, centre0, grid.dx, 2.f, nullptr);
  inside->resize(grid.n.x(), grid.n.y(), grid.n.z(), 0);
  auto acc = sdf->getConstAccessor();
  for (int k = 0; k < grid.n.z(); ++k)
    for (int j = 0; j < grid.n.y(); ++j)
      for (int i = 0; i < grid.n.x(); ++i) (*inside)(i, j, k) = acc.getValue(openvdb::Coord(i, j, k)) < 0.f ? 1 : 0;
  return "";
}

namespace {
openvdb::FloatGrid::Ptr denseToGrid(const Array3f& phi, const GridSpec& grid, bool level_set) {
  const float bg = level_set ? float(3.0 * grid.dx) : 0.f;
  openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(bg);
  auto xform = openvdb::math::Transform::createLinearTransform(grid.dx);
  const Eigen::Vector3d c0 = grid.origin + Eigen::Vector3d::Constant(0.5 * grid.dx);
  xform->postTranslate(openvdb::Vec3d(c0.x(), c0.y(), c0.z()));
  g->setTransform(xform);
  auto acc = g->getAccessor();
  for (int k = 0; k < phi.nz; ++k)
    for (int j = 0; j < phi.ny; ++j)
      for (int i = 0; i < phi.nx; ++i) {
        float v = phi(i, j, k);
        if (level_set) {
          v = std::clamp(v, -bg, bg);
          acc.setValue(openvdb::Coord(i, j, k), v);
        } else if (v != 0.f) {
          acc.setValue(openvdb::Coord(i, j, k), v);
        }
      }
  if (level_set) g->setGridClass(openvdb::GRID_LEVEL_SET);
  else g->setGridClass(openvdb::GRID_FOG_VOLUME);
  return g;
}
}  // namespace

void redistance(const GridSpec& grid, Array3f* phi, int band_voxels) {
  initVdb();
  if (!phi || phi->a.empty()) return;
  bool neg = false, pos = false;
  for (float v : phi->a) (v < 0.f ? neg : pos) = true;
  if (!neg || !pos) return;
  const float band = float(band_voxels * grid.dx);
  openvdb::FloatGrid::Ptr g = denseToGrid(*phi, grid, true);
  openvdb::FloatGrid::Ptr d = openvdb::tools::sdfToSdf(*g, 0.f, 1);
  if (!d) return;
  auto acc = d->getConstAccessor();
  for (int k = 0; k < phi->nz; ++k)
    for (int j = 0; j < phi->ny; ++j)
      for (int i = 0; i < phi->nx; ++i) {
        const float v = acc.getValue(openvdb::Coord(i, j, k));
        if (std::isfinite(v)) (*phi)(i, j, k) = std::clamp(v, -band, band);
      }
}

Mesh levelSetToMesh(const Array3f& phi_cells, const GridSpec& grid) {
  initVdb();
  bool any_in = false;
  for (float v : phi_cells.a) any_in |= v < 0.f;
  if (!any_in) return Mesh();
  // The level set lives at the cell centres, so a surface meshed from it alone closes half a cell
  // inside the domain walls (its volume short, by how much swinging with the wall contact;
  // docs/fluid.md). The walls are solid, not air: the level set is extended one cell beyond
  // every domain face (a copy of the wall cell), meshed, and the vertices beyond the walls are
  // moved onto the wall planes, so that liquid against a wall ends on it. The mesh stays closed
  // (only positions move); the part folded onto a wall plane may hold zero-area triangles.
  const int nx = phi_cells.nx, ny = phi_cells.ny, nz = phi_cells.nz;
  Array3f padded(nx + 2, ny + 2, nz + 2, 0.f);
  for (int k = 0; k < nz + 2; ++k)
    for (int j = 0; j < ny + 2; ++j)
      for (int i = 0; i < nx + 2; ++i)
        padded(i, j, k) = phi_cells(std::clamp(i - 1, 0, nx - 1), std::clamp(j - 1, 0, ny - 1), std::clamp(k - 1, 0, nz - 1));
  GridSpec pg = grid;
  pg.n = grid.n + Eigen::Vector3i::Constant(2);
  pg.origin = grid.origin - Eigen::Vector3d::Constant(grid.dx);
  openvdb::FloatGrid::Ptr g = denseToGrid(padded, pg, true);
  const Eigen::Vector3f lo = grid.origin.cast<float>(), hi = grid.maxCorner().cast<float>();
  return detail::meshZeroLevelSet(*g, &lo, &hi);
}

std::string writeVdb(const std::string& path, const GridSpec& grid,
                     const std::vector<std::pair<std::string, const Array3f*>>& fields) {
  initVdb();
  try {
    openvdb::GridPtrVec grids;
    for (const auto& f : fields) {
      if (!f.second || f.second->a.empty()) continue;
      const bool ls = f.first == "level_set";
      openvdb::FloatGrid::Ptr g = denseToGrid(*f.second, grid, ls);
      if (ls) openvdb::tools::signedFloodFill(g->tree());
      g->setName(f.first);
      grids.push_back(g);
    }
    openvdb::io::File file(path);
    file.write(grids);
    file.close();
  } catch (const std::exception& e) {
    return std::string("could not write ") + path + ": " + e.what();
  }
  return "";
}

}  // namespace fluid
}  // namespace fiv
