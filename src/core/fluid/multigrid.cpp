// MGPCG after McAdams, Sifakis and Teran (SCA 2010); see multigrid.h. Written here rather than
// taken from a library: Eigen has no multigrid, and the V-cycle has to know the MAC grid's cell
// labels and Batty face fractions to coarsen them (geometric, not algebraic, multigrid).
//
// Every level is stored like CellStencil (x fastest, a zero ghost margin of one plane + 1 cell on
// both sides), so that the stencil loops have no boundary tests and vectorise along x; each pass
// runs over the level's rows (the runs of a grid row that hold unknowns) on the TBB threads.
#include "fluid_in_video/fluid/multigrid.h"

#include "parallel.h"

#include <algorithm>
#include <cmath>

namespace fiv {
namespace fluid {

using detail::orderedSum;
using detail::parallelAssign;
using detail::parallelFor;

// ------------------------------------------------------------------------------------------
// CellStencil

void CellStencil::resize(const Eigen::Vector3i& n) {
  nx = n.x();
  ny = n.y();
  nz = n.z();
  sy = std::size_t(nx);
  sz = std::size_t(nx) * ny;
  pad = sz + 1;
  const std::size_t total = std::size_t(nx) * ny * nz + 2 * pad;
  diag.assign(total, 0.0);
  ox.assign(total, 0.f);
  oy.assign(total, 0.f);
  oz.assign(total, 0.f);
}

namespace {
// Rows of a grid whose cells have positive `diag`, in storage order.
template <typename T>
void collectRows(int nx, int ny, int nz, std::size_t pad, const T* diag, std::vector<GridRow>* rows) {
  const std::ptrdiff_t nrows = std::ptrdiff_t(ny) * nz;
  std::vector<GridRow> all(static_cast<std::size_t>(nrows));
  parallelFor(nrows, [&](std::ptrdiff_t r) {
    const int j = int(r % ny), k = int(r / ny);
    const std::size_t q0 = pad + std::size_t(nx) * std::size_t(r);
    int i0 = nx, i1 = 0;
    for (int i = 0; i < nx; ++i)
      if (diag[q0 + i] > 0) {
        i0 = std::min(i0, i);
        i1 = i + 1;
      }
    all[std::size_t(r)] = {q0, i0, i1, j, k};
  });
  rows->clear();
  for (const GridRow& g : all)
    if (g.i1 > g.i0) rows->push_back(g);
}
}  // namespace

void CellStencil::findRows() { collectRows(nx, ny, nz, pad, diag.data(), &rows); }

// ------------------------------------------------------------------------------------------
// Building the levels

namespace {
void sizeLevel(MultigridPreconditioner::Level* L, int nx, int ny, int nz) {
  L->nx = nx;
  L->ny = ny;
  L->nz = nz;
  L->sy = std::size_t(nx);
  L->sz = std::size_t(nx) * ny;
  L->pad = L->sz + 1;
  const std::size_t total = std::size_t(nx) * ny * nz + 2 * L->pad;
  for (std::vector<float>* v : {&L->diag, &L->inv_diag, &L->x, &L->b, &L->r, &L->pnorm}) parallelAssign(v, total, 0.f);
}
}  // namespace

void MultigridPreconditioner::build(const CellStencil& A, const std::vector<unsigned char>& label, const float* wu,
                                    const float* wv, const float* ww, const MultigridParams& params) {
  p_ = params;
  // Levels keep their vectors between builds of the same grid (no per-step allocation).
  std::size_t nl = 0;
  int nx = A.nx, ny = A.ny, nz = A.nz;
  for (;;) {
    ++nl;
    if (int(nl) >= p_.max_levels) break;
    const int cx = (nx + 1) / 2, cy = (ny + 1) / 2, cz = (nz + 1) / 2;
    if (std::min({cx, cy, cz}) < p_.min_coarse_cells) break;
    nx = cx;
    ny = cy;
    nz = cz;
  }
  lv_.resize(nl);
  Level& L = lv_[0];
  sizeLevel(&L, A.nx, A.ny, A.nz);
  L.ox = A.ox.data();
  L.oy = A.oy.data();
  L.oz = A.oz.data();
  L.label = label;
  L.rows = A.rows;
  {
    float* d = L.diag.data();
    float* inv = L.inv_diag.data();
    const double* ad = A.diag.data();
    parallelFor(std::ptrdiff_t(L.rows.size()), [&](std::ptrdiff_t r) {
      const GridRow& g = L.rows[std::size_t(r)];
      for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
        d[q] = float(ad[q]);
        inv[q] = ad[q] > 0 ? float(1.0 / ad[q]) : 0.f;
      }
    });
  }
  finishLevel(&L);
  double scale = 1.0;
  const float *fwu = wu, *fwv = wv, *fww = ww;
  for (std::size_t l = 1; l < nl; ++l) {
    scale *= 0.25;  // R = P^T/8 averages; a coarse stencil of the same form is 4x the fine one
    coarsen(lv_[l - 1], fwu, fwv, fww, &lv_[l], scale);
    finishLevel(&lv_[l]);
    computeProlongationNorms(&lv_[l - 1], lv_[l]);
    fwu = lv_[l].wu.data();
    fwv = lv_[l].wv.data();
    fww = lv_[l].ww.data();
  }
}

void MultigridPreconditioner::build(const Eigen::Vector3i& n, const std::vector<int>& cell_of,
                                    const std::vector<unsigned char>& label, const std::vector<float>& wu,
                                    const std::vector<float>& wv, const std::vector<float>& ww, bool open_top,
                                    const Eigen::SparseMatrix<double>& A, const MultigridParams& params) {
  (void)open_top;  // carried by the top-face weights (0 on a closed top)
  compact_.resize(n);
  cell_of_.resize(cell_of.size());
  for (std::size_t r = 0; r < cell_of.size(); ++r) cell_of_[r] = int(compact_.pad) + cell_of[r];
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const long cr = cell_of_[it.row()], cc = cell_of_[c];
      const long d = cc - cr;
      if (d == 0) compact_.diag[cr] = it.value();
      else if (d == 1) compact_.ox[cr] = float(-it.value());
      else if (d == long(compact_.sy)) compact_.oy[cr] = float(-it.value());
      else if (d == long(compact_.sz)) compact_.oz[cr] = float(-it.value());
    }
  compact_.findRows();
  build(compact_, label, wu.data(), wv.data(), ww.data(), params);
}

