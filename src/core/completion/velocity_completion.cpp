#include "fluid_in_video/completion/velocity_completion.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#if defined(__x86_64__) || defined(__i386__)
#define FIV_COMPLETION_AVX2 1
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <sstream>

namespace fiv {
namespace completion {

namespace {

using RowMat = Eigen::SparseMatrix<double, Eigen::RowMajor>;
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// C = A * B for row-major matrices, Gustavson's row-by-row product with a dense accumulator.
// Ours because Eigen 3.4's sparse*sparse product (conservative_sparse_sparse_product plus two
// storage-order conversions to sort the result) made the multigrid setup grow super-linearly
// (docs/completion.md "Figures behind the code's choices").
RowMat multiply(const RowMat& A, const RowMat& B) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  std::vector<int> mark(m, -1);
  RowMat C(n, m);
  // Symbolic pass: exact row counts, so that the numeric pass writes in place.
  std::vector<Eigen::Index> counts(n, 0);
  Eigen::Index total = 0;
  for (int i = 0; i < n; ++i) {
    int c = 0;
    for (RowMat::InnerIterator a(A, i); a; ++a)
      for (RowMat::InnerIterator b(B, a.col()); b; ++b)
        if (mark[b.col()] != i) { mark[b.col()] = i; ++c; }
    counts[i] = c;
    total += c;
  }
  C.resizeNonZeros(total);
  int* outer = C.outerIndexPtr();
  int* inner = C.innerIndexPtr();
  double* val = C.valuePtr();
  outer[0] = 0;
  for (int i = 0; i < n; ++i) outer[i + 1] = outer[i] + static_cast<int>(counts[i]);
  std::vector<double> acc(m, 0.0);
  std::fill(mark.begin(), mark.end(), -1);
  for (int i = 0; i < n; ++i) {
    int* cols = inner + outer[i];
    int c = 0;
    for (RowMat::InnerIterator a(A, i); a; ++a) {
      const double av = a.value();
      for (RowMat::InnerIterator b(B, a.col()); b; ++b) {
        const int j = static_cast<int>(b.col());
        if (mark[j] != i) { mark[j] = i; cols[c++] = j; acc[j] = av * b.value(); }
        else acc[j] += av * b.value();
      }
    }
    std::sort(cols, cols + c);
    for (int k = 0; k < c; ++k) val[outer[i] + k] = acc[cols[k]];
  }
  return C;
}

// Smoothed-aggregation algebraic multigrid (Vanek, Mandel & Brezina 1996) for the 3x3-block
// rigidity system, written here because Debian ships no AMG library (no AMGCL, no hypre/ML in
// a form we link) and Jacobi/IC-preconditioned CG needed iterations growing like sqrt(n)
// (docs/completion.md has the table with this preconditioner). Near-null space: the six rigid motions (three translations, three
// rotations), which cost nothing under the rigidity term and almost nothing under the weak
// Laplacian; per aggregate they are orthonormalised (modified Gram-Schmidt, dependent columns
// dropped, so one-vertex aggregates keep 3 coarse unknowns) into the tentative prolongator,
// which one damped-Jacobi step smooths. Coarse operators are Galerkin (P^T A P); the coarsest
// level is factorised (SimplicialLDLT). One V-cycle with forward Gauss-Seidel before and
// backward Gauss-Seidel after the coarse correction is a symmetric positive definite
// preconditioner, so CG stays valid.
class SmoothedAggregationAmg {
 public:
  struct Options {
    bool rotations = true;  // rigid rotations in the near-null space (else translations only)
    int coarse_size = 600;
    int max_levels = 12;
    double strength = 0.08;
    int sweeps = 1;
    int aggressive_levels = 1;  // levels (from the finest) coarsened by double aggregation
    int smoothed_levels = 12;  // levels (from the finest) whose prolongator is smoothed; coarser: tentative only
  };

  // A: symmetric positive definite; node_offset: first unknown of each node (size nodes + 1);
  // B: near-null space, one row per unknown.
  bool setup(const RowMat& A, std::vector<int> node_offset, Eigen::MatrixXd B, const Options& opt) {
    opt_ = opt;
    levels_.clear();
    levels_.emplace_back();
    levels_.back().A = A;
    for (;;) {
      Level& L = levels_.back();
      L.invd.resize(L.A.rows());
      for (int i = 0; i < L.A.rows(); ++i) {
        const double d = L.A.coeff(i, i);
        L.invd[i] = d > 0 ? 1.0 / d : 0.0;
      }
      const int n = static_cast<int>(L.A.rows());
      if (n <= opt_.coarse_size || static_cast<int>(levels_.size()) >= opt_.max_levels) break;
      std::vector<int> agg;
      const int naggs = aggregate(L.A, node_offset, static_cast<int>(levels_.size()) <= opt_.aggressive_levels, &agg);
      std::vector<int> coarse_offset;
      Eigen::MatrixXd Bc;
      RowMat Ptent = tentative(node_offset, agg, naggs, B, &coarse_offset, &Bc);
      if (Ptent.cols() == 0 || Ptent.cols() > 0.85 * n) break;  // no useful coarsening
      RowMat P;
      if (static_cast<int>(levels_.size()) <= opt_.smoothed_levels) {
        // P = (I - omega D^-1 A) Ptent, omega = 4 / (3 rho(D^-1 A)).
        const double omega = 4.0 / (3.0 * spectralRadius(L.A, L.invd));
        RowMat AP = multiply(L.A, Ptent);
        for (int i = 0; i < AP.outerSize(); ++i)
          for (RowMat::InnerIterator it(AP, i); it; ++it) it.valueRef() *= omega * L.invd[i];
        P = Ptent - AP;
      } else {
        P = std::move(Ptent);
      }
      RowMat R = P.transpose();
      RowMat AP2 = multiply(L.A, P);
      RowMat Ac = multiply(R, AP2);
      L.P = std::move(P);
      L.R = std::move(R);
      node_offset = std::move(coarse_offset);
      B = std::move(Bc);
      levels_.emplace_back();
      levels_.back().A = std::move(Ac);
    }
    coarse_.compute(Eigen::SparseMatrix<double>(levels_.back().A));
    return coarse_.info() == Eigen::Success;
  }

