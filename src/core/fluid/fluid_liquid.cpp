// FluidSolver's liquid step: FLIP/PIC particles, the particle-density level set with its
// volume-matching iso-shift, the implicit density projection, emitters and viscosity.
// The particle passes stream through the particles sorted by cell (sortParticles) on the TBB
// threads; the velocity splat works on slabs of cells two apart at a time (no two threads write
// the same face), the density splat of the moved particles on two halves added in order.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "mac_block.h"
#include "parallel.h"
#include "solver_util.h"
#include "splat_block.h"

#include <tbb/task_arena.h>

#include <Eigen/Geometry>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace fiv {
namespace fluid {

using detail::emitOverlap;
using detail::kMacBlock;
using detail::macVelocityBlock;
using detail::orderedSum;
using detail::parallelFor;
using detail::parallelMax;
using detail::scatter;
using detail::split;
using detail::Split;

namespace {

// a -= x, entry by entry on the threads.
void subtract(Array3f* a, float x) {
  const std::size_t n = a->a.size(), block = 16384;
  float* d = a->a.data();
  detail::parallelFor(std::ptrdiff_t((n + block - 1) / block), [&](std::ptrdiff_t b) {
    for (std::size_t q = std::size_t(b) * block; q < std::min(n, std::size_t(b + 1) * block); ++q) d[q] -= x;
  });
}

// Slab thickness (cells) of the parallel velocity splat: a particle writes within 1 cell of its own
// and its mirror image within 3, so slabs two apart (16 cells) never write the same entry.
constexpr int kSlabCells = 8;
constexpr std::ptrdiff_t kParticleBlock = 2048;  // particles per work item of the gather passes
constexpr int kDensityChunks = 4;                 // fixed chunks (own buffers) of the advection pass's density splat
constexpr float kMinFaceWeight = 1e-6f;           // P2G weight sum above which a face carries the particles' velocity

std::ptrdiff_t blocks(std::size_t n) { return std::ptrdiff_t((n + kParticleBlock - 1) / kParticleBlock); }

// Fills faces not marked valid by averaging valid 6-neighbours, `layers` times; *valid ends up
// marking the filled faces too. Within a layer only the faces valid before it count (new ones
// are marked 2 until the layer is done). The first layer scans every face; later ones only the
// neighbours of the faces the layer before filled (front[k]: those of plane k), so the cost
// follows the liquid's surface, not the domain. Each plane is filled by one task; a mark read in
// another plane is 1 or not 1 whatever that plane's task does meanwhile (it only turns 0 into 2).
void extrapolate(Array3f* f, Array3<unsigned char>* valid, int layers, std::vector<std::vector<std::size_t>>* front,
                 std::vector<std::vector<std::size_t>>* next) {
  Array3<unsigned char>& m = *valid;
  const int nx = f->nx, ny = f->ny, nz = f->nz;
  const std::size_t sy = std::size_t(nx), sz = std::size_t(nx) * ny;
  front->resize(std::size_t(nz));
  next->resize(std::size_t(nz));
  unsigned char* mk = m.a.data();
  const auto load = [&](std::size_t q) { return __atomic_load_n(mk + q, __ATOMIC_RELAXED); };
  // Fills face q (plane k) from its valid neighbours when it has any.
  const auto fill = [&](std::size_t q, int i, int j, int k, std::vector<std::size_t>* out) {
    double s = 0;
    int c = 0;
    if (i > 0 && load(q - 1) == 1) s += f->a[q - 1], ++c;
    if (i + 1 < nx && load(q + 1) == 1) s += f->a[q + 1], ++c;
    if (j > 0 && load(q - sy) == 1) s += f->a[q - sy], ++c;
    if (j + 1 < ny && load(q + sy) == 1) s += f->a[q + sy], ++c;
    if (k > 0 && load(q - sz) == 1) s += f->a[q - sz], ++c;
    if (k + 1 < nz && load(q + sz) == 1) s += f->a[q + sz], ++c;
    if (!c) return;
    f->a[q] = float(s / c);
    __atomic_store_n(mk + q, (unsigned char)2, __ATOMIC_RELAXED);
    out->push_back(q);
  };
  for (int l = 0; l < layers; ++l) {
    parallelFor(nz, [&](std::ptrdiff_t kk) {
      const int k = int(kk);
      std::vector<std::size_t>& out = (*next)[std::size_t(k)];
      out.clear();
      if (l == 0) {
        for (int j = 0; j < ny; ++j) {
          // fill() only where a neighbour is valid (1): the other faces, most of the air, are passed
          // over on the marks alone (a mark read as 1 stays 1 while the other planes fill).
          const bool ym = j > 0, yp = j + 1 < ny, zm = k > 0, zp = k + 1 < nz;
          for (int i = 0; i < nx; ++i) {
            const std::size_t q = std::size_t(i) + sy * j + sz * k;
            if (mk[q]) continue;
            const bool near = (i > 0 && load(q - 1) == 1) || (i + 1 < nx && load(q + 1) == 1) ||
                              (ym && load(q - sy) == 1) || (yp && load(q + sy) == 1) || (zm && load(q - sz) == 1) ||
                              (zp && load(q + sz) == 1);
            if (near) fill(q, i, j, k, &out);
          }
        }
        return;
      }
      // Candidates: the unfilled neighbours in plane k of the faces filled by the last layer.
      const auto visit = [&](std::size_t q) {
        if (mk[q]) return;
        const int i = int(q % sy), j = int((q / sy) % std::size_t(ny));
        fill(q, i, j, k, &out);
      };
      for (std::size_t q : (*front)[std::size_t(k)]) {
        const int i = int(q % sy), j = int((q / sy) % std::size_t(ny));
        if (i > 0) visit(q - 1);
        if (i + 1 < nx) visit(q + 1);
        if (j > 0) visit(q - sy);
        if (j + 1 < ny) visit(q + sy);
      }
      if (k > 0)
        for (std::size_t q : (*front)[std::size_t(k) - 1]) visit(q + sz);
      if (k + 1 < nz)
        for (std::size_t q : (*front)[std::size_t(k) + 1]) visit(q - sz);
    });
    std::size_t filled = 0;
    for (const auto& v : *next) filled += v.size();
    if (filled == 0) break;
    parallelFor(nz, [&](std::ptrdiff_t k) {
      for (std::size_t q : (*next)[std::size_t(k)]) mk[q] = 1;
    });
    front->swap(*next);
  }
}

// P2G of one velocity component: adds (value, 1) * weight to the (weighted sum, weight sum) pair
// of the 8 faces around base (i, j, k) of a face array of dims nx x ny x nz (acc: the pairs side
// by side, so that the two faces along x are one 4-float add); faces outside are skipped.
inline void scatterPair(float* acc, int nx, int ny, int nz, int i, int j, int k, double fx, double fy, double fz,
                        float value) {
  const float wx[2] = {float(1 - fx), float(fx)}, wy[2] = {float(1 - fy), float(fy)}, wz[2] = {float(1 - fz), float(fz)};
  const std::size_t sy = std::size_t(nx), sz = sy * std::size_t(ny);
  if (i >= 0 && j >= 0 && k >= 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz) {
    float* d = acc + 2 * (std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k));
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj) {
        const float wzy = wz[dk] * wy[dj], w0 = wzy * wx[0], w1 = wzy * wx[1];
        Eigen::Map<Eigen::Array4f> row(d + 2 * (sy * std::size_t(dj) + sz * std::size_t(dk)));
        row += Eigen::Array4f(w0 * value, w0, w1 * value, w1);
      }
    return;
  }
  for (int dk = 0; dk < 2; ++dk) {
    if (k + dk < 0 || k + dk >= nz) continue;
    for (int dj = 0; dj < 2; ++dj) {
      if (j + dj < 0 || j + dj >= ny) continue;
      const float wzy = wz[dk] * wy[dj];
      for (int di = 0; di < 2; ++di) {
        if (i + di < 0 || i + di >= nx) continue;
        const float wgt = wzy * wx[di];
        float* d = acc + 2 * (std::size_t(i + di) + sy * std::size_t(j + dj) + sz * std::size_t(k + dk));
        d[0] += wgt * value;
        d[1] += wgt;
      }
    }
  }
}

}  // namespace