void MultigridPreconditioner::finishLevel(Level* L) const {
  findBand(L);
  L->unknowns = 0;
  for (const GridRow& g : L->rows)
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) L->unknowns += L->diag[q] > 0;
}

void MultigridPreconditioner::coarsen(const Level& f, const float* fwu, const float* fwv, const float* fww, Level* c,
                                      double scale) const {
  sizeLevel(c, (f.nx + 1) / 2, (f.ny + 1) / 2, (f.nz + 1) / 2);
  const int nx = c->nx, ny = c->ny, nz = c->nz;
  const std::size_t nc = std::size_t(nx) * ny * nz;
  c->label.assign(nc, kMgSolid);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        bool air = false, fluid = false;
        for (int q = 0; q < 8; ++q) {
          const int fi = 2 * i + (q & 1), fj = 2 * j + ((q >> 1) & 1), fk = 2 * k + (q >> 2);
          if (fi >= f.nx || fj >= f.ny || fk >= f.nz) continue;
          const unsigned char l = f.label[f.idx(fi, fj, fk)];
          air = air || l == kMgAir;
          fluid = fluid || l == kMgFluid;
        }
        c->label[c->idx(i, j, k)] = air ? kMgAir : fluid ? kMgFluid : kMgSolid;
      }
  });
  // Restricted face fractions: mean of the 4 fine faces a coarse face covers (missing = wall).
  const auto fw = [](const float* w, int fnx, int fny, int i, int j, int k, int ni, int nj, int nk) {
    return (i < ni && j < nj && k < nk) ? double(w[std::size_t(i) + std::size_t(fnx) * (std::size_t(j) + std::size_t(fny) * k)]) : 0.0;
  };
  parallelAssign(&c->wu, std::size_t(nx + 1) * ny * nz, 0.f);
  parallelAssign(&c->wv, std::size_t(nx) * (ny + 1) * nz, 0.f);
  parallelAssign(&c->ww, std::size_t(nx) * ny * (nz + 1), 0.f);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const int fi = std::min(2 * i, f.nx);
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(fwu, f.nx + 1, f.ny, fi, 2 * j + (q & 1), 2 * k + (q >> 1), f.nx + 1, f.ny, f.nz);
        c->wu[std::size_t(i) + std::size_t(nx + 1) * (std::size_t(j) + std::size_t(ny) * k)] = float(s / 4);
      }
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int fj = std::min(2 * j, f.ny);
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(fwv, f.nx, f.ny + 1, 2 * i + (q & 1), fj, 2 * k + (q >> 1), f.nx, f.ny + 1, f.nz);
        c->wv[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny + 1) * k)] = float(s / 4);
      }
  });
  parallelFor(nz + 1, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    const int fk = std::min(2 * k, f.nz);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(fww, f.nx, f.ny, 2 * i + (q & 1), 2 * j + (q >> 1), fk, f.nx, f.ny, f.nz + 1);
        c->ww[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)] = float(s / 4);
      }
  });
  // Re-discretised operator: fluid-fluid faces couple, fluid-air faces are Dirichlet with p = 0
  // on the shared face (air_coupling 2: the coarse air cell holds the free surface, which is on
  // average nearer than its centre; fewer iterations than p = 0 at the air cell's centre,
  // docs/fluid.md), an open boundary face is Dirichlet half a cell away.
  // A fluid cell without any open face is demoted to solid (it has no coupling either).
  const double air_factor = p_.air_coupling;
  const auto wuc = [&](int i, int j, int k) { return double(c->wu[std::size_t(i) + std::size_t(nx + 1) * (std::size_t(j) + std::size_t(ny) * k)]); };
  const auto wvc = [&](int i, int j, int k) { return double(c->wv[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny + 1) * k)]); };
  const auto wwc = [&](int i, int j, int k) { return double(c->ww[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)]); };
  std::vector<unsigned char>& demote = flags_;
  demote.assign(nc, 0);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (c->label[c->idx(i, j, k)] != kMgFluid) continue;
        double d = 0;
        const auto face = [&](double w, int a, int b, int e) {
          if (w <= 0) return;
          if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) {
            d += 2 * w * scale;
            return;
          }
          const unsigned char l = c->label[c->idx(a, b, e)];
          if (l == kMgSolid) return;
          d += (l == kMgAir ? air_factor : 1.0) * w * scale;
        };
        face(wuc(i, j, k), i - 1, j, k);
        face(wuc(i + 1, j, k), i + 1, j, k);
        face(wvc(i, j, k), i, j - 1, k);
        face(wvc(i, j + 1, k), i, j + 1, k);
        face(wwc(i, j, k), i, j, k - 1);
        face(wwc(i, j, k + 1), i, j, k + 1);
        const std::size_t q = c->at(i, j, k);
        c->diag[q] = float(d);
        c->inv_diag[q] = d > 0 ? float(1.0 / d) : 0.f;
        if (!(d > 0)) demote[c->idx(i, j, k)] = 1;
      }
  });
  for (std::size_t q = 0; q < nc; ++q)
    if (demote[q]) c->label[q] = kMgSolid;
  for (std::vector<float>* v : {&c->own_ox, &c->own_oy, &c->own_oz}) parallelAssign(v, c->diag.size(), 0.f);
  parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (c->label[c->idx(i, j, k)] != kMgFluid) continue;
        const std::size_t q = c->at(i, j, k);
        if (i + 1 < nx && c->label[c->idx(i + 1, j, k)] == kMgFluid) c->own_ox[q] = float(wuc(i + 1, j, k) * scale);
        if (j + 1 < ny && c->label[c->idx(i, j + 1, k)] == kMgFluid) c->own_oy[q] = float(wvc(i, j + 1, k) * scale);
        if (k + 1 < nz && c->label[c->idx(i, j, k + 1)] == kMgFluid) c->own_oz[q] = float(wwc(i, j, k + 1) * scale);
      }
  });
  c->ox = c->own_ox.data();
  c->oy = c->own_oy.data();
  c->oz = c->own_oz.data();
  collectRows(nx, ny, nz, c->pad, c->diag.data(), &c->rows);
}

