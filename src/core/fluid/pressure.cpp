#include "fluid_in_video/fluid/pressure.h"

#include "fluid_in_video/fluid/multigrid.h"

#include "parallel.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <numeric>
#include <vector>

namespace fiv {
namespace fluid {

using detail::parallelFor;
using detail::parallelMax;

float fractionInside(float a, float b) {
  if (a < 0 && b < 0) return 1.f;
  if (a < 0 && b >= 0) return a / (a - b);
  if (a >= 0 && b < 0) return b / (b - a);
  return 0.f;
}

namespace {
void cycle(float* l) {
  const float t = l[0];
  l[0] = l[1]; l[1] = l[2]; l[2] = l[3]; l[3] = t;
}
}  // namespace

float fractionInside(float phi_bl, float phi_br, float phi_tr, float phi_tl) {
  const int inside = (phi_bl < 0) + (phi_br < 0) + (phi_tr < 0) + (phi_tl < 0);
  float l[4] = {phi_bl, phi_br, phi_tr, phi_tl};
  if (inside == 4) return 1.f;
  if (inside == 0) return 0.f;
  if (inside == 3) {
    while (l[0] < 0) cycle(l);
    const float s0 = 1 - fractionInside(l[0], l[3]), s1 = 1 - fractionInside(l[0], l[1]);
    return 1 - 0.5f * s0 * s1;
  }
  if (inside == 1) {
    while (l[0] >= 0) cycle(l);
    return 0.5f * fractionInside(l[0], l[3]) * fractionInside(l[0], l[1]);
  }
  // two inside
  while (l[0] >= 0 || !(l[1] < 0 || l[2] < 0)) cycle(l);
  if (l[1] < 0) return 0.5f * (fractionInside(l[0], l[3]) + fractionInside(l[1], l[2]));
  const float mid = 0.25f * (l[0] + l[1] + l[2] + l[3]);
  if (mid < 0) {
    float area = 0.5f * (1 - fractionInside(l[0], l[3])) * (1 - fractionInside(l[2], l[3]));
    area += 0.5f * (1 - fractionInside(l[2], l[1])) * (1 - fractionInside(l[0], l[1]));
    return 1 - area;
  }
  float area = 0.5f * fractionInside(l[0], l[1]) * fractionInside(l[0], l[3]);
  area += 0.5f * fractionInside(l[2], l[1]) * fractionInside(l[2], l[3]);
  return area;
}

void computeFaceWeights(const GridSpec& g, const SolidField& s, bool open_top, FaceWeights* fw) {
  const int nx = g.n.x(), ny = g.n.y(), nz = g.n.z();
  // Every face is written below: only the shapes are set here.
  const auto shape = [](Array3f* a, int x, int y, int z) {
    if (a->nx != x || a->ny != y || a->nz != z) a->resize(x, y, z, 0.f);
  };
  shape(&fw->u, nx + 1, ny, nz);
  shape(&fw->v, nx, ny + 1, nz);
  shape(&fw->w, nx, ny, nz + 1);
  const auto& p = s.phi;
  const auto clean = [](float f) {
    f = std::clamp(1.f - f, 0.f, 1.f);
    return f < 1e-3f ? 0.f : f;
  };
  parallelFor(nz + 1, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    if (k < nz) {
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i <= nx; ++i)
          fw->u(i, j, k) = (i == 0 || i == nx) ? 0.f
                           : clean(fractionInside(p(i, j, k), p(i, j + 1, k), p(i, j + 1, k + 1), p(i, j, k + 1)));
      for (int j = 0; j <= ny; ++j)
        for (int i = 0; i < nx; ++i)
          fw->v(i, j, k) = (j == 0 || j == ny) ? 0.f
                           : clean(fractionInside(p(i, j, k), p(i + 1, j, k), p(i + 1, j, k + 1), p(i, j, k + 1)));
    }
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const float f = clean(fractionInside(p(i, j, k), p(i + 1, j, k), p(i + 1, j + 1, k), p(i, j + 1, k)));
        fw->w(i, j, k) = k == 0 ? 0.f : (k == nz ? (open_top ? f : 0.f) : f);
      }
  });
}