// ------------------------------------------------------------------------------------------
// Particle order

// Stable counting sort by a cell key in slab order: slab (kSlabCells cells along y or z, the longer)
// first, then the cell inside the slab with x fastest. Stable, so the order is unique whatever the
// number of threads: each thread counts and places one contiguous chunk of the particles.
void FluidSolver::sortParticles() {
  Scratch& S = scratch_;
  ParticleArrays& P = particles_;
  const std::size_t n = P.size();
  const Eigen::Vector3i N = grid_.n;
  const int a = N.z() > N.y() ? 2 : 1;  // slabs across y or z keep the x rows whole
  const int nslabs = (N[a] + kSlabCells - 1) / kSlabCells;
  Eigen::Vector3i L = N;
  L[a] = kSlabCells;
  const std::size_t slab_keys = std::size_t(L.x()) * L.y() * L.z(), nkeys = slab_keys * nslabs;
  S.slab_axis = a;
  S.key.resize(n);
  const double inv = 1.0 / grid_.dx;
  parallelFor(blocks(n), [&](std::ptrdiff_t b) {
    const std::size_t e = std::min(n, std::size_t(b + 1) * kParticleBlock);
    for (std::size_t p = std::size_t(b) * kParticleBlock; p < e; ++p) {
      const Eigen::Vector3d g = (P.position(p) - grid_.origin) * inv;
      int c[3];
      for (int d = 0; d < 3; ++d) c[d] = std::clamp(detail::floorInt(g[d]), 0, N[d] - 1);
      const int s = c[a] / kSlabCells;
      c[a] -= s * kSlabCells;
      S.key[p] = std::uint32_t(std::size_t(s) * slab_keys + std::size_t(c[0]) + std::size_t(L.x()) * (std::size_t(c[1]) + std::size_t(L.y()) * c[2]));
    }
  });
  const int chunks = std::max(1, std::min<int>(tbb::this_task_arena::max_concurrency(), int(n / 4096) + 1));
  const auto chunkBegin = [&](int c) { return n * std::size_t(c) / std::size_t(chunks); };
  S.count.assign(std::size_t(chunks) * nkeys, 0);
  parallelFor(chunks, [&](std::ptrdiff_t c) {
    std::uint32_t* cnt = S.count.data() + std::size_t(c) * nkeys;
    for (std::size_t p = chunkBegin(int(c)); p < chunkBegin(int(c) + 1); ++p) ++cnt[S.key[p]];
  }, 1);
  // Offsets: key-major, chunk-minor (stable), by blocks of keys.
  const std::size_t kb = 4096, nb = (nkeys + kb - 1) / kb;
  S.offsets.resize(nb + 1);
  parallelFor(std::ptrdiff_t(nb), [&](std::ptrdiff_t b) {
    std::size_t t = 0;
    for (std::size_t key = std::size_t(b) * kb; key < std::min(nkeys, std::size_t(b + 1) * kb); ++key)
      for (int c = 0; c < chunks; ++c) t += S.count[std::size_t(c) * nkeys + key];
    S.offsets[std::size_t(b) + 1] = t;
  });
  S.offsets[0] = 0;
  for (std::size_t b = 0; b < nb; ++b) S.offsets[b + 1] += S.offsets[b];
  parallelFor(std::ptrdiff_t(nb), [&](std::ptrdiff_t b) {
    std::size_t run = S.offsets[std::size_t(b)];
    for (std::size_t key = std::size_t(b) * kb; key < std::min(nkeys, std::size_t(b + 1) * kb); ++key)
      for (int c = 0; c < chunks; ++c) {
        std::uint32_t& x = S.count[std::size_t(c) * nkeys + key];
        const std::uint32_t t = x;
        x = std::uint32_t(run);
        run += t;
      }
  });
  S.slab_start.resize(std::size_t(nslabs) + 1);
  for (int s = 0; s < nslabs; ++s) S.slab_start[std::size_t(s)] = S.count[std::size_t(s) * slab_keys];
  S.slab_start[std::size_t(nslabs)] = n;
  S.sorted.resize(n);
  parallelFor(chunks, [&](std::ptrdiff_t c) {
    std::uint32_t* off = S.count.data() + std::size_t(c) * nkeys;
    for (std::size_t p = chunkBegin(int(c)); p < chunkBegin(int(c) + 1); ++p) {
      const std::uint32_t dst = off[S.key[p]]++;
      for (int d = 0; d < 3; ++d) {
        S.sorted.x[d][dst] = P.x[d][p];
        S.sorted.v[d][dst] = P.v[d][p];
      }
    }
  }, 1);
  P.swap(S.sorted);
}

// ------------------------------------------------------------------------------------------
// Particles to grid