namespace {
// Trilinear weights of the (up to) 2 coarse cells along one axis for fine index f.
inline int axisWeights(int f, int nc, int* c, float* w) {
  const int p = f >> 1;
  c[0] = p;
  w[0] = 0.75f;
  const int o = (f & 1) ? p + 1 : p - 1;
  if (o >= 0 && o < nc) {
    c[1] = o;
    w[1] = 0.25f;
    return 2;
  }
  return 1;
}
}  // namespace

// Trilinear weights of the (up to 8) coarse cells that a fine cell interpolates from are
// renormalised over the coarse cells that are not solid: the correction next to a wall is
// extrapolated from the fluid side (Neumann) instead of being pulled towards 0, while an air
// neighbour keeps its weight and its value 0 (Dirichlet). pnorm holds the renormalisation; the
// restriction uses the same weights (R = P^T / 8), so the V-cycle stays symmetric.
void MultigridPreconditioner::computeProlongationNorms(Level* f, const Level& c) const {
  parallelFor(std::ptrdiff_t(f->rows.size()), [&](std::ptrdiff_t r) {
    const GridRow& g = f->rows[std::size_t(r)];
    int cj[2], ck[2];
    float wj[2], wk[2];
    const int nj = axisWeights(g.j, c.ny, cj, wj), nk = axisWeights(g.k, c.nz, ck, wk);
    for (int i = g.i0; i < g.i1; ++i) {
      const std::size_t q = g.q0 + i;
      if (!(f->diag[q] > 0)) continue;
      int ci[2];
      float wi[2];
      const int ni = axisWeights(i, c.nx, ci, wi);
      double sum = 0;
      for (int e = 0; e < nk; ++e)
        for (int b = 0; b < nj; ++b)
          for (int a = 0; a < ni; ++a)
            if (c.label[c.idx(ci[a], cj[b], ck[e])] != kMgSolid) sum += double(wi[a]) * wj[b] * wk[e];
      f->pnorm[q] = sum > 0 ? float(1.0 / sum) : 0.f;
    }
  });
}