  int levels() const { return static_cast<int>(levels_.size()); }
  double operatorComplexity() const {
    double s = 0;
    for (const Level& L : levels_) s += static_cast<double>(L.A.nonZeros());
    return levels_.empty() ? 0.0 : s / static_cast<double>(levels_.front().A.nonZeros());
  }

  Eigen::VectorXd apply(const Eigen::VectorXd& b) const {
    Eigen::VectorXd x;
    vcycle(0, b, &x);
    return x;
  }

 private:
  struct Level {
    RowMat A, P, R;  // P: this level <- next coarser; R = P^T
    Eigen::VectorXd invd;
  };

  void vcycle(int l, const Eigen::VectorXd& b, Eigen::VectorXd* x) const {
    const Level& L = levels_[l];
    if (l + 1 == static_cast<int>(levels_.size())) { *x = coarse_.solve(b); return; }
    x->setZero(b.size());
    for (int s = 0; s < opt_.sweeps; ++s) gaussSeidel(L, b, x, true);
    const Eigen::VectorXd r = b - L.A * (*x);
    const Eigen::VectorXd bc = L.R * r;
    Eigen::VectorXd xc;
    vcycle(l + 1, bc, &xc);
    *x += L.P * xc;
    for (int s = 0; s < opt_.sweeps; ++s) gaussSeidel(L, b, x, false);
  }

  static void gaussSeidel(const Level& L, const Eigen::VectorXd& b, Eigen::VectorXd* x, bool forward) {
    const int n = static_cast<int>(L.A.rows());
    Eigen::VectorXd& v = *x;
    for (int k = 0; k < n; ++k) {
      const int i = forward ? k : n - 1 - k;
      double s = b[i];
      for (RowMat::InnerIterator it(L.A, i); it; ++it) s -= it.value() * v[it.col()];
      v[i] += s * L.invd[i];
    }
  }

  // Largest eigenvalue of D^-1 A by 12 power iterations (an upper estimate is what matters:
  // the result is scaled by 1.05).
  static double spectralRadius(const RowMat& A, const Eigen::VectorXd& invd) {
    Eigen::VectorXd v(A.rows());
    for (int i = 0; i < v.size(); ++i) v[i] = 1.0 + 0.37 * std::sin(1.7 * i);  // deterministic start
    double rho = 1.0;
    for (int it = 0; it < 12; ++it) {
      const double nv = v.norm();
      if (!(nv > 0)) break;
      v /= nv;
      Eigen::VectorXd w = invd.cwiseProduct(A * v);
      rho = w.norm();
      v = w;
    }
    return std::max(1.05 * rho, 1e-12);
  }

  // Standard three-pass aggregation on the node graph of strong connections:
  // |A_ij|_F >= theta sqrt(|A_ii|_F |A_jj|_F) between node blocks.
  int aggregate(const RowMat& A, const std::vector<int>& node_offset, bool aggressive, std::vector<int>* agg_out) const {
    const int nn = static_cast<int>(node_offset.size()) - 1;
    std::vector<int> dof2node(A.rows());
    for (int a = 0; a < nn; ++a)
      for (int d = node_offset[a]; d < node_offset[a + 1]; ++d) dof2node[d] = a;
    std::vector<double> acc(nn, 0.0), self(nn, 0.0);
    std::vector<int> touched;
    std::vector<int> nb_start(nn + 1, 0), nb;
    std::vector<double> nb_w;
    for (int a = 0; a < nn; ++a) {
      touched.clear();
      for (int d = node_offset[a]; d < node_offset[a + 1]; ++d)
        for (RowMat::InnerIterator it(A, d); it; ++it) {
          const int b = dof2node[it.col()];
          if (acc[b] == 0.0) touched.push_back(b);
          acc[b] += it.value() * it.value() + 1e-300;
        }
      for (int b : touched) {
        if (b == a) self[a] = std::sqrt(acc[b]);
        else { nb.push_back(b); nb_w.push_back(std::sqrt(acc[b])); }
        acc[b] = 0.0;
      }
      nb_start[a + 1] = static_cast<int>(nb.size());
    }
    // Keep the strong ones.
    std::vector<int> s_start(nn + 1, 0), s_nb;
    std::vector<double> s_w;
    for (int a = 0; a < nn; ++a) {
      for (int k = nb_start[a]; k < nb_start[a + 1]; ++k) {
        const int b = nb[k];
        if (nb_w[k] >= opt_.strength * std::sqrt(self[a] * self[b])) { s_nb.push_back(b); s_w.push_back(nb_w[k]); }
      }
      s_start[a + 1] = static_cast<int>(s_nb.size());
    }
    const int naggs = aggregateGraph(nn, s_start, s_nb, s_w, agg_out);
    if (!aggressive) return naggs;
    // Aggressive coarsening: aggregate the graph of the aggregates once more (weights: summed
    // strong connections) and compose, about 4x fewer coarse unknowns.
    std::vector<std::pair<std::int64_t, double>> pairs;
    for (int a = 0; a < nn; ++a)
      for (int k = s_start[a]; k < s_start[a + 1]; ++k) {
        const int ga = (*agg_out)[a], gb = (*agg_out)[s_nb[k]];
        if (ga != gb) pairs.emplace_back(static_cast<std::int64_t>(ga) * naggs + gb, s_w[k]);
      }
    std::sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    std::vector<int> g_start(naggs + 1, 0), g_nb;
    std::vector<double> g_w;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const int ga = static_cast<int>(pairs[i].first / naggs), gb = static_cast<int>(pairs[i].first % naggs);
      if (i > 0 && pairs[i].first == pairs[i - 1].first) { g_w.back() += pairs[i].second; continue; }
      g_nb.push_back(gb);
      g_w.push_back(pairs[i].second);
      g_start[ga + 1] = static_cast<int>(g_nb.size());
    }
    for (int g = 0; g < naggs; ++g) g_start[g + 1] = std::max(g_start[g + 1], g_start[g]);
    std::vector<int> agg2;
    const int n2 = aggregateGraph(naggs, g_start, g_nb, g_w, &agg2);
    for (int& g : *agg_out) g = agg2[g];
    return n2;
  }

