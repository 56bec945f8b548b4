// Anisotropic-kernel liquid surface (Yu & Turk 2010) and its mesh; OpenVDB for the distance
// transform and the meshing (kept in this translation unit).
#include "fluid_in_video/fluid/particle_surface.h"
#include "parallel.h"
#include "vdb_mesh.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tree/LeafManager.h>

#include <Eigen/Eigenvalues>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace fiv {
namespace fluid {

std::string ParticleSurfaceParams::validate() const {
  std::ostringstream e;
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size)) e << "voxel_size must be > 0 (m)";
  else if (!(neighbour_radius >= 1.5) || !std::isfinite(neighbour_radius)) e << "neighbour_radius must be >= 1.5 (spacings)";
  else if (!(kernel_radius > 0.0) || !std::isfinite(kernel_radius)) e << "kernel_radius must be > 0 (spacings)";
  else if (!(max_stretch >= 1.0) || !std::isfinite(max_stretch)) e << "max_stretch must be >= 1";
  else if (!(smoothing >= 0.0 && smoothing <= 1.0)) e << "smoothing must be in [0, 1]";
  else if (!(interior_fill > 0.0) || !std::isfinite(interior_fill)) e << "interior_fill must be > 0";
  else if (spray_neighbours < 0) e << "spray_neighbours must be >= 0";
  else if (!(droplet_radius > 0.0) || !std::isfinite(droplet_radius)) e << "droplet_radius must be > 0 (m)";
  else if (!(iso_value > 0.0 && iso_value < 1.0)) e << "iso_value must be in (0, 1)";
  else if (!(band_voxels >= 1.0) || !std::isfinite(band_voxels)) e << "band_voxels must be >= 1";
  return e.str();
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kKernelIntegral = 64.0 * kPi / 315.0;  // of (1 - |u|^2)^3 over the unit ball

using detail::initVdb;

// Points sorted into cubic cells of the neighbour radius (counting sort).
class Buckets {
 public:
  Buckets(const std::vector<Eigen::Vector3d>& pts, double cell) : cell_(cell) {
    lo_ = pts.front();
    Eigen::Vector3d hi = pts.front();
    for (const auto& p : pts) lo_ = lo_.cwiseMin(p), hi = hi.cwiseMax(p);
    n_ = ((hi - lo_) / cell).array().floor().cast<int>() + 1;
    start_.assign(std::size_t(n_.prod()) + 1, 0);
    std::vector<int> cell_of(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) ++start_[(cell_of[i] = index(cellOf(pts[i]))) + 1];
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    sorted_.resize(pts.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < pts.size(); ++i) sorted_[fill[cell_of[i]]++] = pts[i];
  }
  // The points in the 27 cells around p's, bucket by bucket, as at most 9 runs of the sorted
  // points (a row of three cells along x is one run): [runs[2k], runs[2k + 1]). Returns the count.
  int around(const Eigen::Vector3d& p, const Eigen::Vector3d* runs[18]) const {
    const Eigen::Vector3i c = cellOf(p);
    const Eigen::Vector3i lo = (c.array() - 1).max(0), hi = (c.array() + 1).min(n_.array() - 1);
    int n = 0;
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y) {
        const int row = index(Eigen::Vector3i(0, y, z));
        runs[2 * n] = sorted_.data() + start_[row + lo.x()];
        runs[2 * n + 1] = sorted_.data() + start_[row + hi.x() + 1];
        ++n;
      }
    return n;
  }

 private:
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const {
    return ((p - lo_) / cell_).array().floor().cast<int>().max(0).min(n_.array() - 1);
  }
  int index(const Eigen::Vector3i& c) const { return c.x() + n_.x() * (c.y() + n_.y() * c.z()); }
  double cell_;
  Eigen::Vector3d lo_;
  Eigen::Vector3i n_;
  std::vector<int> start_;
  std::vector<Eigen::Vector3d> sorted_;
};