namespace {

struct Ctx {
  const GridSpec& g;
  const Array3f* wt[3];
  const Array3f* us[3];
  Array3f* vel[3];
  const Array3f* phi;
  int nx, ny, nz;
  Ctx(const GridSpec& grid, const FaceWeights& fw, const SolidField& s, const Array3f* liquid, Array3f* u, Array3f* v,
      Array3f* w)
      : g(grid), wt{&fw.u, &fw.v, &fw.w}, us{&s.u, &s.v, &s.w}, vel{u, v, w}, phi(liquid), nx(grid.n.x()),
        ny(grid.n.y()), nz(grid.n.z()) {}
  static void off(int a, int& i, int& j, int& k) { (a == 0 ? i : a == 1 ? j : k) += 1; }
  float openSum(int i, int j, int k) const {
    float s = 0;
    for (int a = 0; a < 3; ++a) {
      int i1 = i, j1 = j, k1 = k;
      off(a, i1, j1, k1);
      s += (*wt[a])(i, j, k) + (*wt[a])(i1, j1, k1);
    }
    return s;
  }
  bool inGrid(int i, int j, int k) const { return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz; }
  bool fluid(int i, int j, int k) const {
    if (!inGrid(i, j, k)) return false;
    if (phi && (*phi)(i, j, k) >= 0.f) return false;
    return openSum(i, j, k) > 0.f;
  }
  double divergence(int i, int j, int k) const {
    double d = 0;
    for (int a = 0; a < 3; ++a) {
      int i1 = i, j1 = j, k1 = k;
      off(a, i1, j1, k1);
      const double wl = (*wt[a])(i, j, k), wh = (*wt[a])(i1, j1, k1);
      d += wh * (*vel[a])(i1, j1, k1) + (1 - wh) * (*us[a])(i1, j1, k1);
      d -= wl * (*vel[a])(i, j, k) + (1 - wl) * (*us[a])(i, j, k);
    }
    return d;
  }
};

}  // namespace

double maxDivergence(const GridSpec& grid, const FaceWeights& fw, const SolidField& solid, const Array3f* liquid_phi,
                     const Array3f& u, const Array3f& v, const Array3f& w) {
  Ctx c(grid, fw, solid, liquid_phi, const_cast<Array3f*>(&u), const_cast<Array3f*>(&v), const_cast<Array3f*>(&w));
  return parallelMax(c.nz, 0.0, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    double m = 0;
    for (int j = 0; j < c.ny; ++j)
      for (int i = 0; i < c.nx; ++i)
        if (c.fluid(i, j, k)) m = std::max(m, std::abs(c.divergence(i, j, k)));
    return m;
  });
}

// ------------------------------------------------------------------------------------------
// projectPressure, in passes: cell labels, stencil and right-hand side, null spaces, solve,
// velocity update. The system is never assembled as a sparse matrix (the IC-PCG baseline and
// fallback build one from the stencil).

struct PressureWorkspace::Impl {
  CellStencil A;
  std::vector<double> b, q;            // padded like A
  std::vector<unsigned char> label;    // per cell, unpadded: kMgFluid / kMgAir / kMgSolid
  std::vector<unsigned char> dirichlet;  // per cell, padded: the row has a Dirichlet term (air, open top)
  std::vector<int> seg;                // per cell, padded: segment of the null-space analysis
  std::vector<int> row_segments;       // per grid row: first segment id
  std::vector<int> parent;             // union-find over segments
  MultigridPreconditioner mg;
  MgpcgVectors cg;
};

PressureWorkspace::PressureWorkspace() : impl_(std::make_unique<Impl>()) {}
PressureWorkspace::~PressureWorkspace() = default;
PressureWorkspace::PressureWorkspace(const PressureWorkspace&) : impl_(std::make_unique<Impl>()) {}
PressureWorkspace& PressureWorkspace::operator=(const PressureWorkspace&) { return *this; }

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// theta: fraction of the centre-to-centre distance from fluid cell to the free surface.
inline double theta(float pc, float pn) { return std::max(double(pc / (pc - pn)), 0.01); }

