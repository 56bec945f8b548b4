// MGPCG after McAdams, Sifakis and Teran (SCA 2010); see multigrid.h. Written here rather than
// taken from a library: Eigen has no multigrid, and the V-cycle has to know the MAC grid's cell
// labels and Batty face fractions to coarsen them (geometric, not algebraic, multigrid).
#include "fluid_in_video/fluid/multigrid.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace fiv {
namespace fluid {

void MultigridPreconditioner::build(const Eigen::Vector3i& n, const std::vector<int>& cell_of,
                                    const std::vector<unsigned char>& label, const std::vector<float>& wu,
                                    const std::vector<float>& wv, const std::vector<float>& ww, bool open_top,
                                    const Eigen::SparseMatrix<double>& A, const MultigridParams& params) {
  p_ = params;
  cell_of_ = cell_of;
  lv_.clear();
  lv_.emplace_back();
  Level& L = lv_.back();
  L.nx = n.x();
  L.ny = n.y();
  L.nz = n.z();
  const std::size_t nc = std::size_t(L.nx) * L.ny * L.nz;
  L.diag.assign(nc, 0.0);
  L.ox.assign(nc, 0.0);
  L.oy.assign(nc, 0.0);
  L.oz.assign(nc, 0.0);
  L.label = label;
  L.wu = wu;
  L.wv = wv;
  L.ww = ww;
  const long sx = 1, sy = L.nx, sz = long(L.nx) * L.ny;
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const int rr = int(it.row());
      const long cr = cell_of[rr], cc = cell_of[c];
      if (rr == c) {
        L.diag[cr] = it.value();
        continue;
      }
      const long d = cc - cr;
      if (d == sx) L.ox[cr] = -it.value();
      else if (d == sy) L.oy[cr] = -it.value();
      else if (d == sz) L.oz[cr] = -it.value();
    }
  L.x.assign(nc, 0.0);
  L.b.assign(nc, 0.0);
  L.r.assign(nc, 0.0);
  findBand(&L);
  double scale = 1.0;
  while (int(lv_.size()) < p_.max_levels) {
    const Level& f = lv_.back();
    const int cx = (f.nx + 1) / 2, cy = (f.ny + 1) / 2, cz = (f.nz + 1) / 2;
    if (std::min({cx, cy, cz}) < p_.min_coarse_cells) break;
    scale *= 0.25;  // R = P^T/8 averages; a coarse stencil of the same form is 4x the fine one
    Level c;
    coarsen(f, &c, open_top, scale);
    findBand(&c);
    lv_.push_back(std::move(c));
  }
}