// Number of points in the 3 x 3 x 3 cells of edge `cell` around each point's cell (a lattice of
// that spacing, offset so that its points sit at the cells' centres: 27).
std::vector<int> blockCounts(const std::vector<Eigen::Vector3d>& pts, double cell) {
  Eigen::Vector3d lo = pts.front(), hi = pts.front();
  for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo -= Eigen::Vector3d::Constant(1.5 * cell);  // half a cell, then one empty cell on each side
  const Eigen::Array3i dims = ((hi - lo) / cell).array().floor().cast<int>() + 2;
  const std::size_t sy = std::size_t(dims.x()), sz = sy * std::size_t(dims.y());
  auto index = [&](const Eigen::Vector3d& p) {
    const Eigen::Array3i c = ((p - lo) / cell).array().floor().cast<int>().min(dims - 1);
    return std::size_t(c.x()) + sy * std::size_t(c.y()) + sz * std::size_t(c.z());
  };
  std::vector<int> n(sz * std::size_t(dims.z()), 0), a(n.size(), 0), b(n.size(), 0);
  for (const auto& p : pts) ++n[index(p)];
  for (std::size_t q = sz; q + sz < n.size(); ++q) a[q] = n[q - 1] + n[q] + n[q + 1];
  for (std::size_t q = sz; q + sz < n.size(); ++q) b[q] = a[q - sy] + a[q] + a[q + sy];
  for (std::size_t q = sz; q + sz < n.size(); ++q) n[q] = b[q - sz] + b[q] + b[q + sz];
  std::vector<int> counts(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) counts[i] = n[index(pts[i])];
  return counts;
}

enum class Kind : unsigned char { kInterior, kSurface, kDrop };

// A kernel: centre, principal axes (columns) and the support radius along each (m).
struct Kernel {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;
  Eigen::Vector3d radii;
};

// Kernel of every point (Yu & Turk 2010, sections 4-5), weights w = 1 - (d/r)^3 within the
// neighbour radius r. Interior points (the 3 x 3 x 3 spacings around hold interior_fill of a
// lattice's 27): a round kernel of kernel_radius. Fewer than spray_neighbours within r: a drop.
// Others: the weighted covariance's eigenvalues, the small ones raised to 1/max_stretch of the
// largest, set the axes' lengths relative to the shortest, which gets kernel_radius (a sheet or
// a jet keeps the bulk's thickness across and is smoothed along itself); the centre moves
// `smoothing` of the way to the weighted mean.
std::vector<Kernel> kernels(const std::vector<Eigen::Vector3d>& pts, double spacing, const ParticleSurfaceParams& p,
                            std::vector<Kind>* kinds) {
  const double r = p.neighbour_radius * spacing, h = p.kernel_radius * spacing, r2 = r * r;
  const int full = int(std::ceil(p.interior_fill * 27.0));
  const std::vector<int> block = blockCounts(pts, spacing);
  const Buckets buckets(pts, r);
  std::vector<Kernel> out(pts.size());
  kinds->assign(pts.size(), Kind::kInterior);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 256), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d& xi = pts[i];
      Kernel& k = out[i];
      k.centre = xi;
      k.axes.setIdentity();
      k.radii.setConstant(h);
      if (block[i] >= full) continue;
      // The sums as plain doubles in a plain loop, so that they stay in registers (as Eigen
      // objects updated through a callback they went to memory at every neighbour); the same
      // products and sums as mean += w d, second += (w d) d^T.
      double wsum = 0.0, m[3] = {0, 0, 0}, sm[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      int count = -1;  // not the point itself
      const Eigen::Vector3d* runs[18];
      const int nruns = buckets.around(xi, runs);
      for (int run = 0; run < nruns; ++run)
        for (const Eigen::Vector3d* xj = runs[2 * run]; xj != runs[2 * run + 1]; ++xj) {
          const Eigen::Vector3d d = *xj - xi;
          const double d2 = d.squaredNorm();
          if (d2 >= r2) continue;  // the test below would fail too: no division for most candidates
          const double q2 = d2 / r2;
          if (q2 >= 1.0) continue;
          const double w = 1.0 - q2 * std::sqrt(q2);
          wsum += w;
          const double wd[3] = {w * d.x(), w * d.y(), w * d.z()};
          for (int a = 0; a < 3; ++a) {
            m[a] += wd[a];
            for (int b = 0; b < 3; ++b) sm[a][b] += wd[a] * d[b];
          }
          ++count;
        }
      Eigen::Vector3d mean(m[0], m[1], m[2]);
      Eigen::Matrix3d second;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) second(a, b) = sm[a][b];
      if (count < p.spray_neighbours) {
        (*kinds)[i] = Kind::kDrop;
        continue;
      }
      (*kinds)[i] = Kind::kSurface;
      mean /= wsum;
      k.centre = xi + p.smoothing * mean;
      const Eigen::Matrix3d cov = second / wsum - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(cov);
      const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);  // ascending
      const Eigen::Vector3d raised = ev.cwiseMax(std::max(ev.z(), 1e-30) / p.max_stretch);
      k.axes = es.eigenvectors();
      k.radii = h * raised / raised.x();
    }
  });
  return out;
}