  // Standard three-pass aggregation of a weighted graph (CSR: start, nb, w).
  static int aggregateGraph(int nn, const std::vector<int>& s_start, const std::vector<int>& s_nb, const std::vector<double>& s_w,
                            std::vector<int>* agg_out) {
    std::vector<int>& agg = *agg_out;
    agg.assign(nn, -1);
    int naggs = 0;
    for (int a = 0; a < nn; ++a) {  // 1: a node and its strong neighbours, all still free
      if (agg[a] >= 0 || s_start[a + 1] == s_start[a]) continue;
      bool free = true;
      for (int k = s_start[a]; k < s_start[a + 1] && free; ++k) free = agg[s_nb[k]] < 0;
      if (!free) continue;
      agg[a] = naggs;
      for (int k = s_start[a]; k < s_start[a + 1]; ++k) agg[s_nb[k]] = naggs;
      ++naggs;
    }
    const std::vector<int> agg1 = agg;
    for (int a = 0; a < nn; ++a) {  // 2: join the most strongly connected aggregate of pass 1
      if (agg[a] >= 0) continue;
      double best = -1;
      for (int k = s_start[a]; k < s_start[a + 1]; ++k)
        if (agg1[s_nb[k]] >= 0 && s_w[k] > best) { best = s_w[k]; agg[a] = agg1[s_nb[k]]; }
    }
    for (int a = 0; a < nn; ++a) {  // 3: what is left forms its own aggregates
      if (agg[a] >= 0) continue;
      agg[a] = naggs;
      for (int k = s_start[a]; k < s_start[a + 1]; ++k) if (agg[s_nb[k]] < 0) agg[s_nb[k]] = naggs;
      ++naggs;
    }
    return naggs;
  }

  static RowMat tentative(const std::vector<int>& node_offset, const std::vector<int>& agg, int naggs, const Eigen::MatrixXd& B,
                          std::vector<int>* coarse_offset, Eigen::MatrixXd* Bc) {
    const int nn = static_cast<int>(node_offset.size()) - 1;
    const int k = static_cast<int>(B.cols());
    std::vector<int> start(naggs + 1, 0), order(nn);
    for (int a = 0; a < nn; ++a) ++start[agg[a] + 1];
    for (int g = 0; g < naggs; ++g) start[g + 1] += start[g];
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int a = 0; a < nn; ++a) order[fill[agg[a]]++] = a;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(B.rows()) * k);
    coarse_offset->assign(1, 0);
    std::vector<Eigen::VectorXd> bc_rows;
    std::vector<int> rows;
    for (int g = 0; g < naggs; ++g) {
      rows.clear();
      for (int t = start[g]; t < start[g + 1]; ++t)
        for (int d = node_offset[order[t]]; d < node_offset[order[t] + 1]; ++d) rows.push_back(d);
      const int nr = static_cast<int>(rows.size());
      Eigen::MatrixXd Q(nr, k);
      Eigen::MatrixXd Rm = Eigen::MatrixXd::Zero(k, k);
      int kept = 0;
      for (int c = 0; c < k; ++c) {
        Eigen::VectorXd v(nr);
        for (int r = 0; r < nr; ++r) v[r] = B(rows[r], c);
        const double n0 = v.norm();
        for (int pass = 0; pass < 2; ++pass)
          for (int j = 0; j < kept; ++j) {
            const double h = Q.col(j).dot(v);
            Rm(j, c) += h;
            v -= h * Q.col(j);
          }
        const double nv = v.norm();
        if (kept < nr && nv > 1e-8 * n0 && nv > 0) {
          Q.col(kept) = v / nv;
          Rm(kept, c) = nv;
          ++kept;
        }
      }
      const int c0 = coarse_offset->back();
      for (int j = 0; j < kept; ++j) {
        for (int r = 0; r < nr; ++r) if (Q(r, j) != 0.0) trip.emplace_back(rows[r], c0 + j, Q(r, j));
        bc_rows.push_back(Rm.row(j).transpose());
      }
      coarse_offset->push_back(c0 + kept);
    }
    const int nc = coarse_offset->back();
    RowMat P(B.rows(), nc);
    P.setFromTriplets(trip.begin(), trip.end());
    Bc->resize(nc, k);
    for (int j = 0; j < nc; ++j) Bc->row(j) = bc_rows[j].transpose();
    return P;
  }

  Options opt_;
  std::vector<Level> levels_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> coarse_;
};

