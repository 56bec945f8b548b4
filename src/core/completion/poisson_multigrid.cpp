// Multigrid-preconditioned CG for the screened Poisson system of the surface completion; see
// poisson_multigrid.h.
#include "poisson_multigrid.h"

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace fiv {
namespace completion {
namespace internal {

namespace {
constexpr double kJacobiWeight = 0.9;  // damped Jacobi of the smoother
constexpr int kSweeps = 1;             // before and after the coarse correction
constexpr int kMinCoarseDim = 5;       // a grid this small in any axis is not coarsened further
constexpr std::size_t kMinCoarseNodes = 512;
constexpr int kMaxDenseCoarse = 1500;  // interior nodes of the coarsest grid factorised densely
}  // namespace

struct ScreenedPoissonSolver::Level {
  int nx = 0, ny = 0, nz = 0;
  std::size_t n = 0, sy = 0, sz = 0;
  double lap = 1.0;  // Laplacian coefficient: 2 per coarsening
  std::vector<std::array<int, 8>> idx;  // screening samples' nodes ...
  std::vector<std::array<float, 8>> w;  // ... and weights (0 on border nodes, which hold x = 0)
  std::vector<double> sw;
  // The V-cycle in float (the preconditioner needs no more; half the memory traffic of the
  // grid sweeps), CG itself in double.
  std::vector<float> inv_diag;
  std::vector<float> x, b, r;  // V-cycle: correction, right-hand side, residual
  bool coarsest = false;
  std::vector<int> unknown;  // coarsest: interior node -> unknown of the factorisation, -1 = border
  bool dense = true;
  Eigen::LLT<Eigen::MatrixXd> dense_factor;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> sparse_factor;
  Eigen::VectorXd fb, fx;

  bool border(int i, int j, int k) const { return i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1; }
};

namespace {

using Level = ScreenedPoissonSolver::Level;

// f(k0, k1) over the interior z-slabs [1, nz - 1), on `threads` ranges of OpenCV's pool.
template <class F>
void forSlabs(const Level& L, int threads, F f) {
  if (threads <= 1 || L.n < 32768) {
    f(1, L.nz - 1);
    return;
  }
  cv::parallel_for_(cv::Range(1, L.nz - 1), [&](const cv::Range& r) { f(r.start, r.end); }, threads);
}

// y's border entries set to 0 (y is reused between grids of different shapes).
template <class T>
void zeroBorder(const Level& L, std::vector<T>* y_out) {
  std::vector<T>& y = *y_out;
  std::fill(y.begin(), y.begin() + L.sz, 0.0);
  std::fill(y.end() - L.sz, y.end(), 0.0);
  for (int k = 1; k < L.nz - 1; ++k) {
    T* slab = y.data() + k * L.sz;
    std::fill(slab, slab + L.sy, 0.0);
    std::fill(slab + L.sz - L.sy, slab + L.sz, 0.0);
    for (int j = 1; j < L.ny - 1; ++j) slab[j * L.sy] = slab[j * L.sy + L.nx - 1] = 0.0;
  }
}

// y = A x (y's border is 0).
template <class T>
void apply(const Level& L, const std::vector<T>& x, std::vector<T>* y_out, int threads) {
  std::vector<T>& y = *y_out;
  if (y.size() != L.n) y.assign(L.n, T(0));
  zeroBorder(L, &y);
  forSlabs(L, threads, [&](int k0, int k1) {
    for (int k = k0; k < k1; ++k)
      for (int j = 1; j < L.ny - 1; ++j) {
        const std::size_t row = k * L.sz + j * L.sy;
        const T* xc = x.data() + row;
        T* yr = y.data() + row;
        const T lap = static_cast<T>(L.lap);
        for (int i = 1; i < L.nx - 1; ++i)
          yr[i] = lap * (T(6) * xc[i] - xc[i - 1] - xc[i + 1] - xc[i - L.sy] - xc[i + L.sy] - xc[i - L.sz] - xc[i + L.sz]);
      }
  });
  for (std::size_t s = 0; s < L.sw.size(); ++s) {
    const auto& id = L.idx[s];
    const auto& ws = L.w[s];
    T v = 0;
    for (int c = 0; c < 8; ++c) v += ws[c] * x[id[c]];
    v *= static_cast<T>(L.sw[s]);
    for (int c = 0; c < 8; ++c) y[id[c]] += ws[c] * v;
  }
}

// Trilinear stencil of p on the grid (origin, h, dims), weight 0 on border nodes (they hold x =
// 0); false when p's cell is not inside the grid.
bool stencil(const Eigen::Vector3f& origin, float h, int nx, int ny, int nz, const Eigen::Vector3f& p,
             std::array<int, 8>* idx, std::array<float, 8>* w) {
  const Eigen::Vector3f g = (p - origin) / h;
  const int x = static_cast<int>(std::floor(g.x())), y = static_cast<int>(std::floor(g.y())),
            z = static_cast<int>(std::floor(g.z()));
  if (x < 0 || y < 0 || z < 0 || x + 1 >= nx || y + 1 >= ny || z + 1 >= nz) return false;
  const float fx = g.x() - x, fy = g.y() - y, fz = g.z() - z;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const int i = x + dx, j = y + dy, k = z + dz;
    (*idx)[c] = i + nx * (j + ny * k);
    const bool border = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
    (*w)[c] = border ? 0.f : (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
  }
  return true;
}

}  // namespace

ScreenedPoissonSolver::ScreenedPoissonSolver() = default;
ScreenedPoissonSolver::~ScreenedPoissonSolver() = default;

int ScreenedPoissonSolver::levels() const { return static_cast<int>(levels_.size()); }

void ScreenedPoissonSolver::setup(const PoissonGrid& grid, const std::vector<Eigen::Vector3f>& points,
                                  const std::vector<double>& sw, int threads) {
  threads_ = std::max(1, threads);
  // Levels are kept between calls (this object is reused by the caller): a fresh 231k-node
  // hierarchy paid its page faults on every solve.
  Eigen::Vector3i dims = grid.dims;
  double lap = 1.0;
  float h = grid.h;
  for (std::size_t l = 0;; ++l) {
    if (levels_.size() <= l) levels_.emplace_back(new Level);
    Level* L = levels_[l].get();
    L->nx = dims.x();
    L->ny = dims.y();
    L->nz = dims.z();
    L->sy = L->nx;
    L->sz = static_cast<std::size_t>(L->nx) * L->ny;
    L->n = L->sz * L->nz;
    L->lap = lap;
    L->coarsest = false;
    L->idx.clear();
    L->w.clear();
    L->sw.clear();
    for (std::size_t s = 0; s < points.size(); ++s) {
      if (sw[s] == 0.0) continue;
      std::array<int, 8> id;
      std::array<float, 8> ws;
      if (!stencil(grid.origin, h, L->nx, L->ny, L->nz, points[s], &id, &ws)) continue;
      L->idx.push_back(id);
      L->w.push_back(ws);
      L->sw.push_back(sw[s]);
    }
    std::vector<double>& diag = diag_;
    diag.assign(L->n, 6.0 * lap);
    for (std::size_t s = 0; s < L->sw.size(); ++s)
      for (int c = 0; c < 8; ++c) diag[L->idx[s][c]] += L->sw[s] * L->w[s][c] * L->w[s][c];
    L->inv_diag.resize(L->n);
    for (std::size_t p = 0; p < L->n; ++p) L->inv_diag[p] = static_cast<float>(1.0 / diag[p]);
    L->x.assign(L->n, 0.f);
    L->b.assign(L->n, 0.f);
    L->r.assign(L->n, 0.f);
    const bool last = dims.minCoeff() < kMinCoarseDim || L->n <= kMinCoarseNodes || levels_.size() >= 10;
    if (last) {
      // The coarsest grid's interior system, factorised.
      L->coarsest = true;
      L->unknown.assign(L->n, -1);
      int m = 0;
      for (int k = 0; k < L->nz; ++k)
        for (int j = 0; j < L->ny; ++j)
          for (int i = 0; i < L->nx; ++i)
            if (!L->border(i, j, k)) L->unknown[i + L->sy * j + L->sz * k] = m++;
      // Dense when small (the usual case: a few hundred interior nodes), else sparse (a thin grid
      // whose smallest dimension stopped the coarsening early).
      L->dense = m <= kMaxDenseCoarse;
      Eigen::MatrixXd D;
      std::vector<Eigen::Triplet<double>> t;
      if (L->dense) D = Eigen::MatrixXd::Zero(m, m);
      else t.reserve(7 * static_cast<std::size_t>(m) + 64 * L->sw.size());
      const auto add = [&](int u, int v, double a) {
        if (L->dense) D(u, v) += a;
        else t.emplace_back(u, v, a);
      };
      const int offsets[6] = {1, -1, static_cast<int>(L->sy), -static_cast<int>(L->sy), static_cast<int>(L->sz),
                              -static_cast<int>(L->sz)};
      for (std::size_t p = 0; p < L->n; ++p) {
        const int u = L->unknown[p];
        if (u < 0) continue;
        add(u, u, 6.0 * lap);
        for (int o : offsets) {
          const int v = L->unknown[p + o];
          if (v >= 0) add(u, v, -lap);
        }
      }
      for (std::size_t s = 0; s < L->sw.size(); ++s)
        for (int a = 0; a < 8; ++a) {
          const int u = L->unknown[L->idx[s][a]];
          if (u < 0) continue;
          for (int c = 0; c < 8; ++c) {
            const int v = L->unknown[L->idx[s][c]];
            if (v >= 0) add(u, v, L->sw[s] * double(L->w[s][a]) * double(L->w[s][c]));
          }
        }
      if (L->dense) {
        L->dense_factor.compute(D);
      } else {
        Eigen::SparseMatrix<double> A(m, m);
        A.setFromTriplets(t.begin(), t.end());
        L->sparse_factor.compute(A);
      }
      L->fb.resize(m);
      L->fx.resize(m);
    }
    if (last) {
      levels_.resize(l + 1);
      break;
    }
    dims = (dims.array() / 2 + 1).matrix();
    lap *= 2.0;
    h *= 2.f;
  }
}

void ScreenedPoissonSolver::vcycle(int l) {
  Level& L = *levels_[l];
  if (L.coarsest) {
    for (std::size_t p = 0; p < L.n; ++p)
      if (L.unknown[p] >= 0) L.fb[L.unknown[p]] = L.b[p];
    if (L.dense) L.fx = L.dense_factor.solve(L.fb);
    else L.fx = L.sparse_factor.solve(L.fb);
    for (std::size_t p = 0; p < L.n; ++p) L.x[p] = L.unknown[p] >= 0 ? static_cast<float>(L.fx[L.unknown[p]]) : 0.f;
    return;
  }
  const float omega = static_cast<float>(kJacobiWeight);
  const auto smooth = [&](bool from_zero) {
    if (from_zero) {
      for (std::size_t p = 0; p < L.n; ++p) L.x[p] = omega * L.b[p] * L.inv_diag[p];
    } else {
      apply(L, L.x, &L.r, threads_);
      forSlabs(L, threads_, [&](int k0, int k1) {
        for (std::size_t p = k0 * L.sz; p < k1 * L.sz; ++p) L.x[p] += omega * (L.b[p] - L.r[p]) * L.inv_diag[p];
      });
    }
    // Border entries: b = 0 and r = 0 there, so x stays 0.
  };
  smooth(true);
  for (int s = 1; s < kSweeps; ++s) smooth(false);
  apply(L, L.x, &L.r, threads_);
  for (std::size_t p = 0; p < L.n; ++p) L.r[p] = L.b[p] - L.r[p];
  // Restriction P^T: each coarse interior node gathers the fine nodes within one step of its
  // position (weight 1/2 per axis off it).
  Level& C = *levels_[l + 1];
  std::fill(C.b.begin(), C.b.end(), 0.f);
  forSlabs(C, threads_, [&](int k0, int k1) {
    for (int K = k0; K < k1; ++K)
      for (int J = 1; J < C.ny - 1; ++J)
        for (int I = 1; I < C.nx - 1; ++I) {
          float acc = 0.f;
          for (int dk = -1; dk <= 1; ++dk) {
            const int k = 2 * K + dk;
            if (k >= L.nz) continue;
            const float wk = dk ? 0.5f : 1.f;
            for (int dj = -1; dj <= 1; ++dj) {
              const int j = 2 * J + dj;
              if (j >= L.ny) continue;
              const float wjk = wk * (dj ? 0.5f : 1.f);
              const float* rr = L.r.data() + k * L.sz + j * L.sy;
              for (int di = -1; di <= 1; ++di) {
                const int i = 2 * I + di;
                if (i >= L.nx) continue;
                acc += wjk * (di ? 0.5f : 1.f) * rr[i];
              }
            }
          }
          C.b[I + C.sy * J + C.sz * K] = acc;
        }
  });
  vcycle(l + 1);
  // Prolongation P: trilinear interpolation of the coarse correction at every fine interior node.
  forSlabs(L, threads_, [&](int k0, int k1) {
    for (int k = k0; k < k1; ++k) {
      const int K0 = k >> 1, K1 = (k + 1) >> 1;
      for (int j = 1; j < L.ny - 1; ++j) {
        const int J0 = j >> 1, J1 = (j + 1) >> 1;
        const float* c00 = C.x.data() + K0 * C.sz + J0 * C.sy;
        const float* c01 = C.x.data() + K0 * C.sz + J1 * C.sy;
        const float* c10 = C.x.data() + K1 * C.sz + J0 * C.sy;
        const float* c11 = C.x.data() + K1 * C.sz + J1 * C.sy;
        float* xr = L.x.data() + k * L.sz + j * L.sy;
        for (int i = 1; i < L.nx - 1; ++i) {
          const int I0 = i >> 1, I1 = (i + 1) >> 1;
          xr[i] += 0.125f * (c00[I0] + c00[I1] + c01[I0] + c01[I1] + c10[I0] + c10[I1] + c11[I0] + c11[I1]);
        }
      }
    }
  });
  for (int s = 0; s < kSweeps; ++s) smooth(false);
}

int ScreenedPoissonSolver::solve(const std::vector<double>& b, std::vector<double>* x_io, double tolerance,
                                 int max_iterations, double* relative) {
  std::vector<double>& x = *x_io;
  Level& F = *levels_[0];
  const std::size_t n = F.n;
  std::vector<double>& r = r_;
  std::vector<double>& p = p_;
  std::vector<double>& Ap = ap_;
  r.resize(n);
  p.resize(n);
  apply(F, x, &Ap, threads_);
  double bnorm = 0.0, rr = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = b[i] - Ap[i];
    bnorm += b[i] * b[i];
    rr += r[i] * r[i];
  }
  bnorm = std::sqrt(bnorm);
  if (bnorm == 0.0) {
    *relative = 0.0;
    return 0;
  }
  const auto precondition = [&]() {  // F.x = M^-1 r
    for (std::size_t i = 0; i < n; ++i) F.b[i] = static_cast<float>(r[i]);
    vcycle(0);
  };
  precondition();
  for (std::size_t i = 0; i < n; ++i) p[i] = F.x[i];
  double rz = 0.0;
  for (std::size_t i = 0; i < n; ++i) rz += r[i] * F.x[i];
  int it = 0;
  for (; it < max_iterations && std::sqrt(rr) > tolerance * bnorm; ++it) {
    apply(F, p, &Ap, threads_);
    double pAp = 0.0;
    for (std::size_t i = 0; i < n; ++i) pAp += p[i] * Ap[i];
    if (!(pAp > 0.0)) break;
    const double alpha = rz / pAp;
    rr = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      x[i] += alpha * p[i];
      r[i] -= alpha * Ap[i];
      rr += r[i] * r[i];
    }
    precondition();
    double rz_new = 0.0;
    for (std::size_t i = 0; i < n; ++i) rz_new += r[i] * F.x[i];
    const double beta = rz_new / rz;
    rz = rz_new;
    for (std::size_t i = 0; i < n; ++i) p[i] = F.x[i] + beta * p[i];
  }
  *relative = std::sqrt(rr) / bnorm;
  return it;
}

}  // namespace internal
}  // namespace completion
}  // namespace fiv