// Particles plus their mirror images across the mirrored domain faces (within `reach` of a face;
// images of images across a second face fill the corners).
std::vector<Eigen::Vector3d> withMirrorImages(const std::vector<Eigen::Vector3d>& positions, const Eigen::Vector3d& lo,
                                              const Eigen::Vector3d& hi, const std::array<bool, 6>& faces, double reach) {
  std::vector<Eigen::Vector3d> pts = positions;
  for (int f = 0; f < 6; ++f) {
    if (!faces[f]) continue;
    const int axis = f / 2;
    const double plane = f % 2 ? hi[axis] : lo[axis];
    const std::size_t n = pts.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (std::abs(pts[i][axis] - plane) >= reach) continue;
      Eigen::Vector3d m = pts[i];
      m[axis] = 2.0 * plane - m[axis];
      pts.push_back(m);
    }
  }
  return pts;
}

// Volume of a level set on cells of edge v (cells smeared over one voxel, as the solver counts) as
// a function of a shift within +-v: cells deeper than 1.5 v count whole whatever the shift.
class ShiftedVolume {
 public:
  ShiftedVolume(const std::vector<float>& phi, double v) : v_(v) {
    for (float x : phi) {
      if (x <= -1.5 * v) ++deep_;
      else if (x < 1.5 * v) near_.push_back(x);
    }
  }
  double operator()(double shift) const {
    double sum = double(deep_);
    for (float x : near_) sum += std::clamp(0.5 - (double(x) - shift) / v_, 0.0, 1.0);
    return sum * v_ * v_ * v_;
  }

 private:
  double v_;
  std::size_t deep_ = 0;
  std::vector<float> near_;
};

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