void FluidSolver::particlesToGrid() {
  const detail::GridMap gm(grid_);
  Scratch& S = scratch_;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  Array3f* comp[3] = {&u_, &v_, &w_};
  Array3<unsigned char>* mark[3] = {&S.mu, &S.mv, &S.mw};
  float* acc[3];
  for (int a = 0; a < 3; ++a) {
    const Array3f& c = *comp[a];
    detail::parallelAssign(&S.p2g[a], 2 * c.a.size(), 0.f);
    acc[a] = S.p2g[a].data();
    detail::parallelAssign(mark[a], c.nx, c.ny, c.nz, (unsigned char)0);
  }
  detail::parallelAssign(&S.rho, nx, ny, nz, 0.f);
  const double inv = 1.0 / grid_.dx, n3 = std::pow(double(params_.particles_per_axis), 3);
  const double h = 0.25 * grid_.dx;
  // A particle next to a wall (its blocks fold at the wall), the per-particle way.
  const auto splatAtWall = [&](std::size_t p) {
    const Split s = split((particles_.position(p) - grid_.origin) * inv);
    const Eigen::Vector3d vel = particles_.velocity(p);
    scatterPair(acc[0], nx + 1, ny, nz, s.i0[0], s.ih[1], s.ih[2], s.f0[0], s.fh[1], s.fh[2], float(vel.x()));
    scatterPair(acc[1], nx, ny + 1, nz, s.ih[0], s.i0[1], s.ih[2], s.fh[0], s.f0[1], s.fh[2], float(vel.y()));
    scatterPair(acc[2], nx, ny, nz + 1, s.ih[0], s.ih[1], s.i0[2], s.fh[0], s.fh[1], s.f0[2], float(vel.z()));
    scatter(S.rho, s.ih[0], s.ih[1], s.ih[2], s.fh[0], s.fh[1], s.fh[2], float(1.0 / n3));
  };
  // Mirror image across a nearby solid surface: the solid reads as liquid-filled there too, so
  // that the free surface meets solids without a dip (skipped where the cell is far from solids).
  const auto splatMirror = [&](std::size_t p) {
    const Eigen::Vector3d x = particles_.position(p);
    const double phi = detail::solidPhi(gm, solid_.phi, x);
    if (phi < 0 || phi >= grid_.dx) return;
    Eigen::Vector3d g(detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(h, 0, 0)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(h, 0, 0)),
                      detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(0, h, 0)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(0, h, 0)),
                      detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(0, 0, h)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(0, 0, h)));
    const double gn = g.norm();
    if (gn < 1e-12) return;
    const Split m = split((x - 2 * phi * g / gn - grid_.origin) * inv);
    scatter(S.rho, m.ih[0], m.ih[1], m.ih[2], m.fh[0], m.fh[1], m.fh[2], float(1.0 / n3));
  };
  // Offsets of the rows (dj, dk) of a 2x2x2 block in the pair arrays of u, v, w and in the cells.
  std::size_t row[4][4];
  for (int a = 0; a < 4; ++a) {
    const std::size_t sy = std::size_t(nx + (a == 0)), sz = sy * std::size_t(ny + (a == 1));
    for (int r = 0; r < 4; ++r) row[a][r] = (a < 3 ? 2 : 1) * (sy * std::size_t(r & 1) + sz * std::size_t(r >> 1));
  }
  const float dval = float(1.0 / n3);
  const std::ptrdiff_t nslabs = std::ptrdiff_t(S.slab_start.size()) - 1;
  for (int phase = 0; phase < 2; ++phase)
    parallelFor((nslabs - phase + 1) / 2, [&](std::ptrdiff_t t) {
      const std::size_t s = std::size_t(2 * t + phase);
      // Blocks of particles: weights across the block (splatBlock), the adds in particle order.
      double pos[3][kMacBlock] = {}, vel[3][kMacBlock] = {};
      detail::SplatBlock blk;
      for (std::size_t p0 = S.slab_start[s]; p0 < S.slab_start[s + 1]; p0 += kMacBlock) {
        const std::size_t nb = std::min<std::size_t>(kMacBlock, S.slab_start[s + 1] - p0);
        for (int a = 0; a < 3; ++a)
          for (std::size_t e = 0; e < nb; ++e) {
            pos[a][e] = particles_.x[a][p0 + e];
            vel[a][e] = particles_.v[a][p0 + e];
          }
        detail::splatBlock(gm, pos, vel, dval, &blk);
        for (std::size_t e = 0; e < nb; ++e) {
          if (blk.inside[e]) {
            for (int c = 0; c < 3; ++c) {
              float* d = acc[c] + 2 * std::size_t(blk.base[c][e]);
              for (int r = 0; r < 4; ++r)
                Eigen::Map<Eigen::Array4f>(d + row[c][r]) += Eigen::Map<const Eigen::Array4f>(blk.pair[c][r][e]);
            }
            float* d = S.rho.a.data() + std::size_t(blk.base[3][e]);
            for (int r = 0; r < 4; ++r) {
              d[row[3][r]] += blk.density[r][0][e];
              d[row[3][r] + 1] += blk.density[r][1][e];
            }
          } else {
            splatAtWall(p0 + e);
          }
          if (cell_phi_min_.a[std::size_t(blk.cell[e])] < float(grid_.dx)) splatMirror(p0 + e);
        }
      }
    }, 1);
  if (bandActive()) {  // the interior's virtual particles (interiorToGrid)
    for (int a = 0; a < 3; ++a) {
      const Array3f& W = S.nb_w[a];
      const Array3f& U = S.nb_u[a];
      float* pair = acc[a];
      parallelFor(W.nz, [&](std::ptrdiff_t k) {
        const std::size_t b = std::size_t(k) * W.nx * W.ny, e = b + std::size_t(W.nx) * W.ny;
        for (std::size_t q = b; q < e; ++q)
          if (W.a[q] > 0.f) pair[2 * q] += W.a[q] * U.a[q], pair[2 * q + 1] += W.a[q];
      });
    }
    parallelFor(nz, [&](std::ptrdiff_t k) {
      const std::size_t b = std::size_t(k) * nx * ny, e = b + std::size_t(nx) * ny;
      for (std::size_t q = b; q < e; ++q) S.rho.a[q] += S.nb_rho.a[q];
    });
  }
  for (int a = 0; a < 3; ++a) {
    Array3f& f = *comp[a];
    const float* sum = acc[a];
    Array3<unsigned char>& mk = *mark[a];
    parallelFor(f.nz, [&](std::ptrdiff_t k) {
      const std::size_t b = std::size_t(k) * f.nx * f.ny, e = b + std::size_t(f.nx) * f.ny;
      for (std::size_t q = b; q < e; ++q) {
        const float ws = sum[2 * q + 1];
        const bool any = ws > kMinFaceWeight;
        f.a[q] = any ? sum[2 * q] / ws : 0.f;
        mk.a[q] = any;
      }
    });
  }
}

