// FluidSolver's narrow band (Ferstl, Ando, Wojtan, Westermann, Thuerey 2016, "Narrow Band FLIP for
// Liquid Simulations"): with params().narrow_band_cells = B > 0 the particles are kept only in the
// cells within B cells of the liquid's surface or of a solid; the deeper interior is a mask of full
// cells carried on the grid. The mask moves as an indicator advected semi-Lagrangian with the
// projected velocity; its velocity is the grid's own, advected semi-Lagrangian too. In the particle
// passes each interior cell stands for n^3 lattice particles at rest: it splats the density and the
// P2G weights those would (separable kernels), so that the band's inner edge reads as liquid at
// rest density and its faces blend the particles' velocity with the grid's.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "mac_block.h"
#include "parallel.h"
#include "solver_util.h"

#include <algorithm>
#include <cmath>

namespace fiv {
namespace fluid {

using detail::kMacBlock;
using detail::parallelFor;

namespace {

// Per axis, what a full cell's n lattice particles (at (m + 1/2) / n) splat to the cell centres:
// k[0] to the cell below, k[1] to its own, k[2] to the one above.
void latticeLobes(int n, float k[3]) {
  double lo = 0, hi = 0;
  for (int m = 0; m < n; ++m) {
    const double o = (m + 0.5) / n;
    if (o < 0.5) lo += (0.5 - o) / n;
    else hi += (o - 0.5) / n;
  }
  k[0] = float(lo);
  k[1] = float(1 - lo - hi);
  k[2] = float(hi);
}

enum class Lobe {
  kCellFolded,  // cells to cells, what falls beyond a wall folded onto the wall cell (the density's splat)
  kCell,        // cells to cells, what falls beyond a wall dropped (the faces' splat)
  kFace,        // cells to the faces along the axis (n + 1 of them): half of each cell to each of its two faces
};

// out = in convolved along `axis` with the lattice lobes (times scale), row by row (x fastest). in is
// 0 outside the slabs [z[0], z[1]); out is computed on the slabs where it can be non-zero, set to 0
// on the others, and z becomes those slabs.
void convolve(const Array3f& in, Array3f* out, int axis, Lobe mode, const float k[3], int z[2], float scale = 1.f) {
  int d[3] = {in.nx, in.ny, in.nz};
  const int n = d[axis];
  if (mode == Lobe::kFace) ++d[axis];
  detail::reshape(out, d[0], d[1], d[2]);
  const int ox = d[0];
  int z0 = z[0], z1 = z[1];
  if (axis == 2) z0 -= mode != Lobe::kFace, z1 += 1;
  z0 = std::max(z0, 0), z1 = std::min(z1, d[2]);
  if (z0 >= z1) z0 = z1 = 0;
  z[0] = z0, z[1] = z1;
  parallelFor(d[2], [&](std::ptrdiff_t kk) {
    const int kz = int(kk);
    if (kz < z0 || kz >= z1) {
      float* o = out->a.data() + std::size_t(ox) * std::size_t(d[1]) * kz;
      std::fill(o, o + std::size_t(ox) * d[1], 0.f);
      return;
    }
    for (int j = 0; j < d[1]; ++j) {
      float* o = out->a.data() + std::size_t(ox) * (std::size_t(j) + std::size_t(d[1]) * kz);
      if (axis == 0) {
        const float* r = in.a.data() + std::size_t(in.nx) * (std::size_t(j) + std::size_t(in.ny) * kz);
        if (mode == Lobe::kFace) {
          o[0] = 0.5f * scale * r[0];
          for (int i = 1; i < n; ++i) o[i] = 0.5f * scale * (r[i - 1] + r[i]);
          o[n] = 0.5f * scale * r[n - 1];
          continue;
        }
        for (int i = 0; i < n; ++i)
          o[i] = scale * (k[1] * r[i] + (i > 0 ? k[2] * r[i - 1] : 0.f) + (i + 1 < n ? k[0] * r[i + 1] : 0.f));
        if (mode == Lobe::kCellFolded) {
          o[0] += scale * k[0] * r[0];
          o[n - 1] += scale * k[2] * r[n - 1];
        }
        continue;
      }
      // Rows of `in` at offsets -1, 0, +1 along the axis (null beyond the grid).
      const int x = axis == 1 ? j : kz;
      const auto row = [&](int t) -> const float* {
        if (t < 0 || t >= n) return nullptr;
        const int jj = axis == 1 ? t : j, kk2 = axis == 2 ? t : kz;
        return in.a.data() + std::size_t(in.nx) * (std::size_t(jj) + std::size_t(in.ny) * kk2);
      };
      float w[3];  // weights of the rows below, at and above
      const float* r[3];
      if (mode == Lobe::kFace) {
        r[0] = row(x - 1), r[1] = row(x), r[2] = nullptr;
        w[0] = 0.5f, w[1] = 0.5f, w[2] = 0.f;
      } else {
        r[0] = row(x - 1), r[1] = row(x), r[2] = row(x + 1);
        w[0] = k[2], w[1] = k[1], w[2] = k[0];
        if (mode == Lobe::kCellFolded) {
          if (x == 0) w[1] += k[0];
          if (x == n - 1) w[1] += k[2];
        }
      }
      for (int i = 0; i < ox; ++i) o[i] = 0.f;
      for (int t = 0; t < 3; ++t) {
        if (!r[t]) continue;
        const float c = scale * w[t];
        const float* s = r[t];
        for (int i = 0; i < ox; ++i) o[i] += c * s[i];
      }
    }
  });
}

// Lattice site t (of n^3 per cell, in an order that spreads any first k over the cell) as a fraction
// of the cell; t >= n^3 repeats the sites a quarter spacing further along (fill above 1).
Eigen::Vector3d latticeSite(int n, int t) {
  const int n3 = n * n * n, c = (5 * t) % n3;  // 5 is coprime to 1, 8, 27 and 64
  const double shift = 0.25 / n * (t / n3);
  return Eigen::Vector3d((c % n + 0.5) / n + shift, ((c / n) % n + 0.5) / n + shift, (c / (n * n) + 0.5) / n + shift)
      .cwiseMin(1.0 - 1e-3);
}

// Box sum of `in` over the cube of radius r along each axis (entries beyond the grid count `outside`):
// per axis a window sliding along each line of cells. The entries are small whole numbers, so the
// sums are exact in any order.
void boxSum(const Array3f& in, Array3f* out, Array3f* tmp, int r, float outside) {
  const Array3f* src = &in;
  const int nx = in.nx, ny = in.ny, nz = in.nz;
  const std::size_t sy = std::size_t(nx), sz = sy * std::size_t(ny);
  const int n[3] = {nx, ny, nz};
  const std::size_t stride[3] = {1, sy, sz};
  Array3f* bufs[2] = {tmp, out};
  for (int axis = 0; axis < 3; ++axis) {
    Array3f* o = bufs[(axis + 1) % 2];  // x -> out, y -> tmp, z -> out
    detail::reshape(o, nx, ny, nz);
    const int m = n[axis];
    const std::size_t st = stride[axis];
    // Lines along the axis, numbered by the other two coordinates (the outer one across the threads).
    const int b = axis == 0 ? 1 : 0, c = axis == 2 ? 1 : 2;
    parallelFor(n[c], [&](std::ptrdiff_t cc) {
      for (int bb = 0; bb < n[b]; ++bb) {
        const std::size_t base = stride[b] * std::size_t(bb) + stride[c] * std::size_t(cc);
        const float* s = src->a.data() + base;
        float* d = o->a.data() + base;
        const auto at = [&](int t) { return t < 0 || t >= m ? outside : s[st * std::size_t(t)]; };
        float w = 0;
        for (int t = -r; t <= r; ++t) w += at(t);
        for (int x = 0; x < m; ++x) {
          d[st * std::size_t(x)] = w;
          w += at(x + r + 1) - at(x - r);
        }
      }
    });
    src = o;
  }
}

}  // namespace

void FluidSolver::interiorDensity(Array3f* out, Array3f* t1, Array3f* t2) const {
  float k[3];
  latticeLobes(params_.particles_per_axis, k);
  int z[2] = {interior_z_[0], interior_z_[1]};
  convolve(interior_, t2, 0, Lobe::kCellFolded, k, z);
  convolve(*t2, t1, 1, Lobe::kCellFolded, k, z);
  convolve(*t1, out, 2, Lobe::kCellFolded, k, z);
}

void FluidSolver::countInterior() {
  const int nz = interior_.nz;
  const std::size_t slab = std::size_t(interior_.nx) * interior_.ny;
  std::vector<std::size_t>& per = scratch_.nb_slab_cells;
  per.assign(std::size_t(nz), 0);
  parallelFor(nz, [&](std::ptrdiff_t k) {
    std::size_t c = 0;
    const float* f = interior_.a.data() + slab * std::size_t(k);
    for (std::size_t q = 0; q < slab; ++q) c += f[q] > 0.f;
    per[std::size_t(k)] = c;
  });
  int z0 = nz, z1 = 0;
  std::size_t cells = 0;
  for (int k = 0; k < nz; ++k)
    if (per[std::size_t(k)] > 0) cells += per[std::size_t(k)], z0 = std::min(z0, k), z1 = k + 1;
  if (z0 >= z1) z0 = z1 = 0;
  double volume = 0;  // in storage order, as one sum over the grid
  for (std::size_t q = slab * std::size_t(z0); q < slab * std::size_t(z1); ++q) volume += interior_.a[q];
  interior_cells_ = cells;
  interior_volume_ = volume;
  interior_z_[0] = z0, interior_z_[1] = z1;
}

void FluidSolver::interiorToGrid(double dt) {
  const detail::GridMap gm(grid_);
  Scratch& S = scratch_;
  float k[3];
  latticeLobes(params_.particles_per_axis, k);
  const float n3 = float(std::pow(double(params_.particles_per_axis), 3));  // a particle's P2G weights sum to 1
  const Array3f* const now[1][3] = {{&u_, &v_, &w_}};
  for (int a = 0; a < 3; ++a) {
    const Array3f* const own[1][3] = {{a == 0 ? &u_ : nullptr, a == 1 ? &v_ : nullptr, a == 2 ? &w_ : nullptr}};
    const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
    int z[2] = {interior_z_[0], interior_z_[1]};
    convolve(interior_, &S.nb_t2, a, Lobe::kFace, k, z);
    convolve(S.nb_t2, &S.nb_t1, b1, Lobe::kCell, k, z);
    Array3f& W = S.nb_w[a];
    convolve(S.nb_t1, &W, b2, Lobe::kCell, k, z, n3);
    Array3f& U = S.nb_u[a];
    detail::reshape(&U, W.nx, W.ny, W.nz);
    const Eigen::Vector3d off = detail::faceOffset(a);
    // Semi-Lagrangian: the last step's velocity, at each face that gets weight, taken from where it was dt ago.
    parallelFor(z[1] - z[0], [&](std::ptrdiff_t kk) {
      const int kz = z[0] + int(kk);
      double pos[3][kMacBlock] = {};
      float vel[1][3][kMacBlock];
      for (int j = 0; j < W.ny; ++j)
        for (int i0 = 0; i0 < W.nx; i0 += kMacBlock) {
          const int nb = std::min(kMacBlock, W.nx - i0);
          const std::size_t q0 = W.idx(i0, j, kz);
          bool any = false;
          for (int e = 0; e < nb; ++e) any = any || W.a[q0 + e] > 0.f;
          if (!any) continue;
          for (int e = 0; e < nb; ++e) {
            const Eigen::Vector3d x = grid_.origin + grid_.dx * (Eigen::Vector3d(i0 + e, j, kz) + off);
            for (int c = 0; c < 3; ++c) pos[c][e] = x[c];
          }
          detail::macVelocityBlock(gm, pos, nb, now, 1, vel);
          for (int e = 0; e < nb; ++e)
            for (int c = 0; c < 3; ++c) pos[c][e] -= dt * vel[0][c][e];
          detail::macVelocityBlock(gm, pos, nb, own, 1, vel);  // only component a is kept
          for (int e = 0; e < nb; ++e) U.a[q0 + e] = vel[0][a][e];
        }
    });
  }
  interiorDensity(&S.nb_rho, &S.nb_t1, &S.nb_t2);
}

void FluidSolver::advectFill(const Array3f* const vel[3], double scale) {
  if (interior_cells_ == 0) return;
  Scratch& S = scratch_;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  const std::size_t sy = std::size_t(nx), sz = sy * std::size_t(ny);
  const Array3f* open[3] = {&weights_.u, &weights_.v, &weights_.w};
  float* fill = interior_.a.data();
  const unsigned char* liquid = S.nb_liquid.a.data();
  // Only the cells with fill and their neighbours can change: the slabs [z0, z1) (z faces up to z1).
  const int z0 = std::max(0, interior_z_[0] - 1), z1 = std::min(nz, interior_z_[1] + 1);
  // Per face: the Courant number (low cell to high cell), 0 on the domain's walls and where either
  // cell is not liquid (the fill stays in the liquid).
  for (int a = 0; a < 3; ++a) {
    const Array3f& u = *vel[a];
    Array3f& C = S.nb_c[a];
    detail::reshape(&C, u.nx, u.ny, u.nz);
    const std::size_t step = a == 0 ? 1 : a == 1 ? sy : sz;
    parallelFor(z1 + (a == 2) - z0, [&](std::ptrdiff_t kk) {
      const int k = z0 + int(kk);
      for (int j = 0; j < u.ny; ++j)
        for (int i = 0; i < u.nx; ++i) {
          const std::size_t f = u.idx(i, j, k);
          const int along = a == 0 ? i : a == 1 ? j : k;
          float c = 0.f;
          if (along > 0 && along < grid_.n[a]) {
            const std::size_t hi = std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k), lo = hi - step;
            if (liquid[hi] && liquid[lo]) c = float(double(u.a[f]) * double(open[a]->a[f]) * scale);
          }
          C.a[f] = c;
        }
    });
  }
  // A cell's outflow is scaled down to its fill where its faces' Courant numbers add up above 1.
  Array3f& limit = S.nb_t3;
  detail::reshape(&limit, nx, ny, nz);
  const Array3f &cu = S.nb_c[0], &cv = S.nb_c[1], &cw = S.nb_c[2];
  parallelFor(z1 - z0, [&](std::ptrdiff_t kk) {
    const int k = z0 + int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const float out = std::max(0.f, -cu(i, j, k)) + std::max(0.f, cu(i + 1, j, k)) + std::max(0.f, -cv(i, j, k)) +
                          std::max(0.f, cv(i, j + 1, k)) + std::max(0.f, -cw(i, j, k)) + std::max(0.f, cw(i, j, k + 1));
        limit(i, j, k) = out > 1.f ? 1.f / out : 1.f;
      }
  });
  // Per face the signed flux from its donor cell, then each cell's new fill (in place: the fluxes
  // hold what the update needs of the old fill).
  for (int a = 0; a < 3; ++a) {
    Array3f& C = S.nb_c[a];
    const std::size_t step = a == 0 ? 1 : a == 1 ? sy : sz;
    parallelFor(z1 + (a == 2) - z0, [&](std::ptrdiff_t kk) {
      const int k = z0 + int(kk);
      for (int j = 0; j < C.ny; ++j)
        for (int i = 0; i < C.nx; ++i) {
          const std::size_t f = C.idx(i, j, k);
          const float c = C.a[f];
          if (c == 0.f) continue;
          const std::size_t hi = std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k), lo = hi - step;
          const std::size_t donor = c > 0.f ? lo : hi;
          C.a[f] = c * fill[donor] * limit.a[donor];
        }
    });
  }
  parallelFor(z1 - z0, [&](std::ptrdiff_t kk) {
    const int k = z0 + int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double f = double(interior_(i, j, k)) + cu(i, j, k) - cu(i + 1, j, k) + cv(i, j, k) - cv(i, j + 1, k) +
                         cw(i, j, k) - cw(i, j, k + 1);
        interior_(i, j, k) = float(std::max(0.0, f));
      }
  });
  countInterior();
}