// Eigen ConjugateGradient preconditioner that applies one V-cycle of an attached hierarchy
// (built before the solve, outside Eigen's compute()).
class AmgPreconditioner {
 public:
  using Scalar = double;
  using StorageIndex = int;
  AmgPreconditioner() = default;
  template <typename M> explicit AmgPreconditioner(const M&) {}
  template <typename M> AmgPreconditioner& analyzePattern(const M&) { return *this; }
  template <typename M> AmgPreconditioner& factorize(const M&) { return *this; }
  template <typename M> AmgPreconditioner& compute(const M&) { return *this; }
  void attach(const SmoothedAggregationAmg* amg) { amg_ = amg; }
  template <typename Rhs> Eigen::VectorXd solve(const Eigen::MatrixBase<Rhs>& b) const { return amg_->apply(b); }
  Eigen::ComputationInfo info() const { return amg_ ? Eigen::Success : Eigen::InvalidInput; }

 private:
  const SmoothedAggregationAmg* amg_ = nullptr;
};

// The system as 3x3 blocks in compressed block rows (one column index per block instead of
// nine). Every block is symmetric (lambda I + d d^T and sums of them): xx xy xz yy yz zz, stored
// as the coefficients of the three rows' sums lane by lane (rows 0 and 1: (b0 x0 + b1 x1) + b2 x2,
// row 2: (b4 x1 + b5 x2) + b2 x0, the order of Eigen's acc.noalias() += B * x on 3-vectors, so
// the products are the same to the bit): [xx xy yz xz | xy yy zz 0].
struct alignas(64) Block {
  double c[8];
};

struct BlockRows {
  std::vector<int> start;                // m + 1
  std::vector<int> col;                  // block column per block
  std::vector<Block> block;

  static Block pack(const Eigen::Matrix3d& b) {
    return {{b(0, 0), b(0, 1), b(1, 2), b(0, 2), b(0, 1), b(1, 1), b(2, 2), 0.0}};
  }
  // y = A x on one thread: in the pipeline the other stages keep the other core busy, and the
  // pool's wake-ups for the ~1000 short loops of a frame cost more CPU than they saved
  // (docs/completion.md).
  void multiply(const Eigen::VectorXd& x, Eigen::VectorXd* y) const {
    const int m = static_cast<int>(start.size()) - 1;
#ifdef FIV_COMPLETION_AVX2
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return multiplyRowsAvx2(m, x.data(), y->data());
#endif
    multiplyRows(m, x.data(), y->data());
  }
  // y_u = D_u x_u for the blocks D_u of one block diagonal (the same products and sums as a
  // block row of one block).
  static void multiplyDiagonal(const std::vector<Block>& diagonal, const double* xp, double* yp) {
    const int m = static_cast<int>(diagonal.size());
#ifdef FIV_COMPLETION_AVX2
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return multiplyDiagonalAvx2(m, diagonal.data(), xp, yp);
#endif
    for (int u = 0; u < m; ++u) {
      const double* b = diagonal[u].c;
      const double* v = xp + 3 * u;
      yp[3 * u] = (b[0] * v[0] + b[4] * v[1]) + b[3] * v[2];
      yp[3 * u + 1] = (b[1] * v[0] + b[5] * v[1]) + b[2] * v[2];
      yp[3 * u + 2] = (b[2] * v[1] + b[6] * v[2]) + b[3] * v[0];
    }
  }
  void multiplyRows(int m, const double* xp, double* yp) const {
    for (int u = 0; u < m; ++u) {
      double a0 = 0.0, a1 = 0.0, a2 = 0.0;
      for (int k = start[u]; k < start[u + 1]; ++k) {
        const double* b = block[k].c;
        const double* v = xp + 3 * col[k];
        a0 = a0 + ((b[0] * v[0] + b[4] * v[1]) + b[3] * v[2]);
        a1 = a1 + ((b[1] * v[0] + b[5] * v[1]) + b[2] * v[2]);
        a2 = a2 + ((b[2] * v[1] + b[6] * v[2]) + b[3] * v[0]);
      }
      yp[3 * u] = a0, yp[3 * u + 1] = a1, yp[3 * u + 2] = a2;
    }
  }
#ifdef FIV_COMPLETION_AVX2
  // The same multiplies and adds, the three rows of a block in the lanes of one vector (no FMA:
  // the products are rounded as above), two block rows at a time: each row's sum is one chain
  // of dependent adds, and two chains keep the adder busy.
  __attribute__((target("avx2"))) static __m256d blockTimes(const Block& blk, const double* xp) {
    const __m256i three = _mm256_setr_epi64x(-1, -1, -1, 0);
    const __m256d bx = _mm256_load_pd(blk.c), by = _mm256_load_pd(blk.c + 4);
    const __m256d bz = _mm256_permute4x64_pd(bx, _MM_SHUFFLE(3, 3, 2, 3));  // xz yz xz
    const __m256d v = _mm256_maskload_pd(xp, three);
    const __m256d vx = _mm256_permute4x64_pd(v, _MM_SHUFFLE(3, 1, 0, 0));  // x0 x0 x1
    const __m256d vy = _mm256_permute4x64_pd(v, _MM_SHUFFLE(3, 2, 1, 1));  // x1 x1 x2
    const __m256d vz = _mm256_permute4x64_pd(v, _MM_SHUFFLE(3, 0, 2, 2));  // x2 x2 x0
    return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(bx, vx), _mm256_mul_pd(by, vy)), _mm256_mul_pd(bz, vz));
  }
  __attribute__((target("avx2"))) static void storeRow(__m256d acc, double* y) {
    alignas(32) double a[4];
    _mm256_store_pd(a, acc);
    y[0] = a[0], y[1] = a[1], y[2] = a[2];
  }
  __attribute__((target("avx2"))) static void multiplyDiagonalAvx2(int m, const Block* diagonal, const double* xp,
                                                                   double* yp) {
    for (int u = 0; u < m; ++u) storeRow(blockTimes(diagonal[u], xp + 3 * u), yp + 3 * u);
  }
  __attribute__((target("avx2"))) void multiplyRowsAvx2(int m, const double* xp, double* yp) const {
    int u = 0;
    for (; u + 1 < m; u += 2) {
      __m256d acc0 = _mm256_setzero_pd(), acc1 = _mm256_setzero_pd();
      int k0 = start[u], k1 = start[u + 1];
      const int e0 = start[u + 1], e1 = start[u + 2];
      for (; k0 < e0 && k1 < e1; ++k0, ++k1) {
        acc0 = _mm256_add_pd(acc0, blockTimes(block[k0], xp + 3 * col[k0]));
        acc1 = _mm256_add_pd(acc1, blockTimes(block[k1], xp + 3 * col[k1]));
      }
      for (; k0 < e0; ++k0) acc0 = _mm256_add_pd(acc0, blockTimes(block[k0], xp + 3 * col[k0]));
      for (; k1 < e1; ++k1) acc1 = _mm256_add_pd(acc1, blockTimes(block[k1], xp + 3 * col[k1]));
      storeRow(acc0, yp + 3 * u);
      storeRow(acc1, yp + 3 * u + 3);
    }
    for (; u < m; ++u) {
      __m256d acc = _mm256_setzero_pd();
      for (int k = start[u]; k < start[u + 1]; ++k) acc = _mm256_add_pd(acc, blockTimes(block[k], xp + 3 * col[k]));
      storeRow(acc, yp + 3 * u);
    }
  }