void FluidSolver::particleDensity(Array3f* plain, Array3f* images, Array3f* tmp_plain, Array3f* tmp_images) const {
  const detail::GridMap gm(grid_);
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  const std::size_t n = particles_.size();
  Array3f* P[2] = {plain, tmp_plain};
  Array3f* I[2] = {images, tmp_images};
  const double inv = 1.0 / grid_.dx, n3 = std::pow(double(params_.particles_per_axis), 3), h = 0.25 * grid_.dx;
  parallelFor(2, [&](std::ptrdiff_t half) {
    Array3f& rho = *P[half];
    rho.resize(nx, ny, nz, 0.f);
    if (images) I[half]->resize(nx, ny, nz, 0.f);
    for (std::size_t p = n * std::size_t(half) / 2; p < n * std::size_t(half + 1) / 2; ++p) {
      const Eigen::Vector3d x = particles_.position(p);
      const Split s = split((x - grid_.origin) * inv);
      scatter(rho, s.ih[0], s.ih[1], s.ih[2], s.fh[0], s.fh[1], s.fh[2], float(1.0 / n3));
      if (!images || cell_phi_min_.a[detail::cellIndexOf(gm, x)] >= float(grid_.dx)) continue;
      const double phi = detail::solidPhi(gm, solid_.phi, x);
      if (phi < 0 || phi >= grid_.dx) continue;
      Eigen::Vector3d g(detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(h, 0, 0)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(h, 0, 0)),
                        detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(0, h, 0)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(0, h, 0)),
                        detail::solidPhi(gm, solid_.phi, x + Eigen::Vector3d(0, 0, h)) - detail::solidPhi(gm, solid_.phi, x - Eigen::Vector3d(0, 0, h)));
      const double gn = g.norm();
      if (gn < 1e-12) continue;
      const Split m = split((x - 2 * phi * g / gn - grid_.origin) * inv);
      scatter(*I[half], m.ih[0], m.ih[1], m.ih[2], m.fh[0], m.fh[1], m.fh[2], float(1.0 / n3));
    }
  }, 1);
  parallelFor(nz, [&](std::ptrdiff_t k) {
    const std::size_t b = std::size_t(k) * nx * ny, e = b + std::size_t(nx) * ny;
    for (std::size_t q = b; q < e; ++q) {
      plain->a[q] += tmp_plain->a[q];
      if (images) images->a[q] += tmp_images->a[q];
    }
  });
  if (interior_cells_ > 0) {  // narrow band: the interior's fill as its lattice particles
    Array3f in, t1, t2;
    interiorDensity(&in, &t1, &t2);
    for (std::size_t q = 0; q < in.a.size(); ++q) plain->a[q] += in.a[q];
  }
}

void FluidSolver::densityToPhi(Array3f* rho) const {
  const double dx = grid_.dx;
  parallelFor(rho->nz, [&](std::ptrdiff_t k) {
    const std::size_t b = std::size_t(k) * rho->nx * rho->ny, e = b + std::size_t(rho->nx) * rho->ny;
    for (std::size_t q = b; q < e; ++q) {
      const double r = std::min(double(rho->a[q]), 1.5);
      rho->a[q] = float((0.5 - r) * dx / 0.75);
    }
  });
}

Array3f FluidSolver::liquidPhiFromParticles(bool mirror_solids) const {
  Array3f rho, images, t1, t2;
  particleDensity(&rho, mirror_solids ? &images : nullptr, &t1, &t2);
  if (mirror_solids)
    for (std::size_t q = 0; q < rho.a.size(); ++q) rho.a[q] += images.a[q];
  densityToPhi(&rho);
  return rho;
}

// Volume-matching iso-shift of the liquid surface (the simulation's and the outputs': one surface). The density level set's volume
// sum_cells clamp((rho - 1/8) / (3/4), 0, 1) is a nonlinear function of the particle density while
// the particles' volume is sum_cells rho (the splat conserves weight, walls mirror it back): cells
// above the rest density count as 1, thin sheets and spray (rho < 1/2) count less than rho,
// a smeared surface (1/2 < rho < 1) counts more. On the dam break (32x8x24, 2 s) these terms are
// each 0.5-3 % of the volume and their sum swings with the splash: worst drift 1.53 % with the
// unshifted level set, the particle count exact. The output level set is therefore shifted by one
// global s (phi - s) chosen so that its volume equals the particles' volume: V(s) is piecewise
// linear and non-decreasing in s, solved by bisection over the cells within the cap of the surface
// (the rest count 0 or 1 whatever s is). The pressure solve, the velocity extrapolation, the
// viscosity and the density projection read this shifted level set too (stepLiquid,
// correctDensity), so the simulated free surface is the one shown and holds the particles'
// volume. The shift stays far below the cap (figures and cost in docs/fluid.md).
double FluidSolver::isoShift(const Array3f& phi, std::vector<double>* band_out) const {
  if (!params_.volume_matched_surface || particles_.empty()) return 0.0;
  const double dx = grid_.dx, cap = std::max(0.0, params_.max_surface_shift);
  if (cap <= 0) return 0.0;
  const double target = particleVolume() / std::pow(dx, 3);  // in cells
  // a = 1/2 - phi/dx is the cell's fill before the shift; with the shift it is clamp(a + s/dx, 0, 1).
  // Cells whose centre is inside a solid are not liquid volume (the mirrored images fill them).
  std::vector<double>& band = *band_out;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  // Per plane: the cells counted full, and the band cells (gathered in cell order).
  std::vector<std::size_t> start(std::size_t(nz) + 1, 0), full_count(std::size_t(nz), 0);
  const auto classify = [&](int i, int j, int k) {  // 0: none, 1: full, 2: band
    const double a = 0.5 - phi(i, j, k) / dx;
    if (a <= -cap || cellSolidPhi(i, j, k) < 0) return 0;
    return a >= 1 + cap ? 1 : 2;
  };
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    std::size_t b = 0, f = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int c = classify(i, j, k);
        b += c == 2;
        f += c == 1;
      }
    start[std::size_t(k) + 1] = b;
    full_count[std::size_t(k)] = f;
  });
  double full = 0;
  for (int k = 0; k < nz; ++k) {
    start[std::size_t(k) + 1] += start[std::size_t(k)];
    full += double(full_count[std::size_t(k)]);
  }
  band.resize(start[std::size_t(nz)]);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    std::size_t o = start[std::size_t(k)];
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (classify(i, j, k) == 2) band[o++] = 0.5 - phi(i, j, k) / dx;
  });
  const std::ptrdiff_t nb = std::ptrdiff_t((band.size() + 4095) / 4096);
  std::vector<double> partial, partial_slope(std::size_t(nb), 0.0);
  double slope = 0;  // dV/dt at the last t: the band cells inside their linear range
  const auto volume = [&](double t) {  // t = s / dx
    const double v = full + orderedSum(nb, &partial, [&](std::ptrdiff_t b) {
      double v = 0, d = 0;
      for (std::size_t q = std::size_t(b) * 4096; q < std::min(band.size(), std::size_t(b + 1) * 4096); ++q) {
        const double x = band[q] + t;
        v += std::clamp(x, 0.0, 1.0);
        d += x > 0.0 && x < 1.0;
      }
      partial_slope[std::size_t(b)] = d;
      return v;
    }, 1);
    slope = 0;
    for (const double d : partial_slope) slope += d;
    return v;
  };
  if (volume(cap) <= target) return cap * dx;
  if (volume(-cap) >= target) return -cap * dx;
  // V is piecewise linear and non-decreasing: Newton steps inside the bracket land on the root
  // once t is on its linear piece (a few passes over the band instead of 40 halvings); a step
  // that would leave the bracket, or one after a step that did not halve |V - target|, halves
  // the bracket instead, so it still closes to 2^-40 of a cell at worst.
  double lo = -cap, hi = cap, t = 0.0, last = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 100 && hi - lo > 0x1p-40; ++it) {
    const double f = volume(t) - target;
    if (std::abs(f) <= 1e-9) break;  // cells of volume
    (f < 0 ? lo : hi) = t;
    const double next = slope > 0 ? t - f / slope : lo - 1.0;
    const bool progress = std::abs(f) < 0.5 * last;
    last = std::abs(f);
    t = progress && next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return t * dx;
}