void MultigridPreconditioner::findBand(Level* L) const {
  L->band[0].clear();
  L->band[1].clear();
  if (p_.boundary_sweeps <= 0 || p_.boundary_width <= 0) return;
  const int nx = L->nx, ny = L->ny, nz = L->nz;
  // Distance (in face steps through fluid cells) from the air cells, up to boundary_width: one
  // pass per layer, each cell looking at its 6 neighbours.
  std::vector<unsigned char>& dist = flags_;
  dist.assign(L->label.size(), 255);
  for (std::size_t q = 0; q < L->label.size(); ++q)
    if (L->label[q] == kMgAir) dist[q] = 0;
  for (int d = 1; d <= p_.boundary_width; ++d) {
    parallelFor(nz, [&](std::ptrdiff_t kk) {
      const int k = int(kk);
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t q = L->idx(i, j, k);
          if (dist[q] != 255 || !(L->diag[L->at(i, j, k)] > 0)) continue;
          const bool near = (i > 0 && dist[q - 1] == d - 1) || (i + 1 < nx && dist[q + 1] == d - 1) ||
                            (j > 0 && dist[q - nx] == d - 1) || (j + 1 < ny && dist[q + nx] == d - 1) ||
                            (k > 0 && dist[q - std::size_t(nx) * ny] == d - 1) ||
                            (k + 1 < nz && dist[q + std::size_t(nx) * ny] == d - 1);
          if (near) dist[q] = 254;  // marked this layer (set to d below, so that the layer reads d - 1 only)
        }
    });
    for (auto& x : dist)
      if (x == 254) x = (unsigned char)d;
  }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const unsigned char d = dist[L->idx(i, j, k)];
        if (d >= 1 && d <= p_.boundary_width) L->band[(i + j + k) & 1].push_back(L->at(i, j, k));
      }
}