#endif
};

// Conjugate gradients preconditioned by the inverses of the diagonal blocks (the rigidity term
// d d^T + lambda I makes each block strongly anisotropic, which a scalar diagonal ignores),
// stopping as Eigen's ConjugateGradient does: |r| <= tolerance |b|. inverse_diagonal: the
// inverses packed as BlockRows' blocks (each inverse of a symmetric block is symmetric).
int blockJacobiCg(const BlockRows& A, const std::vector<Block>& inverse_diagonal, const Eigen::VectorXd& b,
                  Eigen::VectorXd* x_io, double tolerance, int max_iterations, bool* converged) {
  Eigen::VectorXd& x = *x_io;
  const Eigen::Index n = b.size();
  Eigen::VectorXd r(n), z(n), p(n), q(n);
  const auto precondition = [&]() { BlockRows::multiplyDiagonal(inverse_diagonal, r.data(), z.data()); };
  A.multiply(x, &q);
  r = b - q;
  const double threshold = tolerance * tolerance * b.squaredNorm();
  double rr = r.squaredNorm();
  *converged = true;
  if (b.squaredNorm() == 0.0) {
    x.setZero();
    return 0;
  }
  if (rr < threshold) return 0;
  precondition();
  p = z;
  double rz = r.dot(z);
  int it = 0;
  while (it < max_iterations) {
    A.multiply(p, &q);
    const double alpha = rz / p.dot(q);
    x += alpha * p;
    r -= alpha * q;
    ++it;
    rr = r.squaredNorm();
    if (rr < threshold) return it;
    precondition();
    const double rz_new = r.dot(z);
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  *converged = false;
  return it;
}

}  // namespace

std::string VelocityCompletionParams::validate() const {
  std::ostringstream err;
  if (!(laplacian_weight >= 0.0)) err << "laplacian_weight must be >= 0 (got " << laplacian_weight << ")";
  else if (!(tolerance > 0.0 && tolerance < 1.0)) err << "tolerance must be in (0, 1) (got " << tolerance << ")";
  else if (max_iterations < 1) err << "max_iterations must be >= 1 (got " << max_iterations << ")";
  else if (amg_min_unknowns < 0) err << "amg_min_unknowns must be >= 0 (got " << amg_min_unknowns << ")";
  else if (amg_coarse_size < 1) err << "amg_coarse_size must be >= 1 (got " << amg_coarse_size << ")";
  else if (amg_max_levels < 1) err << "amg_max_levels must be >= 1 (got " << amg_max_levels << ")";
  else if (!(amg_strength >= 0.0 && amg_strength < 1.0)) err << "amg_strength must be in [0, 1) (got " << amg_strength << ")";
  else if (amg_aggressive_levels < 0) err << "amg_aggressive_levels must be >= 0 (got " << amg_aggressive_levels << ")";
  else if (amg_smoothed_levels < 0) err << "amg_smoothed_levels must be >= 0 (got " << amg_smoothed_levels << ")";
  else if (amg_smoothing_sweeps < 1) err << "amg_smoothing_sweeps must be >= 1 (got " << amg_smoothing_sweeps << ")";
  return err.str();
}