void MultigridPreconditioner::coarsen(const Level& f, Level* c, bool open_top, double scale) const {
  (void)open_top;  // carried by the restricted top-face weights (0 on a closed top)
  c->nx = (f.nx + 1) / 2;
  c->ny = (f.ny + 1) / 2;
  c->nz = (f.nz + 1) / 2;
  const int nx = c->nx, ny = c->ny, nz = c->nz;
  const std::size_t nc = std::size_t(nx) * ny * nz;
  c->label.assign(nc, kMgSolid);
  for (int k = 0; k < nz; ++k)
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
  // Restricted face fractions: mean of the 4 fine faces a coarse face covers (missing = wall).
  const auto fw = [&](const std::vector<float>& w, int fnx, int fny, int i, int j, int k, int ni, int nj, int nk) {
    return (i < ni && j < nj && k < nk) ? double(w[std::size_t(i) + std::size_t(fnx) * (std::size_t(j) + std::size_t(fny) * k)]) : 0.0;
  };
  c->wu.assign(std::size_t(nx + 1) * ny * nz, 0.f);
  c->wv.assign(std::size_t(nx) * (ny + 1) * nz, 0.f);
  c->ww.assign(std::size_t(nx) * ny * (nz + 1), 0.f);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const int fi = std::min(2 * i, f.nx);
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(f.wu, f.nx + 1, f.ny, fi, 2 * j + (q & 1), 2 * k + (q >> 1), f.nx + 1, f.ny, f.nz);
        c->wu[std::size_t(i) + std::size_t(nx + 1) * (std::size_t(j) + std::size_t(ny) * k)] = float(s / 4);
      }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int fj = std::min(2 * j, f.ny);
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(f.wv, f.nx, f.ny + 1, 2 * i + (q & 1), fj, 2 * k + (q >> 1), f.nx, f.ny + 1, f.nz);
        c->wv[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny + 1) * k)] = float(s / 4);
      }
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int fk = std::min(2 * k, f.nz);
        double s = 0;
        for (int q = 0; q < 4; ++q) s += fw(f.ww, f.nx, f.ny, 2 * i + (q & 1), 2 * j + (q >> 1), fk, f.nx, f.ny, f.nz + 1);
        c->ww[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)] = float(s / 4);
      }
  // Re-discretised operator: fluid-fluid faces couple, fluid-air faces are Dirichlet with p = 0
  // on the shared face (air_coupling 2: the coarse air cell holds the free surface, which is on
  // average nearer than its centre; measured 6 / 9 iterations at 32^3 / 64^3 against 7 / 10
  // with p = 0 at the air cell's centre), an open boundary face is Dirichlet half a cell away.
  const double air_factor = p_.air_coupling;
  c->diag.assign(nc, 0.0);
  c->ox.assign(nc, 0.0);
  c->oy.assign(nc, 0.0);
  c->oz.assign(nc, 0.0);
  const auto wuc = [&](int i, int j, int k) { return double(c->wu[std::size_t(i) + std::size_t(nx + 1) * (std::size_t(j) + std::size_t(ny) * k)]); };
  const auto wvc = [&](int i, int j, int k) { return double(c->wv[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny + 1) * k)]); };
  const auto wwc = [&](int i, int j, int k) { return double(c->ww[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)]); };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = c->idx(i, j, k);
        if (c->label[q] != kMgFluid) continue;
        double d = 0;
        const auto face = [&](double w, int a, int b, int e, double* off) {
          if (w <= 0) return;
          if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) {
            d += 2 * w * scale;
            return;
          }
          const unsigned char l = c->label[c->idx(a, b, e)];
          if (l == kMgSolid) return;
          d += (l == kMgAir ? air_factor : 1.0) * w * scale;
          if (l == kMgFluid && off) *off = w * scale;
        };
        face(wuc(i, j, k), i - 1, j, k, nullptr);
        face(wuc(i + 1, j, k), i + 1, j, k, &c->ox[q]);
        face(wvc(i, j, k), i, j - 1, k, nullptr);
        face(wvc(i, j + 1, k), i, j + 1, k, &c->oy[q]);
        face(wwc(i, j, k), i, j, k - 1, nullptr);
        face(wwc(i, j, k + 1), i, j, k + 1, &c->oz[q]);
        c->diag[q] = d;
        if (!(d > 0)) c->label[q] = kMgSolid;
      }
  // A cell demoted above must not keep couplings from its neighbours.
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = c->idx(i, j, k);
        if (c->label[q] != kMgFluid) {
          c->ox[q] = c->oy[q] = c->oz[q] = 0;
          if (i > 0) c->ox[q - 1] = 0;
          if (j > 0) c->oy[q - nx] = 0;
          if (k > 0) c->oz[q - std::size_t(nx) * ny] = 0;
        }
      }
  c->x.assign(nc, 0.0);
  c->b.assign(nc, 0.0);
  c->r.assign(nc, 0.0);
}

void MultigridPreconditioner::sweep(Level& L, int colour) const {
  const int nx = L.nx, ny = L.ny, nz = L.nz;
  const std::size_t sy = nx, sz = std::size_t(nx) * ny;
  double* x = L.x.data();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const std::size_t row = std::size_t(nx) * (j + std::size_t(ny) * k);
      for (int i = (colour + j + k) & 1; i < nx; i += 2) {
        const std::size_t q = row + i;
        const double d = L.diag[q];
        if (d <= 0) continue;
        double s = L.b[q];
        if (i > 0) s += L.ox[q - 1] * x[q - 1];
        if (i < nx - 1) s += L.ox[q] * x[q + 1];
        if (j > 0) s += L.oy[q - sy] * x[q - sy];
        if (j < ny - 1) s += L.oy[q] * x[q + sy];
        if (k > 0) s += L.oz[q - sz] * x[q - sz];
        if (k < nz - 1) s += L.oz[q] * x[q + sz];
        x[q] = s / d;
      }
    }
}