// ------------------------------------------------------------------------------------------
// The V-cycle

namespace {
constexpr int kChunk = 256;  // cells per row chunk of the sweeps (a stack buffer)
}  // namespace

// Red-black Gauss-Seidel: the update of every cell of the row is computed (vectorised: the
// other colour's values are final), then only the cells of this colour take it.
void MultigridPreconditioner::sweep(Level& L, int colour) const {
  const std::size_t sy = L.sy, sz = L.sz;
  float* x = L.x.data();
  const float *b = L.b.data(), *inv = L.inv_diag.data(), *ox = L.ox, *oy = L.oy, *oz = L.oz;
  parallelFor(std::ptrdiff_t(L.rows.size()), [&](std::ptrdiff_t r) {
    const GridRow& g = L.rows[std::size_t(r)];
    float tmp[kChunk];
    for (int c0 = g.i0; c0 < g.i1; c0 += kChunk) {
      const int c1 = std::min(g.i1, c0 + kChunk);
      const std::size_t q0 = g.q0 + c0;
      const int m = c1 - c0;
      for (int t = 0; t < m; ++t) {
        const std::size_t q = q0 + t;
        const float s = b[q] + ox[q - 1] * x[q - 1] + ox[q] * x[q + 1] + oy[q - sy] * x[q - sy] + oy[q] * x[q + sy] +
                        oz[q - sz] * x[q - sz] + oz[q] * x[q + sz];
        tmp[t] = s * inv[q];
      }
      for (int t = ((c0 + g.j + g.k + colour) & 1); t < m; t += 2) x[q0 + t] = tmp[t];
    }
  }, 64);
}

void MultigridPreconditioner::bandSweep(Level& L, int colour) const {
  const std::size_t sy = L.sy, sz = L.sz;
  float* x = L.x.data();
  const float *b = L.b.data(), *inv = L.inv_diag.data(), *ox = L.ox, *oy = L.oy, *oz = L.oz;
  const std::vector<std::size_t>& band = L.band[colour];
  parallelFor(std::ptrdiff_t(band.size()), [&](std::ptrdiff_t t) {
    const std::size_t q = band[std::size_t(t)];
    const float s = b[q] + ox[q - 1] * x[q - 1] + ox[q] * x[q + 1] + oy[q - sy] * x[q - sy] + oy[q] * x[q + sy] +
                    oz[q - sz] * x[q - sz] + oz[q] * x[q + sz];
    x[q] = s * inv[q];
  }, 1024);
}

// r = (b - A x) * pnorm: the residual, already carrying the prolongation renormalisation that the
// restriction applies.
void MultigridPreconditioner::residual(Level& L) const {
  const std::size_t sy = L.sy, sz = L.sz;
  const float *x = L.x.data(), *b = L.b.data(), *d = L.diag.data(), *pn = L.pnorm.data(), *ox = L.ox, *oy = L.oy,
              *oz = L.oz;
  float* res = L.r.data();
  parallelFor(std::ptrdiff_t(L.rows.size()), [&](std::ptrdiff_t r) {
    const GridRow& g = L.rows[std::size_t(r)];
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
      const float s = b[q] - d[q] * x[q] + ox[q - 1] * x[q - 1] + ox[q] * x[q + 1] + oy[q - sy] * x[q - sy] +
                      oy[q] * x[q + sy] + oz[q - sz] * x[q - sz] + oz[q] * x[q + sz];
      res[q] = s * pn[q];
    }
  }, 64);
}