namespace {

// Degenerate input: the reason, or empty.
std::string inputError(const Mesh& mesh, const std::vector<std::uint8_t>& measured,
                       const std::vector<Eigen::Vector3f>& measured_velocities, const std::vector<Eigen::Vector3f>& fallback,
                       const VelocityCompletionParams& params) {
  const std::size_t n = mesh.positions.size();
  std::ostringstream err;
  const std::string perr = params.validate();
  const std::string merr = mesh.validate();
  if (!perr.empty()) err << "bad parameters: " << perr;
  else if (!merr.empty()) err << "bad mesh: " << merr;
  else if (measured.size() != n) err << "measured mask has " << measured.size() << " entries for " << n << " vertices";
  else if (measured_velocities.size() != n) err << "measured_velocities has " << measured_velocities.size() << " entries for " << n << " vertices";
  else if (!fallback.empty() && fallback.size() != n) err << "fallback has " << fallback.size() << " entries for " << n << " vertices";
  if (!err.str().empty()) return err.str();
  for (std::size_t i = 0; i < n; ++i) {
    if (measured[i] && !measured_velocities[i].allFinite()) { err << "measured velocity of vertex " << i << " is not finite"; break; }
    if (!fallback.empty() && !fallback[i].allFinite()) { err << "fallback velocity of vertex " << i << " is not finite"; break; }
  }
  return err.str();
}

// Per component, the least-squares rigid motion g(r) = w x (r - c) + t of its measured
// vertices: the regulariser smooths the deviation from it, so rigid fields cost nothing.
class RigidFits {
 public:
  RigidFits(const Mesh& mesh, const std::vector<int>& comp, int components, const std::vector<std::uint8_t>& measured,
            const std::vector<Eigen::Vector3f>& measured_velocities)
      : mesh_(mesh), comp_(comp), centroid_(components, Eigen::Vector3d::Zero()),
        motion_(components, Eigen::Matrix<double, 6, 1>::Zero()) {
    std::vector<Eigen::Matrix<double, 6, 6>> normal(components, Eigen::Matrix<double, 6, 6>::Zero());
    std::vector<Eigen::Matrix<double, 6, 1>> normal_rhs(components, Eigen::Matrix<double, 6, 1>::Zero());
    std::vector<int> count(components, 0);
    const std::size_t n = mesh.positions.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!measured[i]) continue;
      centroid_[comp[i]] += mesh.positions[i].cast<double>();
      ++count[comp[i]];
    }
    for (int c = 0; c < components; ++c) if (count[c] > 0) centroid_[c] /= count[c];
    for (std::size_t i = 0; i < n; ++i) {
      if (!measured[i]) continue;
      const int c = comp[i];
      const Eigen::Vector3d r = mesh.positions[i].cast<double>() - centroid_[c];
      Eigen::Matrix<double, 3, 6> J;  // v = -[r]x w + t
      J << 0, r.z(), -r.y(), 1, 0, 0,
          -r.z(), 0, r.x(), 0, 1, 0,
           r.y(), -r.x(), 0, 0, 0, 1;
      normal[c] += J.transpose() * J;
      normal_rhs[c] += J.transpose() * measured_velocities[i].cast<double>();
    }
    for (int c = 0; c < components; ++c) {
      if (count[c] == 0) continue;
      // Tiny damping on the rotation: one or collinear measured vertices leave w undetermined.
      Eigen::Matrix<double, 6, 6> A = normal[c];
      const double scale = std::max(A.topLeftCorner<3, 3>().trace(), 1e-12);
      A.topLeftCorner<3, 3>() += 1e-9 * scale * Eigen::Matrix3d::Identity();
      motion_[c] = A.ldlt().solve(normal_rhs[c]);
    }
  }
  // The fit's velocity at vertex i.
  Eigen::Vector3d operator()(int i) const {
    const int c = comp_[i];
    const Eigen::Vector3d r = mesh_.positions[i].cast<double>() - centroid_[c];
    return motion_[c].head<3>().cross(r) + motion_[c].tail<3>();
  }

 private:
  const Mesh& mesh_;
  const std::vector<int>& comp_;
  std::vector<Eigen::Vector3d> centroid_;
  std::vector<Eigen::Matrix<double, 6, 1>> motion_;
};

// The linear system H x = rhs over the free vertices' velocities (3 unknowns each): 3x3 blocks
// in compressed block rows, and the same as a scalar row-major matrix for the Eigen solvers.
struct VelocitySystem {
  BlockRows blocks;
  std::vector<Eigen::Matrix3d> diag;  // diagonal blocks
  RowMat H;                           // the same system as scalar rows (not built for the block CG)
  Eigen::VectorXd rhs;
};