void FluidSolver::updateInterior(double dt) {
  const int band = params_.narrow_band_cells;
  if (band <= 0) return;
  const detail::GridMap gm(grid_);
  Scratch& S = scratch_;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  const std::size_t ncell = std::size_t(nx) * ny * nz;
  if (interior_.a.size() != ncell) interior_.resize(nx, ny, nz, 0.f);
  const Array3f* const vel[3] = {&u_, &v_, &w_};
  advectFill(vel, dt / grid_.dx);
  Array3f& F = interior_;
  // The merged liquid: the moved particles' density (with their images across solids) and the
  // advected fill's. Air: a cell outside the solids below half the rest density.
  interiorDensity(&S.nb_rho, &S.nb_t1, &S.nb_t2);
  Array3f& air = S.nb_t1;
  detail::reshape(&air, nx, ny, nz);
  Array3<unsigned char>& liquid = S.nb_liquid;
  detail::reshape(&liquid, nx, ny, nz);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int kz = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = air.idx(i, j, kz);
        const bool is_air = cellSolidPhi(i, j, kz) >= 0 && S.rho.a[q] + S.rho_images.a[q] + S.nb_rho.a[q] < 0.5f;
        air.a[q] = is_air ? 1.f : 0.f;
        liquid.a[q] = !is_air;
      }
  });
  Array3f& near_air = S.nb_t2;
  boxSum(air, &near_air, &S.nb_t3, band, 0.f);
  // The interior: liquid cells with no air within the band, no solid within a cell (the particles
  // carry the mirror images and the push-out there) and, with an open top, not within the band of it
  // (liquid leaves there).
  Array3<unsigned char>& deep = S.nb_deep;
  detail::reshape(&deep, nx, ny, nz);
  const float dxf = float(grid_.dx);
  const double any_deep = detail::parallelMax(nz, 0.0, [&](std::ptrdiff_t kk) {
    const int kz = int(kk);
    bool any = false;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = deep.idx(i, j, kz);
        deep.a[q] = near_air.a[q] == 0.f && cell_phi_min_.a[q] >= dxf &&
                    S.rho.a[q] + S.rho_images.a[q] + S.nb_rho.a[q] >= 0.5f && !(params_.open_top && kz + band >= nz);
        any = any || deep.a[q];
      }
    return any ? 1.0 : 0.0;
  });
  if (any_deep == 0 && interior_cells_ == 0) return;  // no interior, none to come: the particles stay
  // Particles in the interior become its fill (their density taken back out of the splat).
  const double inv = 1.0 / grid_.dx;
  const int n = params_.particles_per_axis;
  const float n3 = float(1.0 / std::pow(double(n), 3));
  std::size_t kept = 0;
  for (std::size_t p = 0; p < particles_.size(); ++p) {
    const Eigen::Vector3d x = particles_.position(p);
    const std::size_t q = detail::cellIndexOf(gm, x);
    if (deep.a[q]) {
      F.a[q] += n3;
      const detail::Split s = detail::split((x - grid_.origin) * inv);
      detail::scatter(S.rho, s.ih[0], s.ih[1], s.ih[2], s.fh[0], s.fh[1], s.fh[2], -n3);
      continue;
    }
    if (kept != p) particles_.copy(p, kept);
    ++kept;
  }
  particles_.resize(kept);
  // Fill outside the interior becomes particles: whole lattice particles, the grid's velocity. Such
  // fill is in the advected fill's slabs (interior_z_) or moved one slab up from them below.
  const double vc = std::pow(grid_.dx, 3);
  for (int kz = interior_z_[0]; kz < std::min(nz, interior_z_[1] + 1); ++kz)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = F.idx(i, j, kz);
        if (deep.a[q] || F.a[q] <= 0.f) continue;
        // In the liquid the rest below a particle waits for more (the interior's edge moves by fractions
        // of a cell); fill left in a cell that turned to air goes to its densest liquid neighbour, or
        // where it has none is rounded to whole particles (the rounding kept in the volume offset).
        bool air_cell = !liquid.a[q];
        if (air_cell) {
          const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
          std::size_t best = q;
          float dense = -1.f;
          for (const auto& d : nb) {
            const int a = i + d[0], b = j + d[1], c = kz + d[2];
            if (!F.inside(a, b, c)) continue;
            const std::size_t r = F.idx(a, b, c);
            const float rho = S.rho.a[r] + S.rho_images.a[r] + S.nb_rho.a[r];
            if (liquid.a[r] && rho > dense) dense = rho, best = r;
          }
          if (best != q) {
            F.a[best] += F.a[q];
            F.a[q] = 0.f;
            continue;
          }
        }
        const int count = air_cell ? int(std::lround(double(F.a[q]) / double(n3)))
                                   : int(std::floor(double(F.a[q]) / double(n3) + 1e-4));
        if (count == 0 && !air_cell) continue;
        if (air_cell) band_volume_offset_ += (double(F.a[q]) - count * double(n3)) * vc;
        F.a[q] = air_cell ? 0.f : std::max(0.f, F.a[q] - float(count) * n3);
        for (int t = 0; t < count; ++t) {
          const Eigen::Vector3d x = grid_.origin + grid_.dx * (Eigen::Vector3d(i, j, kz) + latticeSite(n, t));
          particles_.push(x, detail::sampleFaces(gm, u_, v_, w_, x));
          const detail::Split s = detail::split((particles_.position(particles_.size() - 1) - grid_.origin) * inv);
          detail::scatter(S.rho, s.ih[0], s.ih[1], s.ih[2], s.fh[0], s.fh[1], s.fh[2], n3);
        }
      }
  countInterior();
  // The interior's density joins the splat's (the density projection reads the merged liquid).
  interiorDensity(&S.nb_rho, &S.nb_t1, &S.nb_t2);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const std::size_t b = std::size_t(kk) * nx * ny, e = b + std::size_t(nx) * ny;
    for (std::size_t q = b; q < e; ++q) S.rho.a[q] += S.nb_rho.a[q];
  });
}

std::vector<Eigen::Vector3d> FluidSolver::particlePositions() const {
  std::vector<Eigen::Vector3d> out = particles_.positions();
  if (interior_cells_ == 0) return out;
  const int n = params_.particles_per_axis;
  const double n3 = std::pow(double(n), 3);
  for (int kz = 0; kz < grid_.n.z(); ++kz)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i) {
        const long count = std::lround(double(interior_(i, j, kz)) * n3);
        for (int t = 0; t < count; ++t)
          out.push_back(grid_.origin + grid_.dx * (Eigen::Vector3d(i, j, kz) + latticeSite(n, t)));
      }
  return out;
}

std::vector<Eigen::Vector3d> FluidSolver::particleVelocities() const {
  std::vector<Eigen::Vector3d> out = particles_.velocities();
  if (interior_cells_ == 0) return out;
  const std::vector<Eigen::Vector3d> x = particlePositions();
  for (std::size_t p = out.size(); p < x.size(); ++p) out.push_back(velocityAt(x[p]));
  return out;
}

}  // namespace fluid
}  // namespace fiv