namespace {
// Restriction weights along an axis of the fine cells 2c-1, 2c, 2c+1, 2c+2 of coarse cell c.
constexpr float kRw[4] = {0.25f, 0.75f, 0.75f, 0.25f};
}  // namespace

// b_c = 1/8 sum_f w(f, c) r_f over the 4 x 4 x 4 fine cells around c, separably: the 16 fine rows
// are summed into one row of fine values, then 4 taps along x.
void MultigridPreconditioner::restrictTo(const Level& f, Level* c) const {
  const float* res = f.r.data();
  float* cb = c->b.data();
  const float* cd = c->diag.data();
  parallelFor(std::ptrdiff_t(c->rows.size()), [&](std::ptrdiff_t r) {
    const GridRow& g = c->rows[std::size_t(r)];
    const int fi0 = std::max(0, 2 * g.i0 - 1), fi1 = std::min(f.nx, 2 * g.i1 + 1);
    float acc[2 * kChunk + 4];
    for (int c0 = g.i0; c0 < g.i1; c0 += kChunk) {
      const int c1 = std::min(g.i1, c0 + kChunk);
      const int a0 = std::max(fi0, 2 * c0 - 1), a1 = std::min(fi1, 2 * c1 + 1);
      for (int t = 0; t < a1 - a0; ++t) acc[t] = 0.f;
      for (int dk = 0; dk < 4; ++dk) {
        const int fk = 2 * g.k - 1 + dk;
        if (fk < 0 || fk >= f.nz) continue;
        for (int dj = 0; dj < 4; ++dj) {
          const int fj = 2 * g.j - 1 + dj;
          if (fj < 0 || fj >= f.ny) continue;
          const float w = kRw[dj] * kRw[dk];
          const float* row = res + f.at(0, fj, fk);
          for (int t = 0; t < a1 - a0; ++t) acc[t] += w * row[a0 + t];
        }
      }
      for (int ci = c0; ci < c1; ++ci) {
        const std::size_t q = g.q0 + ci;
        if (!(cd[q] > 0)) {
          cb[q] = 0.f;
          continue;
        }
        float s = 0;
        for (int di = 0; di < 4; ++di) {
          const int fi = 2 * ci - 1 + di;
          if (fi >= a0 && fi < a1) s += kRw[di] * acc[fi - a0];
        }
        cb[q] = 0.125f * s;
      }
    }
  }, 16);
}

// x_f += pnorm_f sum_c w(f, c) x_c over the (up to) 8 coarse parents; x_c is 0 on cells that
// are not unknowns (solid, air), so only the normalisation needs the labels.
void MultigridPreconditioner::prolongAdd(const Level& c, Level* f) const {
  const float* cx = c.x.data();
  float* fx = f->x.data();
  const float* pn = f->pnorm.data();
  parallelFor(std::ptrdiff_t(f->rows.size()), [&](std::ptrdiff_t r) {
    const GridRow& g = f->rows[std::size_t(r)];
    int cj[2], ck[2];
    float wj[2], wk[2];
    const int nj = axisWeights(g.j, c.ny, cj, wj), nk = axisWeights(g.k, c.nz, ck, wk);
    // Coarse row values (with a zero ghost on each side) mixed over the (up to) 4 coarse rows.
    float u[kChunk / 2 + 4];
    for (int c0 = g.i0; c0 < g.i1; c0 += kChunk) {
      const int c1 = std::min(g.i1, c0 + kChunk);
      const int u0 = (c0 >> 1) - 1, u1 = ((c1 - 1) >> 1) + 2;  // coarse index range [u0, u1)
      for (int t = 0; t < u1 - u0; ++t) u[t] = 0.f;
      for (int e = 0; e < nk; ++e)
        for (int b = 0; b < nj; ++b) {
          const float w = wj[b] * wk[e];
          const float* row = cx + c.at(0, cj[b], ck[e]);
          const int lo = std::max(u0, 0), hi = std::min(u1, c.nx);
          for (int ci = lo; ci < hi; ++ci) u[ci - u0] += w * row[ci];
        }
      for (int i = c0; i < c1; ++i) {
        const int p = i >> 1, o = (i & 1) ? p + 1 : p - 1;
        const float v = 0.75f * u[p - u0] + 0.25f * u[o - u0];
        fx[g.q0 + i] += pn[g.q0 + i] * v;
      }
    }
  }, 64);
}