// Assembled straight into compressed rows (3x3 blocks, block columns sorted): faster than
// Eigen's setFromTriplets on the ~36 triplets per edge it replaced (docs/completion.md). velocities:
// the measured (and fallback) values of the constrained vertices. scalar: also sys->H.
void assembleSystem(const Mesh& mesh, const std::vector<int>& unknown, int m, const std::vector<Eigen::Vector3f>& velocities,
                    const RigidFits& rigid, double lambda, bool scalar, VelocitySystem* sys) {
  const std::vector<std::array<int, 2>> edges = uniqueEdges(mesh);
  Eigen::VectorXd& rhs = sys->rhs;
  rhs = Eigen::VectorXd::Zero(3 * m);
  std::vector<Eigen::Matrix3d>& diag = sys->diag;
  diag.assign(m, Eigen::Matrix3d::Zero());
  std::vector<char> has_edge(m, 0);
  std::vector<int> nb_count(m + 1, 0);
  std::vector<Eigen::Matrix3d> off;  // one block per edge between two unknowns
  std::vector<std::array<int, 2>> off_edge;
  off.reserve(edges.size());
  off_edge.reserve(edges.size());
  for (const auto& e : edges) {
    const int a = e[0], b = e[1];
    const int ua = unknown[a], ub = unknown[b];
    if (ua < 0 && ub < 0) continue;
    Eigen::Vector3d d = (mesh.positions[b] - mesh.positions[a]).cast<double>();
    const double len = d.norm();
    Eigen::Matrix3d blk = lambda * Eigen::Matrix3d::Identity();
    if (len > 0.0) { d /= len; blk += d * d.transpose(); }
    // Regulariser target: lambda * |(v_b - v_a) - (g_b - g_a)|^2.
    const Eigen::Vector3d dg = lambda * (rigid(b) - rigid(a));
    if (ua >= 0) { rhs.segment<3>(3 * ua) -= dg; diag[ua] += blk; has_edge[ua] = 1; }
    if (ub >= 0) { rhs.segment<3>(3 * ub) += dg; diag[ub] += blk; has_edge[ub] = 1; }
    if (ua >= 0 && ub >= 0) {
      off.push_back(-blk);
      off_edge.push_back({ua, ub});
      ++nb_count[ua + 1];
      ++nb_count[ub + 1];
    } else if (ua >= 0) {
      rhs.segment<3>(3 * ua) += blk * velocities[b].cast<double>();
    } else {
      rhs.segment<3>(3 * ub) += blk * velocities[a].cast<double>();
    }
  }
  // A free vertex with only zero-length edges (cannot happen with lambda > 0) keeps a unit
  // diagonal so that the system stays positive definite.
  for (int u = 0; u < m; ++u) if (!has_edge[u]) diag[u] = Eigen::Matrix3d::Identity();
  // Block adjacency (neighbour, block index; -1 = the diagonal), sorted by neighbour per row.
  for (int u = 0; u < m; ++u) nb_count[u + 1] += nb_count[u] + 1;  // + 1: the diagonal block
  std::vector<std::pair<int, int>> adj(nb_count[m]);
  {
    std::vector<int> fill(nb_count.begin(), nb_count.end() - 1);
    for (int u = 0; u < m; ++u) adj[fill[u]++] = {u, -1};
    for (std::size_t k = 0; k < off_edge.size(); ++k) {
      adj[fill[off_edge[k][0]]++] = {off_edge[k][1], static_cast<int>(k)};
      adj[fill[off_edge[k][1]]++] = {off_edge[k][0], static_cast<int>(k)};
    }
  }
  BlockRows& B = sys->blocks;
  B.start = nb_count;
  B.col.resize(adj.size());
  B.block.resize(adj.size());
  for (int u = 0; u < m; ++u) {
    std::sort(adj.begin() + nb_count[u], adj.begin() + nb_count[u + 1]);
    for (int k = nb_count[u]; k < nb_count[u + 1]; ++k) {
      B.col[k] = adj[k].first;
      B.block[k] = BlockRows::pack(adj[k].second < 0 ? diag[u] : off[adj[k].second]);
    }
  }
  if (!scalar) return;
  RowMat& H = sys->H;
  H.resize(3 * m, 3 * m);
  H.resizeNonZeros(static_cast<Eigen::Index>(9) * nb_count[m]);
  int* outer = H.outerIndexPtr();
  int* inner = H.innerIndexPtr();
  double* val = H.valuePtr();
  outer[0] = 0;
  int pos = 0;
  for (int u = 0; u < m; ++u)
    for (int i = 0; i < 3; ++i) {
      for (int k = nb_count[u]; k < nb_count[u + 1]; ++k)
        for (int j = 0; j < 3; ++j) {
          inner[pos] = 3 * B.col[k] + j;
          val[pos] = (adj[k].second < 0 ? diag[u] : off[adj[k].second])(i, j);
          ++pos;
        }
      outer[3 * u + i + 1] = pos;
    }
}

// The AMG hierarchy of H: near-null space = rigid motions about the free vertices' centroid.
bool setupMultigrid(const Mesh& mesh, const std::vector<int>& unknown, int m, const RowMat& H,
                    const VelocityCompletionParams& params, SmoothedAggregationAmg* amg) {
  const std::size_t n = mesh.positions.size();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) if (unknown[i] >= 0) c += mesh.positions[i].cast<double>();
  c /= m;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3 * m, 6);
  std::vector<int> node_offset(m + 1);
  for (int u = 0; u <= m; ++u) node_offset[u] = 3 * u;
  for (std::size_t i = 0; i < n; ++i) {
    const int u = unknown[i];
    if (u < 0) continue;
    const Eigen::Vector3d r = mesh.positions[i].cast<double>() - c;
    B.block<3, 3>(3 * u, 0).setIdentity();
    B.block<3, 3>(3 * u, 3) << 0, r.z(), -r.y(),  // columns: w x r for w = e_x, e_y, e_z
                               -r.z(), 0, r.x(),
                               r.y(), -r.x(), 0;
  }
  if (!params.amg_rigid_rotations) B = Eigen::MatrixXd(B.leftCols<3>());
  SmoothedAggregationAmg::Options o;
  o.coarse_size = params.amg_coarse_size;
  o.max_levels = params.amg_max_levels;
  o.strength = params.amg_strength;
  o.sweeps = params.amg_smoothing_sweeps;
  o.smoothed_levels = params.amg_smoothed_levels;
  o.aggressive_levels = params.amg_aggressive_levels;
  return amg->setup(H, std::move(node_offset), std::move(B), o);
}