void MultigridPreconditioner::findBand(Level* L) const {
  L->band[0].clear();
  L->band[1].clear();
  if (p_.boundary_sweeps <= 0 || p_.boundary_width <= 0) return;
  const int nx = L->nx, ny = L->ny, nz = L->nz;
  // Breadth-first distance (in face steps through fluid cells) from the air cells.
  std::vector<int> dist(L->label.size(), -1);
  std::vector<std::size_t> front, next;
  for (std::size_t q = 0; q < L->label.size(); ++q)
    if (L->label[q] == kMgAir) {
      dist[q] = 0;
      front.push_back(q);
    }
  for (int d = 1; d <= p_.boundary_width && !front.empty(); ++d) {
    next.clear();
    for (std::size_t q : front) {
      const int i = int(q % nx), j = int((q / nx) % ny), k = int(q / (std::size_t(nx) * ny));
      const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
      for (const auto& o : nb) {
        const int a = i + o[0], b = j + o[1], c = k + o[2];
        if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
        const std::size_t n = L->idx(a, b, c);
        if (dist[n] >= 0 || L->diag[n] <= 0) continue;
        dist[n] = d;
        next.push_back(n);
        L->band[(a + b + c) & 1].push_back(n);
      }
    }
    front.swap(next);
  }
  for (auto& v : L->band) std::sort(v.begin(), v.end());
}

void MultigridPreconditioner::bandSweep(Level& L, int colour) const {
  const int nx = L.nx, ny = L.ny, nz = L.nz;
  const std::size_t sy = nx, sz = std::size_t(nx) * ny;
  double* x = L.x.data();
  for (std::size_t q : L.band[colour]) {
    const int i = int(q % nx), j = int((q / nx) % ny), k = int(q / sz);
    double s = L.b[q];
    if (i > 0) s += L.ox[q - 1] * x[q - 1];
    if (i < nx - 1) s += L.ox[q] * x[q + 1];
    if (j > 0) s += L.oy[q - sy] * x[q - sy];
    if (j < ny - 1) s += L.oy[q] * x[q + sy];
    if (k > 0) s += L.oz[q - sz] * x[q - sz];
    if (k < nz - 1) s += L.oz[q] * x[q + sz];
    x[q] = s / L.diag[q];
  }
}

void MultigridPreconditioner::residual(Level& L) const {
  const int nx = L.nx, ny = L.ny, nz = L.nz;
  const std::size_t sy = nx, sz = std::size_t(nx) * ny;
  const double* x = L.x.data();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = L.idx(i, j, k);
        const double d = L.diag[q];
        if (d <= 0) {
          L.r[q] = 0;
          continue;
        }
        double s = L.b[q] - d * x[q];
        if (i > 0) s += L.ox[q - 1] * x[q - 1];
        if (i < nx - 1) s += L.ox[q] * x[q + 1];
        if (j > 0) s += L.oy[q - sy] * x[q - sy];
        if (j < ny - 1) s += L.oy[q] * x[q + sy];
        if (k > 0) s += L.oz[q - sz] * x[q - sz];
        if (k < nz - 1) s += L.oz[q] * x[q + sz];
        L.r[q] = s;
      }
}

namespace {
// Trilinear weights of the (up to) 2 coarse cells along one axis for fine index f.
inline int axisWeights(int f, int nc, int* c, double* w) {
  const int p = f >> 1;
  c[0] = p;
  w[0] = 0.75;
  const int o = (f & 1) ? p + 1 : p - 1;
  if (o >= 0 && o < nc) {
    c[1] = o;
    w[1] = 0.25;
    return 2;
  }
  return 1;
}
}  // namespace