Array3f FluidSolver::surfacePhi(bool mirror_solids, double* shift) const {
  // The shift is measured on the level set mirrored across solid surfaces: without the images,
  // liquid resting on a solid reads as a free surface there (under-dense) and the shift would grow
  // with the contact area (sphere pushed through a tank: more liquid counted inside the sphere).
  Array3f rho, images, t1, t2;
  particleDensity(&rho, &images, &t1, &t2);
  Array3f phi = rho;
  for (std::size_t q = 0; q < phi.a.size(); ++q) phi.a[q] += images.a[q];
  densityToPhi(&phi);
  std::vector<double> band;
  const double s = isoShift(phi, &band);
  if (shift) *shift = s;
  if (!mirror_solids) {
    phi = rho;
    densityToPhi(&phi);
  }
  if (s != 0)
    for (float& x : phi.a) x = float(x - s);
  return phi;
}

// Implicit density projection (Kugelstadt, Longva, Thuerey, Bender 2019): particles bunched
// above the rest density are spread by a displacement field -grad(psi) whose divergence
// removes the excess, solved with the same variational operator as the pressure. Keeps the
// liquid volume that the level set sees constant; the velocity is not touched.
bool FluidSolver::correctDensity(StepReport* rep) {
  const detail::GridMap gm(grid_);
  if (params_.density_correction <= 0 || particles_.empty()) return false;
  Scratch& S = scratch_;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  // The density of the moved particles comes from advectParticles: mirrored at the walls only
  // (rho) - mirror images at curved or sharp solid features overlap and would read as a permanent
  // excess that keeps the particles moving - and the images across solids. The one liquid surface
  // (as the pressure solve) is the mirrored density's level set with its shift.
  const Array3f& rho = S.rho;
  Array3f& phi = S.phi;
  detail::reshape(&phi, nx, ny, nz);
  parallelFor(nz, [&](std::ptrdiff_t k) {
    const std::size_t b = std::size_t(k) * nx * ny, e = b + std::size_t(nx) * ny;
    for (std::size_t q = b; q < e; ++q) phi.a[q] = rho.a[q] + S.rho_images.a[q];
  });
  densityToPhi(&phi);
  const float shift = float(isoShift(phi, &S.band));
  if (shift != 0) subtract(&phi, shift);
  Array3f& phi_p = S.phi_p;
  Array3f& target = S.target;
  phi_p = phi;
  detail::parallelAssign(&target, nx, ny, nz, 0.f);
  const double any = parallelMax(nz, 0.0, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    double found = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (cellSolidPhi(i, j, k) < 0) {
          phi_p(i, j, k) = std::min(phi_p(i, j, k), float(-0.5 * grid_.dx));
          continue;
        }
        if (phi(i, j, k) >= 0) continue;
        // Interior cells (no air or solid neighbour) are driven to the rest density both ways; cells at
        // the free surface are only spread (they are partly empty by nature).
        bool interior = true;
        const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
        for (const auto& d : nb) {
          const int a = i + d[0], b = j + d[1], c = k + d[2];
          // air, or a solid (whose missing particles make the neighbour read under-dense)
          if (phi.inside(a, b, c) && (phi(a, b, c) >= 0 || cellSolidPhi(a, b, c) < 0)) interior = false;
        }
        double excess = rho(i, j, k) - 1.0;
        if (!interior) excess = std::max(excess, 0.0);
        if (std::abs(excess) > 0.02) {
          target(i, j, k) = float(params_.density_correction * std::clamp(excess, -0.5, 0.5) * grid_.dx);
          found = 1;
        }
      }
    return found;
  });
  if (any == 0) return false;
  if (still_.u.a.size() != solid_.u.a.size()) still_.clear(grid_, 0.f);
  Array3f& du = S.du;
  Array3f& dv = S.dv;
  Array3f& dw = S.dw;
  detail::parallelAssign(&du, u_.nx, u_.ny, u_.nz, 0.f);
  detail::parallelAssign(&dv, v_.nx, v_.ny, v_.nz, 0.f);
  detail::parallelAssign(&dw, w_.nx, w_.ny, w_.nz, 0.f);
  PressureParams pp;
  pp.tolerance = 1e-2;  // a position correction, applied again each step: a rough solve does (docs/fluid.md "Seventh run")
  pp.warm_start = 1.0;
  pp.max_iterations = params_.pressure_max_iterations;
  pp.solver = params_.pressure_solver;
  pp.divergence_after = false;  // only its timings are reported
  const PressureStats st = projectPressure(grid_, weights_, still_, &phi_p, params_.open_top, pp, &du, &dv, &dw, nullptr,
                                           nullptr, nullptr, nullptr, &target, &density_ws_);
  rep->pressure_ms += st.solve_ms;
  rep->pressure_assemble_ms += st.assemble_ms;
  // Walls are a one-sided constraint for a position correction: a particle may be moved away from
  // a domain wall, never into it. The solve above has zero normal displacement on the wall faces,
  // so a particle pressed against a wall moves by only (its distance / dx) of the first interior
  // face's displacement and the clusters left on the walls by the splash stay (40 % of the
  // over-density at the dam break's worst frame sat in wall cells). The wall face takes the first
  // interior face's displacement when that points away from the wall (else it stays 0). Dam break,
  // worst raw level-set drift over 8 nearby settings (cfl 0.9-1.1, seed jitter 0.3 with 3 seeds):
  // mean 1.53 % -> 1.27 %, max 1.90 % -> 1.54 %, same cost.
  if (params_.density_wall_release) {
    const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) {
        du(0, j, k) = std::max(0.f, du(1, j, k));
        du(nx, j, k) = std::min(0.f, du(nx - 1, j, k));
      }
    for (int k = 0; k < nz; ++k)
      for (int i = 0; i < nx; ++i) {
        dv(i, 0, k) = std::max(0.f, dv(i, 1, k));
        dv(i, ny, k) = std::min(0.f, dv(i, ny - 1, k));
      }
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        dw(i, j, 0) = std::max(0.f, dw(i, j, 1));
        if (!params_.open_top) dw(i, j, nz) = std::min(0.f, dw(i, j, nz - 1));
      }
  }
  if (interior_cells_ > 0) {  // narrow band: the interior's fill moves with the particles
    const Array3f* const d3[3] = {&du, &dv, &dw};
    advectFill(d3, 1.0 / grid_.dx);
  }
  // Move, then push out of solids (a displaced particle may end inside one).
  const Array3f* const disp[1][3] = {{&du, &dv, &dw}};
  ParticleArrays& P = particles_;
  rep->particles_pushed_out += std::size_t(orderedSum(blocks(P.size()), &S.sums, [&](std::ptrdiff_t b) {
    double pushed = 0;
    const std::size_t e = std::min(P.size(), std::size_t(b + 1) * kParticleBlock);
    double pos[3][kMacBlock] = {};
    float d[1][3][kMacBlock];
    for (std::size_t p0 = std::size_t(b) * kParticleBlock; p0 < e; p0 += kMacBlock) {
      const std::size_t nb = std::min<std::size_t>(kMacBlock, e - p0);
      for (int a = 0; a < 3; ++a)
        for (std::size_t q = 0; q < nb; ++q) pos[a][q] = P.x[a][p0 + q];
      macVelocityBlock(gm, pos, int(nb), disp, 1, d);
      for (std::size_t q = 0; q < nb; ++q) {
        Eigen::Vector3d x(pos[0][q], pos[1][q], pos[2][q]);
        x = detail::clampToBox(gm, x + Eigen::Vector3d(d[0][0][q], d[0][1][q], d[0][2][q]));
        pushed += detail::pushOut(gm, solid_.phi, cell_phi_min_, &x);
        P.setPosition(p0 + q, x);
      }
    }
    return pushed;
  }, 1));
  return true;
}