void MultigridPreconditioner::vcycle(int l) {
  Level& L = lv_[l];
  std::fill(L.x.begin(), L.x.end(), 0.f);
  if (l + 1 == int(lv_.size())) {
    for (int s = 0; s < p_.coarsest_sweeps; ++s) {
      sweep(L, 0);
      sweep(L, 1);
    }
    for (int s = 0; s < p_.coarsest_sweeps; ++s) {
      sweep(L, 1);
      sweep(L, 0);
    }
    return;
  }
  for (int s = 0; s < p_.pre_smooth; ++s) {
    sweep(L, 0);
    sweep(L, 1);
  }
  for (int s = 0; s < p_.boundary_sweeps; ++s) {
    bandSweep(L, 0);
    bandSweep(L, 1);
  }
  residual(L);
  restrictTo(L, &lv_[l + 1]);
  vcycle(l + 1);
  prolongAdd(lv_[l + 1], &L);
  for (int s = 0; s < p_.boundary_sweeps; ++s) {
    bandSweep(L, 1);
    bandSweep(L, 0);
  }
  for (int s = 0; s < p_.pre_smooth; ++s) {
    sweep(L, 1);
    sweep(L, 0);
  }
}

void MultigridPreconditioner::apply(const Eigen::VectorXd& r, Eigen::VectorXd* z) {
  Level& L = lv_[0];
  std::fill(L.b.begin(), L.b.end(), 0.f);
  for (std::size_t q = 0; q < cell_of_.size(); ++q) L.b[cell_of_[q]] = float(r[Eigen::Index(q)]);
  vcycle(0);
  z->resize(r.size());
  for (std::size_t q = 0; q < cell_of_.size(); ++q) (*z)[Eigen::Index(q)] = L.x[cell_of_[q]];
}

// The passes of one V-cycle over each level's row cells (4-byte values): a red-black half-sweep
// reads 3 couplings, the inverse diagonal, b and x and writes x (both colours share the cache
// lines, so each half-sweep streams the arrays); the residual reads the same plus diag and pnorm
// and writes r; the restriction reads r and writes the coarse b; the prolongation reads pnorm and
// x and writes x; x is zeroed once. Band sweeps count their cells only.
double MultigridPreconditioner::bytesPerVcycle() const {
  double bytes = 0;
  for (std::size_t l = 0; l < lv_.size(); ++l) {
    const Level& L = lv_[l];
    double cells = 0;
    for (const GridRow& g : L.rows) cells += g.i1 - g.i0;
    const double half = 7 * 4.0;
    if (l + 1 == lv_.size()) {
      bytes += cells * (4.0 * p_.coarsest_sweeps * half + 8);
      continue;
    }
    bytes += cells * (4.0 * p_.pre_smooth * half + 9 * 4.0 /* residual */ + 4 /* restriction */ + 12 /* prolongation */ +
                      4 /* zero x */ + 4 /* b written by the restriction (level 0: by CG) */);
    bytes += double(L.band[0].size() + L.band[1].size()) * 2.0 * p_.boundary_sweeps * half;
  }
  return bytes;
}

// ------------------------------------------------------------------------------------------
// CG