// Pass 1: a cell is fluid when it is liquid (or smoke: any cell) with an open face; air when
// the liquid level set is >= 0 there; else solid. Returns the number of fluid cells.
int labelCells(const Ctx& c, std::vector<unsigned char>* label) {
  label->resize(std::size_t(c.nx) * c.ny * c.nz);
  std::vector<int> count(std::size_t(c.nz), 0);
  parallelFor(c.nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    int n = 0;
    for (int j = 0; j < c.ny; ++j)
      for (int i = 0; i < c.nx; ++i) {
        const std::size_t q = std::size_t(i) + std::size_t(c.nx) * (std::size_t(j) + std::size_t(c.ny) * k);
        unsigned char l = kMgSolid;
        if (c.fluid(i, j, k)) {
          l = kMgFluid;
          ++n;
        } else if (c.phi && (*c.phi)(i, j, k) >= 0.f) {
          l = kMgAir;
        }
        (*label)[q] = l;
      }
    count[std::size_t(k)] = n;
  });
  return std::accumulate(count.begin(), count.end(), 0);
}

// Pass 2: the variational operator (Batty 2007: face weights as coefficients, ghost fluid at the
// free surface, p = 0 on an open top face half a cell away) and b = -(divergence - target).
// Returns max |divergence - target| over the fluid cells.
double assembleStencil(const Ctx& c, const Array3f* target, PressureWorkspace::Impl* ws) {
  CellStencil& A = ws->A;
  const std::vector<unsigned char>& label = ws->label;
  const int nx = c.nx, ny = c.ny, nz = c.nz;
  const std::size_t cy = std::size_t(nx), cz = cy * std::size_t(ny);
  const std::ptrdiff_t step[3] = {1, std::ptrdiff_t(cy), std::ptrdiff_t(cz)};  // to the next cell along each axis
  float* const off_diag[3] = {A.ox.data(), A.oy.data(), A.oz.data()};
  return parallelMax(nz, 0.0, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    double m = 0;
    for (int j = 0; j < ny; ++j) {
      // Per axis the rows of the cells' low and high faces: weights, velocities, solid velocities.
      const float *wlo[3], *whi[3], *vlo[3], *vhi[3], *slo[3], *shi[3];
      for (int a = 0; a < 3; ++a) {
        const Array3f& W = *c.wt[a];
        const std::size_t lo = W.idx(0, j, k), hi = a == 0 ? lo + 1 : a == 1 ? W.idx(0, j + 1, k) : W.idx(0, j, k + 1);
        wlo[a] = W.a.data() + lo, whi[a] = W.a.data() + hi;
        vlo[a] = c.vel[a]->a.data() + lo, vhi[a] = c.vel[a]->a.data() + hi;
        slo[a] = c.us[a]->a.data() + lo, shi[a] = c.us[a]->a.data() + hi;
      }
      const std::size_t c0 = cy * std::size_t(j) + cz * std::size_t(k);
      const std::size_t q0 = A.at(0, j, k);
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = q0 + std::size_t(i), cell = c0 + std::size_t(i);
        A.ox[q] = A.oy[q] = A.oz[q] = 0.f;
        if (label[cell] != kMgFluid) {
          A.diag[q] = 0.0;
          ws->b[q] = 0.0;
          ws->dirichlet[q] = 0;
          continue;
        }
        double div = 0;  // Ctx::divergence
        for (int a = 0; a < 3; ++a) {
          const double wl = wlo[a][i], wh = whi[a][i];
          div += wh * vhi[a][i] + (1 - wh) * shi[a][i];
          div -= wl * vlo[a][i] + (1 - wl) * slo[a][i];
        }
        const double d = div - (target ? double(target->a[cell]) : 0.0);
        m = std::max(m, std::abs(d));
        ws->b[q] = -d;
        double diag = 0;
        bool dir = false;
        const int at[3] = {i, j, k}, n[3] = {nx, ny, nz};
        for (int a = 0; a < 3; ++a)
          for (int side = 0; side < 2; ++side) {
            const float wf = side == 1 ? whi[a][i] : wlo[a][i];
            if (wf <= 0) continue;
            const int t = at[a] + (side == 1 ? 1 : -1);
            if (t < 0 || t >= n[a]) {  // open top: p = 0 on the face
              diag += wf / 0.5;
              dir = true;
              continue;
            }
            const std::size_t nb = std::size_t(std::ptrdiff_t(cell) + (side == 1 ? step[a] : -step[a]));
            if (label[nb] == kMgFluid) {
              diag += wf;
              if (side == 1) off_diag[a][q] = wf;
            } else if (label[nb] == kMgAir) {
              diag += wf / theta(c.phi->a[cell], c.phi->a[nb]);
              dir = true;
            }
          }
        A.diag[q] = diag;
        ws->dirichlet[q] = dir;
      }
    }
    return m;
  });
}