void FluidSolver::emitLiquid(double dt) {
  if (!emitters_enabled_) return;
  const double vp = std::pow(grid_.dx / params_.particles_per_axis, 3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (std::size_t e = 0; e < emitters_.size(); ++e) {
    const Emitter& em = emitters_[e];
    const double active = emitOverlap(em, time_, dt);
    if (active <= 0 || !emitter_on_[e]) continue;
    emit_carry_[e] += em.rate * active / vp;
    const int count = int(std::floor(emit_carry_[e]));
    emit_carry_[e] -= count;
    const Eigen::Vector3d d = em.direction;
    const Eigen::Vector3d t1 = d.unitOrthogonal(), t2 = d.cross(t1);
    for (int c = 0; c < count; ++c) {
      const double r = em.radius * std::sqrt(U(rng_)), ang = 2 * M_PI * U(rng_), along = U(rng_) * em.speed * dt;
      const Eigen::Vector3d p = em.position + r * (std::cos(ang) * t1 + std::sin(ang) * t2) + along * d;
      if (solidPhiAt(p) < 0) continue;
      particles_.push(clampToDomain(p), em.speed * d);
    }
  }
}

void FluidSolver::applyViscosity(double dt, const Array3f& phi) {
  const double kf = params_.viscosity * dt / (grid_.dx * grid_.dx);
  Array3f* comp[3] = {&u_, &v_, &w_};
  const Array3f* wt[3] = {&weights_.u, &weights_.v, &weights_.w};
  const Array3f* us[3] = {&solid_.u, &solid_.v, &solid_.w};
  for (int a = 0; a < 3; ++a) {
    Array3f& f = *comp[a];
    const Array3f& wa = *wt[a];
    Array3<int> id(f.nx, f.ny, f.nz, -1);
    int n = 0;
    const auto liquidCell = [&](int i, int j, int k) { return phi.inside(i, j, k) && phi(i, j, k) < 0.f; };
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          if (wa(i, j, k) <= 0.f) continue;
          int li = i, lj = j, lk = k;
          (a == 0 ? li : a == 1 ? lj : lk) -= 1;
          if (liquidCell(i, j, k) || liquidCell(li, lj, lk)) id(i, j, k) = n++;
        }
    if (n == 0) continue;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(std::size_t(n) * 7);
    Eigen::VectorXd b(n), x0(n);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const int r = id(i, j, k);
          if (r < 0) continue;
          double diag = 1.0, rhs = f(i, j, k);
          const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
          for (const auto& d : nb) {
            const int ni = i + d[0], nj = j + d[1], nk = k + d[2];
            if (!f.inside(ni, nj, nk)) {  // beyond the wall: no-slip (wall at rest)
              diag += kf;
              continue;
            }
            if (id(ni, nj, nk) >= 0) {
              diag += kf;
              trip.emplace_back(r, id(ni, nj, nk), -kf);
            } else if (wa(ni, nj, nk) <= 0.f) {  // solid face: no-slip with the solid's velocity
              diag += kf;
              rhs += kf * (*us[a])(ni, nj, nk);
            }  // air: traction-free approximation (no term)
          }
          trip.emplace_back(r, r, diag);
          b[r] = rhs;
          x0[r] = f(i, j, k);
        }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setTolerance(1e-6);
    cg.setMaxIterations(500);
    cg.compute(A);
    const Eigen::VectorXd x = cg.solveWithGuess(b, x0);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i)
          if (id(i, j, k) >= 0) f(i, j, k) = float(x[id(i, j, k)]);
  }
}