MgpcgResult solveMgpcg(const CellStencil& A, const std::vector<double>& b, MultigridPreconditioner& M,
                       double tolerance, int max_iterations, MgpcgVectors* work, std::vector<double>* xv, bool guess) {
  MgpcgResult res;
  const std::size_t n = A.size();
  if (!guess || xv->size() != n) {
    xv->assign(n, 0.0);
    guess = false;
  }
  std::vector<double>& r = work->r;
  std::vector<double>& p = work->p;
  std::vector<double>& Ap = work->Ap;
  r.assign(n, 0.0);
  p.assign(n, 0.0);
  Ap.assign(n, 0.0);
  std::vector<double> partial;
  const std::vector<GridRow>& rows = A.rows;
  const std::ptrdiff_t nr = std::ptrdiff_t(rows.size());
  double* x = xv->data();
  float* mb = M.rhs();
  const float* z = M.solution();
  const double* d = A.diag.data();
  const float *ox = A.ox.data(), *oy = A.oy.data(), *oz = A.oz.data();
  const std::size_t sy = A.sy, sz = A.sz;
  const double bn = std::sqrt(orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
    const GridRow& g = rows[std::size_t(t)];
    double s = 0;
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) s += b[q] * b[q];
    return s;
  }));
  if (!(bn > 0)) {
    xv->assign(n, 0.0);
    res.converged = true;
    return res;
  }
  // r = b - A x (x = 0 without a guess).
  double rn = std::sqrt(orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
    const GridRow& g = rows[std::size_t(t)];
    double s = 0;
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
      double rq = b[q];
      if (guess)
        rq -= d[q] * x[q] - (ox[q - 1] * x[q - 1] + ox[q] * x[q + 1] + oy[q - sy] * x[q - sy] + oy[q] * x[q + sy] +
                             oz[q - sz] * x[q - sz] + oz[q] * x[q + sz]);
      r[q] = rq;
      mb[q] = float(rq);
      s += rq * rq;
    }
    return s;
  }));
  const double thresh = tolerance * bn;
  if (rn <= thresh) {
    res.converged = true;
    res.relative_residual = rn / bn;
    return res;
  }
  M.vcycle();
  double rz = orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
    const GridRow& g = rows[std::size_t(t)];
    double s = 0;
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
      p[q] = z[q];
      s += r[q] * double(z[q]);
    }
    return s;
  });
  for (int it = 1; it <= max_iterations; ++it) {
    const double pAp = orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
      const GridRow& g = rows[std::size_t(t)];
      double s = 0;
      for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
        const double y = d[q] * p[q] - (ox[q - 1] * p[q - 1] + ox[q] * p[q + 1] + oy[q - sy] * p[q - sy] +
                                        oy[q] * p[q + sy] + oz[q - sz] * p[q - sz] + oz[q] * p[q + sz]);
        Ap[q] = y;
        s += p[q] * y;
      }
      return s;
    });
    if (!(pAp > 0) || !(rz > 0)) break;  // lost positive definiteness (not expected): stop, caller falls back
    const double alpha = rz / pAp;
    rn = std::sqrt(orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
      const GridRow& g = rows[std::size_t(t)];
      double s = 0;
      for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
        x[q] += alpha * p[q];
        const double rq = r[q] - alpha * Ap[q];
        r[q] = rq;
        mb[q] = float(rq);
        s += rq * rq;
      }
      return s;
    }));
    res.iterations = it;
    if (rn <= thresh) {
      res.converged = true;
      break;
    }
    M.vcycle();
    const double rz1 = orderedSum(nr, &partial, [&](std::ptrdiff_t t) {
      const GridRow& g = rows[std::size_t(t)];
      double s = 0;
      for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) s += r[q] * double(z[q]);
      return s;
    });
    const double beta = rz1 / rz;
    parallelFor(nr, [&](std::ptrdiff_t t) {
      const GridRow& g = rows[std::size_t(t)];
      for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) p[q] = z[q] + beta * p[q];
    });
    rz = rz1;
  }
  res.relative_residual = rn / bn;
  return res;
}

}  // namespace fluid
}  // namespace fiv