int findRoot(std::vector<int>& parent, int a) {
  while (parent[std::size_t(a)] != a) {
    parent[std::size_t(a)] = parent[std::size_t(parent[std::size_t(a)])];
    a = parent[std::size_t(a)];
  }
  return a;
}

// Pass 3: connected components of the fluid cells. One that touches no free surface (a closed
// tank, a pocket inside a moving solid) has a constant null space: remove the mean of its
// right-hand side (compatibility) and shift its diagonal slightly so that CG and IC stay defined.
// Components are found on row segments (runs of cells coupled along x), joined by union-find.
void fixNullSpaces(PressureWorkspace::Impl* ws) {
  CellStencil& A = ws->A;
  const int nrows = A.ny * A.nz;
  ws->row_segments.resize(std::size_t(nrows) + 1);
  ws->seg.resize(A.size());
  int* seg = ws->seg.data();
  // Segments per row (a segment starts at a fluid cell not coupled to its -x neighbour).
  parallelFor(nrows, [&](std::ptrdiff_t r) {
    const std::size_t q0 = A.pad + std::size_t(A.nx) * std::size_t(r);
    int n = 0;
    for (int i = 0; i < A.nx; ++i) {
      const std::size_t q = q0 + i;
      if (A.diag[q] > 0 && !(i > 0 && A.ox[q - 1] > 0)) ++n;
    }
    ws->row_segments[std::size_t(r) + 1] = n;
  });
  ws->row_segments[0] = 0;
  for (int r = 0; r < nrows; ++r) ws->row_segments[std::size_t(r) + 1] += ws->row_segments[std::size_t(r)];
  const int nseg = ws->row_segments[std::size_t(nrows)];
  if (nseg == 0) return;
  std::vector<char> seg_dir(std::size_t(nseg), 0);
  parallelFor(nrows, [&](std::ptrdiff_t r) {
    const std::size_t q0 = A.pad + std::size_t(A.nx) * std::size_t(r);
    int s = ws->row_segments[std::size_t(r)] - 1;
    for (int i = 0; i < A.nx; ++i) {
      const std::size_t q = q0 + i;
      if (!(A.diag[q] > 0)) continue;
      if (!(i > 0 && A.ox[q - 1] > 0)) ++s;
      seg[q] = s;
      if (ws->dirichlet[q]) seg_dir[std::size_t(s)] = 1;
    }
  });
  std::vector<int>& parent = ws->parent;
  parent.resize(std::size_t(nseg));
  std::iota(parent.begin(), parent.end(), 0);
  for (const GridRow& g : A.rows)
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q) {
      if (A.oy[q] > 0) {
        const int a = findRoot(parent, seg[q]), b = findRoot(parent, seg[q + A.sy]);
        if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
      }
      if (A.oz[q] > 0) {
        const int a = findRoot(parent, seg[q]), b = findRoot(parent, seg[q + A.sz]);
        if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
      }
    }
  std::vector<char> root_dir(std::size_t(nseg), 0);
  bool closed = false;
  for (int s = 0; s < nseg; ++s) root_dir[std::size_t(findRoot(parent, s))] |= seg_dir[std::size_t(s)];
  for (int s = 0; s < nseg; ++s)
    if (findRoot(parent, s) == s && !root_dir[std::size_t(s)]) closed = true;
  if (!closed) return;
  // Mean of b over each closed component, in cell order (deterministic), then the fix.
  std::vector<double> sum(std::size_t(nseg), 0.0);
  std::vector<long> cnt(std::size_t(nseg), 0);
  for (const GridRow& g : A.rows)
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q)
      if (A.diag[q] > 0) {
        const int root = parent[std::size_t(seg[q])];
        if (root_dir[std::size_t(root)]) continue;
        sum[std::size_t(root)] += ws->b[q];
        ++cnt[std::size_t(root)];
      }
  for (const GridRow& g : A.rows)
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q)
      if (A.diag[q] > 0) {
        const int root = parent[std::size_t(seg[q])];
        if (root_dir[std::size_t(root)]) continue;
        ws->b[q] -= sum[std::size_t(root)] / double(cnt[std::size_t(root)]);
        A.diag[q] += 1e-9 * A.diag[q] + 1e-12;
      }
}