// G2P (FLIP/PIC blend) and RK2 advection through the divergence-free field; particles that
// leave through an open top are removed, those that end inside a solid are pushed out; then the
// density of the moved particles (for the density projection) is splatted in the same pass, each
// fixed chunk of particles into its own buffers, added in chunk order.
void FluidSolver::advectParticles(double dt, StepReport* rep) {
  const detail::GridMap gm(grid_);
  Scratch& S = scratch_;
  const double flip = params_.flip_ratio;
  const double top = grid_.maxCorner().z();
  ParticleArrays& P = particles_;
  const std::size_t n = P.size();
  const bool open = params_.open_top;
  if (open) S.gone.assign(n, 0);
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  S.rho_chunk.resize(kDensityChunks);
  S.images_chunk.resize(kDensityChunks);
  const double inv = 1.0 / grid_.dx, h = 0.25 * grid_.dx;
  const float n3 = float(1.0 / std::pow(double(params_.particles_per_axis), 3));
  double counts[kDensityChunks][2] = {};  // pushed out, gone
  const Array3f* const now_old[2][3] = {{&u_, &v_, &w_}, {&S.u_old, &S.v_old, &S.w_old}};
  const Eigen::Vector3d& gv = params_.gravity;  // u_acc only along gravity's axes (the world frame's: z alone)
  const Array3f* const now_acc[2][3] = {
      {&u_, &v_, &w_}, {gv.x() != 0 ? &S.u_acc : nullptr, gv.y() != 0 ? &S.v_acc : nullptr, gv.z() != 0 ? &S.w_acc : nullptr}};
  // The end-of-sub-step field carries the whole sub-step's gravity, so a freely falling particle
  // moved by it drops g dt^2 a sub-step instead of 1/2 g dt^2. Half of the gravity the pressure did
  // not hold at the RK2 mid-point (u_acc along g: about g dt in a jet or a drop, about 0 in a
  // resting pool) is taken off, ramped in from a quarter of g dt so that the projection's
  // correction of the P2G field at rest moves nothing; the path is the end field's otherwise
  // (divergence-free, the solid's condition: averaging in the P2G field stirred a tank at a block).
  const double g_norm = params_.gravity.norm();
  const Eigen::Vector3d g_dir = g_norm > 0 ? Eigen::Vector3d(params_.gravity / g_norm) : Eigen::Vector3d::Zero();
  const double g_step = g_norm * dt;
  parallelFor(kDensityChunks, [&](std::ptrdiff_t c) {
    Array3f& rho = S.rho_chunk[std::size_t(c)];
    Array3f& img = S.images_chunk[std::size_t(c)];
    rho.resize(nx, ny, nz, 0.f);
    img.resize(nx, ny, nz, 0.f);
    // The tail of the pass for particle p at its advected position x.
    const auto place = [&](std::size_t p, const Eigen::Vector3d& x) {
      if (open && x.z() >= top) {  // left through the open top
        S.gone[p] = 1;
        ++counts[c][1];
        return;
      }
      Eigen::Vector3d q = detail::clampToBox(gm, x);
      float near = cell_phi_min_.a[detail::cellIndexOf(gm, q)];  // the cell's closest solid node
      if (near < 0.f && detail::pushOut(gm, solid_.phi, cell_phi_min_, &q)) {
        ++counts[c][0];
        near = cell_phi_min_.a[detail::cellIndexOf(gm, q)];
      }
      P.setPosition(p, q);
      q = P.position(p);  // the stored (float) position is the one splatted
      const Split sp = split((q - grid_.origin) * inv);
      scatter(rho, sp.ih[0], sp.ih[1], sp.ih[2], sp.fh[0], sp.fh[1], sp.fh[2], n3);
      if (near >= float(grid_.dx)) return;
      const double phi = detail::solidPhi(gm, solid_.phi, q);
      if (phi < 0 || phi >= grid_.dx) return;
      const auto sd = [&](const Eigen::Vector3d& y) { return detail::solidPhi(gm, solid_.phi, y); };
      const Eigen::Vector3d g(sd(q + Eigen::Vector3d(h, 0, 0)) - sd(q - Eigen::Vector3d(h, 0, 0)),
                              sd(q + Eigen::Vector3d(0, h, 0)) - sd(q - Eigen::Vector3d(0, h, 0)),
                              sd(q + Eigen::Vector3d(0, 0, h)) - sd(q - Eigen::Vector3d(0, 0, h)));
      const double gn = g.norm();
      if (gn < 1e-12) return;
      const Split mi = split((q - 2 * phi * g / gn - grid_.origin) * inv);
      scatter(img, mi.ih[0], mi.ih[1], mi.ih[2], mi.fh[0], mi.fh[1], mi.fh[2], n3);
    };
    // Blocks of particles: G2P (FLIP/PIC) and the RK2 mid-point velocity across the block.
    const std::size_t end = n * std::size_t(c + 1) / kDensityChunks;
    double pos[3][kMacBlock] = {}, start[3][kMacBlock], fall[kMacBlock];
    float vel[2][3][kMacBlock];
    for (std::size_t p0 = n * std::size_t(c) / kDensityChunks; p0 < end; p0 += kMacBlock) {
      const std::size_t nb = std::min<std::size_t>(kMacBlock, end - p0);
      for (int a = 0; a < 3; ++a)
        for (std::size_t e = 0; e < nb; ++e) start[a][e] = pos[a][e] = P.x[a][p0 + e];
      macVelocityBlock(gm, pos, int(nb), now_old, 2, vel);
      // FLIP/PIC blend and the RK2 mid-point, per axis across the block (contiguous floats: vectorised).
      for (int a = 0; a < 3; ++a) {
        float* v = P.v[a].data() + p0;
        for (std::size_t e = 0; e < nb; ++e) {
          const double vn = vel[0][a][e], vo = vel[1][a][e];
          v[e] = float(flip * (double(v[e]) + vn - vo) + (1 - flip) * vn);
          pos[a][e] = start[a][e] + 0.5 * dt * vn;
        }
      }
      macVelocityBlock(gm, pos, int(nb), now_acc, 2, vel);
      for (std::size_t e = 0; e < nb; ++e) {
        double gained = 0;
        for (int a = 0; a < 3; ++a) gained += g_dir[a] * double(vel[1][a][e]);
        fall[e] = g_step > 0 ? -0.5 * dt * g_step * std::clamp(2 * gained / g_step - 0.5, 0.0, 1.0) : 0.0;
      }
      for (std::size_t e = 0; e < nb; ++e)
        place(p0 + e, Eigen::Vector3d(start[0][e], start[1][e], start[2][e]) +
                          dt * Eigen::Vector3d(vel[0][0][e], vel[0][1][e], vel[0][2][e]) + fall[e] * g_dir);
    }
  }, 1);
  detail::reshape(&S.rho, nx, ny, nz);
  detail::reshape(&S.rho_images, nx, ny, nz);
  parallelFor(nz, [&](std::ptrdiff_t k) {
    const std::size_t b = std::size_t(k) * nx * ny, e = b + std::size_t(nx) * ny;
    for (std::size_t q = b; q < e; ++q) {
      float r = 0, i = 0;
      for (int c = 0; c < kDensityChunks; ++c) {
        r += S.rho_chunk[std::size_t(c)].a[q];
        i += S.images_chunk[std::size_t(c)].a[q];
      }
      S.rho.a[q] = r;
      S.rho_images.a[q] = i;
    }
  });
  double gone = 0;
  for (int c = 0; c < kDensityChunks; ++c) {
    rep->particles_pushed_out += std::size_t(counts[c][0]);
    gone += counts[c][1];
  }
  if (gone == 0) return;
  std::size_t k = 0;
  for (std::size_t p = 0; p < n; ++p) {
    if (S.gone[p]) continue;
    P.copy(p, k);
    ++k;
  }
  P.resize(k);
}