// Trilinear weights of the (up to 8) coarse cells that fine cell (i, j, k) interpolates from,
// renormalised over the coarse cells that are not solid: the correction next to a wall is
// extrapolated from the fluid side (Neumann) instead of being pulled towards 0, while an air
// neighbour keeps its weight and its value 0 (Dirichlet). Restriction uses the same weights
// (R = P^T / 8), so the V-cycle stays symmetric.
int MultigridPreconditioner::stencil(const Level& c, int i, int j, int k, std::size_t* q, double* w) const {
  int ci[2], cj[2], ck[2];
  double wi[2], wj[2], wk[2];
  const int ni = axisWeights(i, c.nx, ci, wi), nj = axisWeights(j, c.ny, cj, wj), nk = axisWeights(k, c.nz, ck, wk);
  int m = 0;
  double sum = 0;
  for (int c3 = 0; c3 < nk; ++c3)
    for (int b = 0; b < nj; ++b)
      for (int a = 0; a < ni; ++a) {
        const std::size_t cq = c.idx(ci[a], cj[b], ck[c3]);
        if (c.label[cq] == kMgSolid) continue;
        q[m] = cq;
        w[m] = wi[a] * wj[b] * wk[c3];
        sum += w[m];
        ++m;
      }
  if (sum > 0)
    for (int t = 0; t < m; ++t) w[t] /= sum;
  return m;
}

void MultigridPreconditioner::restrictTo(const Level& f, Level* c) const {
  std::fill(c->b.begin(), c->b.end(), 0.0);
  std::size_t q[8];
  double w[8];
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const double r = f.r[f.idx(i, j, k)];
        if (r == 0) continue;
        const int m = stencil(*c, i, j, k, q, w);
        for (int t = 0; t < m; ++t)
          if (c->diag[q[t]] > 0) c->b[q[t]] += 0.125 * w[t] * r;
      }
}

void MultigridPreconditioner::prolongAdd(const Level& c, Level* f) const {
  std::size_t q[8];
  double w[8];
  for (int k = 0; k < f->nz; ++k)
    for (int j = 0; j < f->ny; ++j)
      for (int i = 0; i < f->nx; ++i) {
        const std::size_t fq = f->idx(i, j, k);
        if (f->diag[fq] <= 0) continue;
        const int m = stencil(c, i, j, k, q, w);
        double s = 0;
        for (int t = 0; t < m; ++t) s += w[t] * c.x[q[t]];
        f->x[fq] += s;
      }
}

void MultigridPreconditioner::vcycle(int l) {
  Level& L = lv_[l];
  std::fill(L.x.begin(), L.x.end(), 0.0);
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
  std::fill(L.b.begin(), L.b.end(), 0.0);
  for (std::size_t q = 0; q < cell_of_.size(); ++q) L.b[cell_of_[q]] = r[Eigen::Index(q)];
  vcycle(0);
  z->resize(r.size());
  for (std::size_t q = 0; q < cell_of_.size(); ++q) (*z)[Eigen::Index(q)] = L.x[cell_of_[q]];
}

MgpcgResult solveMgpcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, MultigridPreconditioner& M,
                       double tolerance, int max_iterations, Eigen::VectorXd* x) {
  MgpcgResult res;
  const Eigen::Index n = b.size();
  x->setZero(n);
  const double bn = b.norm();
  if (!(bn > 0)) {
    res.converged = true;
    return res;
  }
  Eigen::VectorXd r = b, z(n), p(n), Ap(n);
  M.apply(r, &z);
  p = z;
  double rz = r.dot(z);
  const double thresh = tolerance * bn;
  double rn = bn;
  for (int it = 1; it <= max_iterations; ++it) {
    Ap.noalias() = A * p;
    const double pAp = p.dot(Ap);
    if (!(pAp > 0) || !(rz > 0)) break;  // lost positive definiteness (not expected): stop, caller falls back
    const double alpha = rz / pAp;
    *x += alpha * p;
    r -= alpha * Ap;
    rn = r.norm();
    res.iterations = it;
    if (rn <= thresh) {
      res.converged = true;
      break;
    }
    M.apply(r, &z);
    const double rz1 = r.dot(z);
    p = z + (rz1 / rz) * p;
    rz = rz1;
  }
  res.relative_residual = rn / bn;
  return res;
}

}  // namespace fluid
}  // namespace fiv