// IC-PCG (the baseline) on the stencil as a sparse matrix over the fluid cells, with a
// Jacobi-PCG fallback when the incomplete-Cholesky factor breaks down (tiny fractional faces can
// make it indefinite). Returns false when even that fails (q set to 0).
void solveIncompleteCholesky(const PressureParams& params, PressureWorkspace::Impl* ws, PressureStats* st) {
  const CellStencil& A = ws->A;
  std::vector<int> id(A.size(), -1);
  std::vector<std::size_t> cell;
  for (const GridRow& g : A.rows)
    for (std::size_t q = g.q0 + g.i0; q < g.q0 + g.i1; ++q)
      if (A.diag[q] > 0) {
        id[q] = int(cell.size());
        cell.push_back(q);
      }
  const int n = int(cell.size());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(std::size_t(n) * 7);
  Eigen::VectorXd b(n);
  for (int r = 0; r < n; ++r) {
    const std::size_t q = cell[std::size_t(r)];
    b[r] = ws->b[q];
    trip.emplace_back(r, r, A.diag[q]);
    const std::size_t nb[3] = {q + 1, q + A.sy, q + A.sz};
    const float o[3] = {A.ox[q], A.oy[q], A.oz[q]};
    for (int a = 0; a < 3; ++a)
      if (o[a] > 0) {
        trip.emplace_back(r, id[nb[a]], -double(o[a]));
        trip.emplace_back(id[nb[a]], r, -double(o[a]));
      }
  }
  Eigen::SparseMatrix<double> M(n, n);
  M.setFromTriplets(trip.begin(), trip.end());
  Eigen::VectorXd x;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                           Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
      cg;
  cg.setTolerance(params.tolerance);
  cg.setMaxIterations(params.max_iterations);
  const auto tb = Clock::now();
  cg.compute(M);
  st->precond_ms = msSince(tb);
  const auto ti = Clock::now();
  bool ok = false;
  if (cg.info() == Eigen::Success) {
    x = cg.solve(b);
    st->iterate_ms = msSince(ti);
    st->iterations = int(cg.iterations());
    st->relative_residual = cg.error();
    st->converged = cg.info() == Eigen::Success;
    ok = cg.info() == Eigen::Success && x.allFinite();
  }
  if (!ok) {
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> jcg;
    jcg.setTolerance(params.tolerance);
    jcg.setMaxIterations(4 * params.max_iterations);
    jcg.compute(M);
    x = jcg.solve(b);
    st->iterations = int(jcg.iterations());
    st->relative_residual = jcg.error();
    st->converged = jcg.info() == Eigen::Success && x.allFinite();
    st->fallback = true;
    if (!x.allFinite()) x.setZero();
  }
  ws->q.assign(A.size(), 0.0);
  for (int r = 0; r < n; ++r) ws->q[cell[std::size_t(r)]] = x[r];
}