void FluidSolver::stepLiquid(double dt, StepReport* rep) {
  Scratch& S = scratch_;
  StepReport::Phases& ph = rep->phase_ms;
  auto t = std::chrono::steady_clock::now();
  const auto lap = [&t](double* into) {
    const auto now = std::chrono::steady_clock::now();
    *into += std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
  };
  // The solid boundary of this sub-step is the solid at its end time (the splat's mirror images
  // already see it).
  updateSolid(time_ + dt);
  lap(&ph.solid);
  sortParticles();
  lap(&ph.sort);
  if (bandActive()) interiorToGrid(last_dt_ > 0 ? last_dt_ : dt);  // the step that moved the particles
  particlesToGrid();
  lap(&ph.p2g);
  extrapolate(&u_, &S.mu, 2, &S.front, &S.front_next);
  extrapolate(&v_, &S.mv, 2, &S.front, &S.front_next);
  extrapolate(&w_, &S.mw, 2, &S.front, &S.front_next);
  lap(&ph.extrapolate);
  S.u_old = u_;
  S.v_old = v_;
  S.w_old = w_;
  const Eigen::Vector3f g = (params_.gravity * dt).cast<float>();
  for (int a = 0; a < 3; ++a) {
    Array3f& f = a == 0 ? u_ : a == 1 ? v_ : w_;
    parallelFor(f.nz, [&](std::ptrdiff_t k) {
      float* p = f.a.data() + std::size_t(k) * f.nx * f.ny;
      for (int q = 0; q < f.nx * f.ny; ++q) p[q] += g[a];
    });
  }
  lap(&ph.rest);

  // One liquid surface: the pressure solve's free surface (Dirichlet boundary), the velocity
  // extrapolation (valid faces follow it) and the viscosity's liquid cells read the same
  // volume-matched level set as the outputs (the particle-density level set, mirrored across
  // solids, minus the global iso-shift that gives it the particles' volume).
  Array3f& phi = S.phi;
  phi = S.rho;  // the splat's density with the mirror images
  densityToPhi(&phi);
  const float shift = float(isoShift(phi, &S.band));
  if (shift != 0) subtract(&phi, shift);
  lap(&ph.surface);
  if (params_.viscosity > 0) applyViscosity(dt, phi);
  // Liquid level set extended into solids (Batty et al.): cells whose centre is inside a solid
  // count as liquid, so that the free surface never appears at a solid wall.
  Array3f& phi_p = S.phi_p;
  phi_p = phi;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (cellSolidPhi(i, j, k) < 0) phi_p(i, j, k) = std::min(phi_p(i, j, k), float(-0.5 * grid_.dx));
  });
  lap(&ph.rest);
  project(dt, &phi_p, rep, &S.mu, &S.mv, &S.mw);
  lap(&ph.pressure);
  // What the forces added on each face (advectParticles): gravity less the pressure's hold where
  // the projection set the face, gravity alone where only the particles' weight set it (ballistic),
  // 0 elsewhere and on faces covered by the solid (below).
  for (int a = 0; a < 3; ++a) {
    if (params_.gravity[a] == 0) continue;
    const Array3f& f = a == 0 ? u_ : a == 1 ? v_ : w_;
    const Array3f& f0 = a == 0 ? S.u_old : a == 1 ? S.v_old : S.w_old;
    const Array3<unsigned char>& mk = a == 0 ? S.mu : a == 1 ? S.mv : S.mw;
    Array3f& acc = a == 0 ? S.u_acc : a == 1 ? S.v_acc : S.w_acc;
    detail::reshape(&acc, f.nx, f.ny, f.nz);
    parallelFor(f.nz, [&](std::ptrdiff_t k) {
      const std::size_t b = std::size_t(k) * f.nx * f.ny, e = b + std::size_t(f.nx) * f.ny;
      for (std::size_t q = b; q < e; ++q)
        acc.a[q] = mk.a[q] ? f.a[q] - f0.a[q] : S.p2g[std::size_t(a)][2 * q + 1] > kMinFaceWeight ? g[a] : 0.f;
    });
  }
  // Faces that carry the particles' own velocity (P2G weight) keep it (plus gravity) where the
  // projection did not set them: particles in air cells (spray, a thin jet below the level set's
  // density) move ballistically instead of taking the liquid's extrapolated velocity every
  // sub-step, which bent the hose's jet down by more the more sub-steps it took (docs/fluid.md).
  Array3<unsigned char>* const marks[3] = {&S.mu, &S.mv, &S.mw};
  for (int a = 0; a < 3; ++a) {
    Array3<unsigned char>& mk = *marks[a];
    const float* sum = S.p2g[std::size_t(a)].data();
    parallelFor(mk.nz, [&](std::ptrdiff_t k) {
      const std::size_t b = std::size_t(k) * mk.nx * mk.ny, e = b + std::size_t(mk.nx) * mk.ny;
      for (std::size_t q = b; q < e; ++q)
        if (sum[2 * q + 1] > kMinFaceWeight) mk.a[q] = 1;
    });
  }
  const int layers = int(std::ceil(params_.cfl)) + 3;
  extrapolate(&u_, &S.mu, layers, &S.front, &S.front_next);
  extrapolate(&v_, &S.mv, layers, &S.front, &S.front_next);
  extrapolate(&w_, &S.mw, layers, &S.front, &S.front_next);
  // faces covered by the solid carry its velocity
  for (int a = 0; a < 3; ++a) {
    Array3f& f = a == 0 ? u_ : a == 1 ? v_ : w_;
    const Array3f& wa = a == 0 ? weights_.u : a == 1 ? weights_.v : weights_.w;
    const Array3f& sa = a == 0 ? solid_.u : a == 1 ? solid_.v : solid_.w;
    Array3f& acc = a == 0 ? S.u_acc : a == 1 ? S.v_acc : S.w_acc;
    parallelFor(f.nz, [&](std::ptrdiff_t k) {
      const std::size_t b = std::size_t(k) * f.nx * f.ny, e = b + std::size_t(f.nx) * f.ny;
      for (std::size_t q = b; q < e; ++q)
        if (wa.a[q] <= 0.f) {
          f.a[q] = sa.a[q];
          if (!acc.a.empty()) acc.a[q] = 0.f;
        }
    });
  }
  lap(&ph.extrapolate);
  advectParticles(dt, rep);
  updateInterior(dt);
  lap(&ph.advect);
  if (!correctDensity(rep)) pushOutOfSolids(rep);  // nothing moved: the second push-out alone
  lap(&ph.density);
  // Emitted at the end of the sub-step, where the liquid that left the nozzle during it is: the
  // slab of speed x dt in front of it (emitted before the advection, it was carried one more
  // sub-step: no liquid within speed x dt of the nozzle at any output time, and a gap where the
  // sub-step grew).
  emitLiquid(dt);
  applyDrains();
  lap(&ph.rest);
}

}  // namespace fluid
}  // namespace fiv