VoxelGrid particleLevelSet(const std::vector<Eigen::Vector3d>& positions, double particle_spacing,
                           const Eigen::Vector3d& domain_min, const Eigen::Vector3d& domain_max,
                           const ParticleSurfaceParams& params, std::string* error, ParticleSurfaceStats* stats) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return VoxelGrid();
  };
  const std::string perr = params.validate();
  if (!perr.empty()) return fail("particle surface params: " + perr);
  if (!(particle_spacing > 0.0) || !std::isfinite(particle_spacing)) return fail("particle spacing must be > 0 (m)");
  if (!domain_min.allFinite() || !domain_max.allFinite() || !(domain_max.array() > domain_min.array()).all())
    return fail("the domain box is empty or not finite");
  for (const auto& x : positions)
    if (!x.allFinite()) return fail("a particle position is not finite");
  const auto t0 = Clock::now();

  const double v = params.voxel_size;
  const float band = float(params.band_voxels * v);
  VoxelGrid g;
  g.quantity = "level_set";
  g.voxel_size = float(v);
  g.background = band;
  g.origin = (domain_min + Eigen::Vector3d::Constant(0.5 * v)).cast<float>();
  const Eigen::Vector3i dims = ((domain_max - domain_min) / v).array().ceil().cast<int>().max(1);
  g.resize(dims, band);
  ParticleSurfaceStats st;
  st.particles = positions.size();
  if (positions.empty()) {
    if (stats) *stats = st;
    return g;
  }

  // Kernels of the particles and of their mirror images (within the neighbourhood and a round
  // kernel of a mirrored face).
  const double h = params.kernel_radius * particle_spacing;
  const std::vector<Eigen::Vector3d> pts = withMirrorImages(positions, domain_min, domain_max, params.mirror_faces,
                                                            params.neighbour_radius * particle_spacing + h);
  st.mirror_images = pts.size() - positions.size();
  std::vector<Kind> kinds;
  const std::vector<Kernel> ks = kernels(pts, particle_spacing, params, &kinds);
  for (std::size_t i = 0; i < positions.size(); ++i)
    ++(kinds[i] == Kind::kInterior ? st.interior : kinds[i] == Kind::kSurface ? st.surface : st.drops);
  const double t_kernels = msSince(t0);

  // Volume fraction at the cell centres of a work grid padded by twice the band and two voxels on
  // every side: each kernel (1 - q^2)^3 carries one particle's volume.
  const int pad = 2 * int(std::ceil(params.band_voxels)) + 2;
  const Eigen::Vector3i wdims = dims + Eigen::Vector3i::Constant(2 * pad);
  const Eigen::Vector3d wlo = domain_min - Eigen::Vector3d::Constant(pad * v);
  const std::size_t wsize = std::size_t(wdims.prod());
  auto windex = [&](int x, int y, int z) {
    return std::size_t(x) + std::size_t(wdims.x()) * (std::size_t(y) + std::size_t(wdims.y()) * std::size_t(z));
  };
  const double mass = std::pow(particle_spacing, 3) / kKernelIntegral;
  // Fixed chunks of particles, each into its own buffer, added in chunk order: the same sums
  // whatever the number of threads (the threaded pipeline must equal the one-thread run).
  constexpr int kChunks = 4;
  std::vector<std::vector<float>> partial(kChunks);
  tbb::parallel_for(0, kChunks, [&](int chunk) {
    std::vector<float>& rho = partial[chunk];
    rho.assign(wsize, 0.f);
    const std::size_t first = ks.size() * chunk / kChunks, last = ks.size() * (chunk + 1) / kChunks;
    for (std::size_t i = first; i != last; ++i) {
      if (kinds[i] == Kind::kDrop) continue;
      const Kernel& k = ks[i];
      const Eigen::Matrix3d to_unit = k.radii.cwiseInverse().asDiagonal() * k.axes.transpose();
      const double weight = mass / k.radii.prod();
      const Eigen::Vector3d half = (k.axes * k.radii.asDiagonal()).rowwise().norm();
      const Eigen::Vector3d c = (k.centre - wlo) / v - Eigen::Vector3d::Constant(0.5);
      const Eigen::Vector3i lo = (c - half / v).array().ceil().cast<int>().max(0);
      const Eigen::Vector3i hi = (c + half / v).array().floor().cast<int>().min(wdims.array() - 1);
      for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y) {
          float* row = rho.data() + windex(0, y, z);
          for (int x = lo.x(); x <= hi.x(); ++x) {
            const double q2 = (to_unit * (v * (Eigen::Vector3d(x, y, z) - c))).squaredNorm();
            if (q2 >= 1.0) continue;
            const double s = 1.0 - q2;
            row[x] += float(weight * s * s * s);
          }
        }
    }
  });
  std::vector<float> rho = std::move(partial[0]);
  constexpr std::size_t kBlock = 1 << 14;
  detail::parallelFor(std::ptrdiff_t((wsize + kBlock - 1) / kBlock), [&](std::ptrdiff_t blk) {
    const std::size_t first = std::size_t(blk) * kBlock, last = std::min(wsize, first + kBlock);
    for (int chunk = 1; chunk < kChunks; ++chunk)
      for (std::size_t q = first; q < last; ++q) rho[q] += partial[chunk][q];
  });
  // Across a mirrored face the padding holds the mirror image of the field, so that the
  // redistancing sees the liquid go on across the face.
  for (int f = 0; f < 6; ++f) {
    if (!params.mirror_faces[f]) continue;
    const int axis = f / 2;
    const int face = f % 2 ? pad + int(std::lround((domain_max[axis] - domain_min[axis]) / v)) : pad;  // first cell past it
    // The cells beyond the face (c[axis] < face below, >= face above) whose image lies in the grid.
    Eigen::Array3i first(0, 0, 0), last = wdims.array();
    if (f % 2) first[axis] = face, last[axis] = std::min(wdims[axis], 2 * face);
    else first[axis] = std::max(0, 2 * face - wdims[axis]), last[axis] = face;
    detail::parallelFor(std::max(0, last.z() - first.z()), [&](std::ptrdiff_t dz) {
      const int z = first.z() + int(dz);
      for (int y = first.y(); y < last.y(); ++y)
        for (int x = first.x(); x < last.x(); ++x) {
          Eigen::Array3i m(x, y, z);
          m[axis] = 2 * face - 1 - m[axis];
          rho[windex(x, y, z)] = rho[windex(m.x(), m.y(), m.z())];
        }
    }, 1);
  }
  const double t_splat = msSince(t0);

  // Signed distance of the iso-surface: OpenVDB fast sweeping over the cells within band voxels
  // (chessboard) of a crossing (a cell next to one on the other side of the iso value). The ring
  // one voxel beyond holds the volume fraction as inactive values, so that the sweep finds no
  // crossing at the region's edge; only the domain's cells are the output, clamped to the band,
  // the others +-band by their side.
  const float iso = float(params.iso_value);
  detail::parallelFor(dims.z(), [&](std::ptrdiff_t z) {
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) g.at(x, y, int(z)) = rho[windex(x + pad, y + pad, int(z) + pad)] > iso ? -band : band;
  }, 1);
  initVdb();
  openvdb::FloatGrid::Ptr fog = openvdb::FloatGrid::create(0.f);
  auto xform = openvdb::math::Transform::createLinearTransform(v);
  xform->postTranslate(openvdb::Vec3d(g.origin.x(), g.origin.y(), g.origin.z()));
  fog->setTransform(xform);
  // The crossings per plane on the threads, then into the tree.
  std::vector<std::vector<openvdb::Coord>> crossings(std::size_t(std::max(0, wdims.z() - 1)));
  detail::parallelFor(wdims.z() - 1, [&](std::ptrdiff_t zi) {
    const int z = int(zi);
    std::vector<openvdb::Coord>& out = crossings[std::size_t(z)];
    for (int y = 0; y + 1 < wdims.y(); ++y)
      for (int x = 0; x + 1 < wdims.x(); ++x) {
        const std::size_t q = windex(x, y, z);
        const bool in = rho[q] > iso;
        const std::size_t next[3] = {q + 1, q + std::size_t(wdims.x()), q + std::size_t(wdims.x()) * wdims.y()};
        for (int a = 0; a < 3; ++a)
          if ((rho[next[a]] > iso) != in) {
            out.emplace_back(x - pad, y - pad, z - pad);
            out.emplace_back(x - pad + (a == 0), y - pad + (a == 1), z - pad + (a == 2));
          }
      }
  }, 1);
  bool any_crossing = false;
  {
    auto acc = fog->getAccessor();
    for (const auto& plane : crossings)
      for (const openvdb::Coord& c : plane) acc.setValueOn(c), any_crossing = true;
  }
  if (any_crossing) {
    const int b = int(std::ceil(params.band_voxels));
    openvdb::tools::dilateActiveValues(fog->tree(), b, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    openvdb::MaskGrid kept(false);  // the cells within the band of a crossing
    kept.topologyUnion(*fog);
    openvdb::tools::dilateActiveValues(fog->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    // Every voxel of the region's leaves takes its volume fraction (0 beyond the work grid); only
    // the band stays active.
    using FloatLeaf = openvdb::FloatGrid::TreeType::LeafNodeType;
    openvdb::tree::LeafManager<openvdb::FloatGrid::TreeType> fog_leaves(fog->tree());
    fog_leaves.foreach([&](FloatLeaf& leaf, std::size_t) {
      for (auto it = leaf.beginValueAll(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        const int x = c.x() + pad, y = c.y() + pad, z = c.z() + pad;
        const bool inside = x >= 0 && y >= 0 && z >= 0 && x < wdims.x() && y < wdims.y() && z < wdims.z();
        it.setValue(inside ? rho[windex(x, y, z)] : 0.f);
      }
      const openvdb::MaskGrid::TreeType::LeafNodeType* band_leaf = kept.tree().probeConstLeaf(leaf.origin());
      if (band_leaf) leaf.setValueMask(band_leaf->getValueMask());
      else leaf.setValuesOff();
    });
    const openvdb::FloatGrid::Ptr sdf = openvdb::tools::fogToSdf(*fog, iso);
    openvdb::tree::LeafManager<const openvdb::FloatGrid::TreeType> sdf_leaves(sdf->tree());
    sdf_leaves.foreach([&](const FloatLeaf& leaf, std::size_t) {
      const openvdb::MaskGrid::TreeType::LeafNodeType* band_leaf = kept.tree().probeConstLeaf(leaf.origin());
      if (!band_leaf) return;
      for (auto it = leaf.cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= dims.x() || c.y() >= dims.y() || c.z() >= dims.z()) continue;
        if (band_leaf->isValueOn(it.pos()) && std::isfinite(*it)) g.at(c.x(), c.y(), c.z()) = std::clamp(*it, -band, band);
      }
    });
  }
  const double t_sdf = msSince(t0);

  // Optionally one shift of the kernels' surface so that it holds their particles' volume:
  // V(shift) is non-decreasing, bisection within a voxel.
  if (params.volume_matched && any_crossing) {
    const double target = double(st.interior + st.surface) * std::pow(particle_spacing, 3);
    const ShiftedVolume volume(g.data, v);
    double lo = -v, hi = v;
    if (volume(lo) <= target && volume(hi) >= target) {
      for (int it = 0; it < 24; ++it) {
        const double mid = 0.5 * (lo + hi);
        (volume(mid) < target ? lo : hi) = mid;
      }
      st.iso_shift = 0.5 * (lo + hi);
      for (float& d : g.data) d = std::clamp(float(d - st.iso_shift), -band, band);
    }
  }

  // Drops (spray): spheres of droplet_radius.
  const double rd = params.droplet_radius;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (kinds[i] != Kind::kDrop) continue;
    const Eigen::Vector3d c = (positions[i] - domain_min) / v - Eigen::Vector3d::Constant(0.5);
    const double ext = (rd + band) / v;
    const Eigen::Vector3i a = (c.array() - ext).ceil().cast<int>().max(0);
    const Eigen::Vector3i b = (c.array() + ext).floor().cast<int>().min(dims.array() - 1);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          float& cell = g.at(x, y, z);
          cell = std::max(std::min(cell, float(v * (Eigen::Vector3d(x, y, z) - c).norm() - rd)), -band);
        }
  }
  st.kernels_ms = t_kernels;
  st.splat_ms = t_splat - t_kernels;
  st.sdf_ms = t_sdf - t_splat;
  st.total_ms = msSince(t0);
  if (stats) *stats = st;
  return g;
}