// Pass 4: MGPCG (IC-PCG if asked for or if MGPCG fails).
void solveSystem(const GridSpec& grid, const FaceWeights& fw, const PressureParams& params, PressureWorkspace::Impl* ws,
                 PressureStats* st) {
  bool done = false;
  if (params.solver == PressureSolver::kMultigrid && grid.n.minCoeff() >= 2) {
    // The cell labels (fluid / air = Dirichlet / solid) and the Batty face fractions are what
    // the coarse levels are built from.
    const auto tb = Clock::now();
    ws->mg.build(ws->A, ws->label, fw.u.a.data(), fw.v.a.data(), fw.w.a.data());
    st->precond_ms = msSince(tb);
    const auto ti = Clock::now();
    // Warm start: the last solution (scaled) on the cells that are unknowns now, 0 elsewhere.
    const bool guess = params.warm_start > 0 && ws->q.size() == ws->A.size();
    if (guess) {
      const double scale = params.warm_start;
      const std::ptrdiff_t n = std::ptrdiff_t(ws->q.size()), block = 16384;
      parallelFor((n + block - 1) / block, [&](std::ptrdiff_t b) {
        for (std::ptrdiff_t q = b * block; q < std::min(n, (b + 1) * block); ++q)
          ws->q[std::size_t(q)] = ws->A.diag[std::size_t(q)] > 0 ? ws->q[std::size_t(q)] * scale : 0.0;
      });
    }
    const MgpcgResult mr =
        solveMgpcg(ws->A, ws->b, ws->mg, params.tolerance, params.max_iterations, &ws->cg, &ws->q, guess);
    st->iterate_ms = msSince(ti);
    st->multigrid = true;
    st->levels = ws->mg.levels();
    // CG's own passes over the row cells (8-byte values): A p with p.Ap (p, diag, 3 couplings
    // of 4 bytes, Ap), x/r update with |r|^2 (x, p, r, Ap, writing x, r and the V-cycle's float
    // b), r.z (r, float z), p = z + beta p.
    double row_cells = 0;
    for (const GridRow& g : ws->A.rows) row_cells += g.i1 - g.i0;
    st->iteration_bytes = ws->mg.bytesPerVcycle() + row_cells * (36 + 52 + 12 + 20);
    st->iterations = mr.iterations;
    st->relative_residual = mr.relative_residual;
    st->converged = mr.converged;
    done = mr.converged && std::all_of(ws->q.begin(), ws->q.end(), [](double v) { return std::isfinite(v); });
    if (!done) st->fallback = true;  // IC-PCG below
  }
  if (!done) solveIncompleteCholesky(params, ws, st);
}