// Solves the system from x0 with the chosen solver; false with res->error when it cannot.
// Fills the iteration count, convergence and timings of res; the setup clock started at t_setup.
bool solveSystem(const Mesh& mesh, const std::vector<int>& unknown, int m, const VelocitySystem& sys,
                 const Eigen::VectorXd& x0, VelocitySolver solver, const VelocityCompletionParams& params,
                 Clock::time_point t_setup, Eigen::VectorXd* x, VelocityCompletionResult* res) {
  const RowMat& H = sys.H;
  const Eigen::VectorXd& rhs = sys.rhs;
  auto runCg = [&](auto& cg) {
    cg.setTolerance(params.tolerance);
    cg.setMaxIterations(params.max_iterations);
    const Clock::time_point t_solve = Clock::now();
    *x = cg.solveWithGuess(rhs, x0);
    res->ms_solve = msSince(t_solve);
    res->iterations = static_cast<int>(cg.iterations());
    res->converged = cg.info() == Eigen::Success;
  };
  const auto fail = [&](const char* why) {
    res->error = why;
    res->converged = false;
    return false;
  };
  if (solver == VelocitySolver::kBlockJacobiCg) {
    std::vector<Block> inverse(m);
    for (int u = 0; u < m; ++u) inverse[u] = BlockRows::pack(sys.diag[u].inverse());
    res->ms_setup = msSince(t_setup);
    const Clock::time_point t_solve = Clock::now();
    *x = x0;
    res->iterations = blockJacobiCg(sys.blocks, inverse, rhs, x, params.tolerance, params.max_iterations, &res->converged);
    res->ms_solve = msSince(t_solve);
  } else if (solver == VelocitySolver::kMultigridCg) {
    SmoothedAggregationAmg amg;
    if (!setupMultigrid(mesh, unknown, m, H, params, &amg)) return fail("multigrid coarsest-level factorisation failed");
    res->amg_levels = amg.levels();
    res->amg_operator_complexity = amg.operatorComplexity();
    Eigen::ConjugateGradient<RowMat, Eigen::Lower | Eigen::Upper, AmgPreconditioner> cg;
    cg.compute(H);
    cg.preconditioner().attach(&amg);
    res->ms_setup = msSince(t_setup);
    runCg(cg);
  } else if (solver == VelocitySolver::kIncompleteCholeskyCg) {
    const Eigen::SparseMatrix<double> Hc(H);
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Eigen::IncompleteCholesky<double>> cg;
    cg.compute(Hc);
    if (cg.info() != Eigen::Success) return fail("incomplete Cholesky factorisation failed");
    res->ms_setup = msSince(t_setup);
    runCg(cg);
  } else if (solver == VelocitySolver::kJacobiCg) {
    Eigen::ConjugateGradient<RowMat, Eigen::Lower | Eigen::Upper> cg;
    cg.compute(H);
    res->ms_setup = msSince(t_setup);
    runCg(cg);
  } else {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);  // lower triangle, AMD ordering
    if (ldlt.info() != Eigen::Success) return fail("sparse LDLT factorisation failed");
    res->ms_setup = msSince(t_setup);
    const Clock::time_point t_solve = Clock::now();
    *x = ldlt.solve(rhs);
    res->ms_solve = msSince(t_solve);
    res->iterations = 0;
    res->converged = ldlt.info() == Eigen::Success;
  }
  return true;
}

}  // namespace

VelocityCompletionResult completeVelocities(const Mesh& mesh, const std::vector<std::uint8_t>& measured,
                                            const std::vector<Eigen::Vector3f>& measured_velocities,
                                            const std::vector<Eigen::Vector3f>& fallback,
                                            const VelocityCompletionParams& params) {
  VelocityCompletionResult res;
  const std::size_t n = mesh.positions.size();
  res.velocities.assign(n, Eigen::Vector3f::Zero());
  res.error = inputError(mesh, measured, measured_velocities, fallback, params);
  if (!res.error.empty()) {
    res.converged = false;
    return res;
  }
  if (n == 0) return res;

  std::vector<int> comp;
  res.components = vertexComponents(mesh, &comp);
  std::vector<char> comp_measured(res.components, 0);
  for (std::size_t i = 0; i < n; ++i) if (measured[i]) comp_measured[comp[i]] = 1;
  for (int c = 0; c < res.components; ++c) if (!comp_measured[c]) ++res.components_without_measurement;
  res.used_fallback = res.components_without_measurement > 0 && !fallback.empty();

  // Unknowns: free vertices of components that have at least one measured vertex.
  std::vector<int> unknown(n, -1);
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (measured[i]) res.velocities[i] = measured_velocities[i];
    else if (comp_measured[comp[i]]) unknown[i] = m++;
    else if (!fallback.empty()) res.velocities[i] = fallback[i];
  }
  if (m == 0) return res;
  const RigidFits rigid(mesh, comp, res.components, measured, measured_velocities);

  VelocitySolver solver = params.incomplete_cholesky ? VelocitySolver::kIncompleteCholeskyCg : params.solver;
  if (solver == VelocitySolver::kAuto)
    solver = 3 * m >= params.amg_min_unknowns ? VelocitySolver::kMultigridCg : VelocitySolver::kBlockJacobiCg;
  const Clock::time_point t_setup = Clock::now();
  VelocitySystem sys;
  assembleSystem(mesh, unknown, m, res.velocities, rigid, params.laplacian_weight,
                 solver != VelocitySolver::kBlockJacobiCg, &sys);
  res.unknowns = 3 * m;
  // Start from the fallback (previous frame) when given, else from the rigid fit, which is the
  // answer for rigid motion and close to it for most others.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(3 * m);
  for (std::size_t i = 0; i < n; ++i) {
    if (unknown[i] < 0) continue;
    x0.segment<3>(3 * unknown[i]) = fallback.empty() ? rigid(static_cast<int>(i)) : fallback[i].cast<double>();
  }
  Eigen::VectorXd x;
  if (!solveSystem(mesh, unknown, m, sys, x0, solver, params, t_setup, &x, &res)) return res;
  const double bn = sys.rhs.norm();
  Eigen::VectorXd hx(3 * m);
  sys.blocks.multiply(x, &hx);
  res.residual = bn > 0 ? (sys.rhs - hx).norm() / bn : 0.0;
  if (!x.allFinite()) {
    res.error = "solver produced non-finite velocities";
    res.converged = false;
    return res;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (unknown[i] >= 0) res.velocities[i] = x.segment<3>(3 * unknown[i]).cast<float>();
  }
  return res;
}

}  // namespace completion
}  // namespace fiv