VoxelGrid liquidSurfaceLevelSet(const FluidSolver& solver, const ParticleSurfaceParams& params, std::string* error,
                                ParticleSurfaceStats* stats) {
  const FluidParams& fp = solver.params();
  ParticleSurfaceParams p = params;
  p.mirror_faces[5] = p.mirror_faces[5] && !fp.open_top;
  return particleLevelSet(solver.particlePositions(), fp.voxel_size / fp.particles_per_axis, solver.grid().origin,
                          solver.grid().maxCorner(), p, error, stats);
}

Mesh levelSetSurface(const VoxelGrid& ls) {
  bool any_in = false;
  for (float x : ls.data) any_in |= x < 0.f;
  if (!any_in) return Mesh();
  initVdb();
  // Padded by one cell of the background so that the mesh closes at the grid's faces.
  openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(ls.background);
  auto xform = openvdb::math::Transform::createLinearTransform(ls.voxel_size);
  xform->postTranslate(openvdb::Vec3d(ls.origin.x(), ls.origin.y(), ls.origin.z()));
  g->setTransform(xform);
  {
    auto acc = g->getAccessor();
    for (int z = -1; z <= ls.dims.z(); ++z)
      for (int y = -1; y <= ls.dims.y(); ++y)
        for (int x = -1; x <= ls.dims.x(); ++x) {
          const bool in = x >= 0 && y >= 0 && z >= 0 && x < ls.dims.x() && y < ls.dims.y() && z < ls.dims.z();
          acc.setValue(openvdb::Coord(x, y, z), in ? ls.at(x, y, z) : ls.background);
        }
  }
  g->setGridClass(openvdb::GRID_LEVEL_SET);
  return detail::meshZeroLevelSet(*g);
}

}  // namespace fluid
}  // namespace fiv