// Pass 5: u -= grad q on every open face next to a fluid cell (ghost fluid at the free surface,
// q = -q_inside beyond an open top); covered faces take the solid velocity.
void updateVelocities(const Ctx& c, const PressureWorkspace::Impl& ws, Array3<unsigned char>* valid[3]) {
  const CellStencil& A = ws.A;
  const int nx = c.nx, ny = c.ny, nz = c.nz;
  for (int a = 0; a < 3; ++a) {
    Array3f& ua = *c.vel[a];
    const Array3f& wa = *c.wt[a];
    const Array3f& sa = *c.us[a];
    if (valid[a]) detail::parallelAssign(valid[a], ua.nx, ua.ny, ua.nz, (unsigned char)0);
    parallelFor(ua.nz, [&](std::ptrdiff_t kk) {
      const int k = int(kk);
      for (int j = 0; j < ua.ny; ++j) {
        // Row pointers: the faces, and the cells on their high (i, j, k) and low (one step down axis a)
        // sides, each null where that row of cells is outside the grid (x: per face, below).
        const std::size_t f0 = ua.idx(0, j, k);
        float* u = ua.a.data() + f0;
        const float* w = wa.a.data() + f0;
        const float* us = sa.a.data() + f0;
        unsigned char* ok = valid[a] ? valid[a]->a.data() + f0 : nullptr;
        const int hj = j, hk = k, lj = a == 1 ? j - 1 : j, lk = a == 2 ? k - 1 : k;
        const bool high_row = hj < ny && hk < nz, low_row = lj >= 0 && lk >= 0;
        const std::size_t hc = std::size_t(nx) * (std::size_t(hj) + std::size_t(ny) * std::size_t(hk));
        const std::size_t lc = low_row ? std::size_t(nx) * (std::size_t(lj) + std::size_t(ny) * std::size_t(lk)) : 0;
        const int di = a == 0 ? 1 : 0;  // the low cell's x offset
        for (int i = 0; i < ua.nx; ++i) {
          if (w[i] <= 0.f) {
            u[i] = us[i];
            continue;
          }
          const int li = i - di;
          const bool hin = high_row && i < nx, lin = low_row && li >= 0;
          const bool hf = hin && ws.label[hc + std::size_t(i)] == kMgFluid;
          const bool lf = lin && ws.label[lc + std::size_t(li)] == kMgFluid;
          if (!lf && !hf) continue;
          double ql, qh;
          if (lf && hf) {
            ql = ws.q[A.at(li, lj, lk)];
            qh = ws.q[A.at(i, hj, hk)];
          } else if (lf) {
            ql = ws.q[A.at(li, lj, lk)];
            if (!hin) qh = -ql;  // open top
            else {
              const double th = theta(c.phi->a[lc + std::size_t(li)], c.phi->a[hc + std::size_t(i)]);
              qh = (th - 1.0) / th * ql;
            }
          } else {
            qh = ws.q[A.at(i, hj, hk)];
            const double th = theta(c.phi->a[hc + std::size_t(i)], c.phi->a[lc + std::size_t(li)]);
            ql = (th - 1.0) / th * qh;
          }
          u[i] = float(u[i] - (qh - ql));
          if (ok) ok[i] = 1;
        }
      }
    });
  }
}

}  // namespace

PressureStats projectPressure(const GridSpec& grid, const FaceWeights& fw, const SolidField& solid,
                              const Array3f* liquid_phi, bool open_top, const PressureParams& params, Array3f* u,
                              Array3f* v, Array3f* w, Array3<unsigned char>* valid_u, Array3<unsigned char>* valid_v,
                              Array3<unsigned char>* valid_w, Array3f* pressure, const Array3f* target,
                              PressureWorkspace* workspace) {
  (void)open_top;  // carried by the top-face weights
  const auto t0 = Clock::now();
  PressureWorkspace local;
  PressureWorkspace::Impl& ws = (workspace ? *workspace : local).impl();
  PressureStats st;
  Ctx c(grid, fw, solid, liquid_phi, u, v, w);
  const int nx = c.nx, ny = c.ny, nz = c.nz;
  if (ws.A.nx != nx || ws.A.ny != ny || ws.A.nz != nz || ws.A.size() == 0) {
    ws.A.resize(grid.n);
    ws.b.assign(ws.A.size(), 0.0);
    ws.dirichlet.assign(ws.A.size(), 0);
  }
  st.unknowns = labelCells(c, &ws.label);
  st.max_divergence_before = assembleStencil(c, target, &ws);
  ws.A.findRows();
  fixNullSpaces(&ws);
  st.assemble_ms = msSince(t0);
  if (st.unknowns > 0) solveSystem(grid, fw, params, &ws, &st);
  else ws.q.assign(ws.A.size(), 0.0);

  Array3<unsigned char>* valid[3] = {valid_u, valid_v, valid_w};
  updateVelocities(c, ws, valid);
  if (pressure) {
    pressure->resize(nx, ny, nz, 0.f);
    parallelFor(nz, [&](std::ptrdiff_t k) {
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) (*pressure)(i, j, int(k)) = float(ws.q[ws.A.at(i, j, int(k))]);
    });
  }
  if (params.divergence_after) st.max_divergence_after = parallelMax(nz, 0.0, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    double m = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (ws.label[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)] == kMgFluid)
          m = std::max(m, std::abs(c.divergence(i, j, k) - (target ? double((*target)(i, j, k)) : 0.0)));
    return m;
  });
  st.solve_ms = msSince(t0);
  return st;
}

}  // namespace fluid
}  // namespace fiv
