#include "fluid_in_video/fluid/pressure.h"

#include "fluid_in_video/fluid/multigrid.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <vector>

namespace fiv {
namespace fluid {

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
  fw->u.resize(nx + 1, ny, nz, 1.f);
  fw->v.resize(nx, ny + 1, nz, 1.f);
  fw->w.resize(nx, ny, nz + 1, 1.f);
  const auto& p = s.phi;
  const auto clean = [](float f) {
    f = std::clamp(1.f - f, 0.f, 1.f);
    return f < 1e-3f ? 0.f : f;
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i <= nx; ++i)
        fw->u(i, j, k) = (i == 0 || i == nx) ? 0.f
                         : clean(fractionInside(p(i, j, k), p(i, j + 1, k), p(i, j + 1, k + 1), p(i, j, k + 1)));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i < nx; ++i)
        fw->v(i, j, k) = (j == 0 || j == ny) ? 0.f
                         : clean(fractionInside(p(i, j, k), p(i + 1, j, k), p(i + 1, j, k + 1), p(i, j, k + 1)));
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const float f = clean(fractionInside(p(i, j, k), p(i + 1, j, k), p(i + 1, j + 1, k), p(i, j + 1, k)));
        fw->w(i, j, k) = k == 0 ? 0.f : (k == nz ? (open_top ? f : 0.f) : f);
      }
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
  double m = 0;
  for (int k = 0; k < c.nz; ++k)
    for (int j = 0; j < c.ny; ++j)
      for (int i = 0; i < c.nx; ++i)
        if (c.fluid(i, j, k)) m = std::max(m, std::abs(c.divergence(i, j, k)));
  return m;
}

PressureStats projectPressure(const GridSpec& grid, const FaceWeights& fw, const SolidField& solid,
                              const Array3f* liquid_phi, bool open_top, const PressureParams& params, Array3f* u,
                              Array3f* v, Array3f* w, Array3<unsigned char>* valid_u, Array3<unsigned char>* valid_v,
                              Array3<unsigned char>* valid_w, Array3f* pressure, const Array3f* target) {
  const auto t0 = std::chrono::steady_clock::now();
  PressureStats st;
  Ctx c(grid, fw, solid, liquid_phi, u, v, w);
  const int nx = c.nx, ny = c.ny, nz = c.nz;
  Array3<int> id(nx, ny, nz, -1);
  int n = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (c.fluid(i, j, k)) id(i, j, k) = n++;
  st.unknowns = n;

  // theta: fraction of the centre-to-centre distance from fluid cell to the free surface.
  const auto theta = [&](float pc, float pn) { return std::max(double(pc / (pc - pn)), 0.01); };

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(std::size_t(n) * 7);
  Eigen::VectorXd b(n);
  bool has_dirichlet = false;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int r = id(i, j, k);
        if (r < 0) continue;
        const double d = c.divergence(i, j, k) - (target ? double((*target)(i, j, k)) : 0.0);
        st.max_divergence_before = std::max(st.max_divergence_before, std::abs(d));
        b[r] = -d;
        double diag = 0;
        for (int a = 0; a < 3; ++a)
          for (int side = 0; side < 2; ++side) {
            int fi = i, fj = j, fk = k;  // face index
            if (side == 1) Ctx::off(a, fi, fj, fk);
            const double wf = (*c.wt[a])(fi, fj, fk);
            if (wf <= 0) continue;
            int ni = i, nj = j, nk = k;
            (a == 0 ? ni : a == 1 ? nj : nk) += side == 1 ? 1 : -1;
            if (!c.inGrid(ni, nj, nk)) {  // open top: p = 0 on the face
              diag += wf / 0.5;
              has_dirichlet = true;
            } else if (id(ni, nj, nk) >= 0) {
              diag += wf;
              trip.emplace_back(r, id(ni, nj, nk), -wf);
            } else if (liquid_phi && (*liquid_phi)(ni, nj, nk) >= 0.f) {
              diag += wf / theta((*liquid_phi)(i, j, k), (*liquid_phi)(ni, nj, nk));
              has_dirichlet = true;
            }
          }
        trip.emplace_back(r, r, diag);
      }
  (void)has_dirichlet;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  if (n > 0) {
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    // Connected components of the fluid cells. One that touches no free surface (a closed tank, a
    // pocket inside a moving solid) has a constant null space: remove the mean of its right-hand
    // side (compatibility) and shift its diagonal slightly so that CG and IC stay defined.
    std::vector<int> comp(n, -1), stack;
    std::vector<char> dirichlet_row(n, 0);
    Eigen::VectorXd diag = A.diagonal();
    for (int r = 0; r < n; ++r) {
      double off = 0;
      for (Eigen::SparseMatrix<double>::InnerIterator it(A, r); it; ++it)
        if (it.row() != r) off -= it.value();
      dirichlet_row[r] = diag[r] - off > 1e-9 * diag[r];
    }
    int ncomp = 0;
    for (int r0 = 0; r0 < n; ++r0) {
      if (comp[r0] >= 0) continue;
      std::vector<int> members;
      bool dir = false;
      comp[r0] = ncomp;
      stack.push_back(r0);
      while (!stack.empty()) {
        const int r = stack.back();
        stack.pop_back();
        members.push_back(r);
        dir = dir || dirichlet_row[r];
        for (Eigen::SparseMatrix<double>::InnerIterator it(A, r); it; ++it)
          if (comp[it.row()] < 0) {
            comp[it.row()] = ncomp;
            stack.push_back(int(it.row()));
          }
      }
      if (!dir) {
        double mean = 0;
        for (int r : members) mean += b[r];
        mean /= double(members.size());
        for (int r : members) {
          b[r] -= mean;
          A.coeffRef(r, r) += 1e-9 * diag[r] + 1e-12;
        }
      }
      ++ncomp;
    }
    bool done = false;
    if (params.solver == PressureSolver::kMultigrid && nx >= 2 && ny >= 2 && nz >= 2) {
      // MGPCG: cell labels (fluid / air = Dirichlet / solid) and the Batty face fractions
      // are what the coarse levels are built from.
      std::vector<int> cell_of(n);
      std::vector<unsigned char> label(std::size_t(nx) * ny * nz, kMgSolid);
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            const std::size_t cq = id.idx(i, j, k);
            if (id(i, j, k) >= 0) {
              cell_of[id(i, j, k)] = int(cq);
              label[cq] = kMgFluid;
            } else if (liquid_phi && (*liquid_phi)(i, j, k) >= 0.f) {
              label[cq] = kMgAir;
            }
          }
      const auto tb = std::chrono::steady_clock::now();
      MultigridPreconditioner mg;
      mg.build(grid.n, cell_of, label, fw.u.a, fw.v.a, fw.w.a, open_top, A);
      const auto ti = std::chrono::steady_clock::now();
      const MgpcgResult mr = solveMgpcg(A, b, mg, params.tolerance, params.max_iterations, &q);
      st.precond_ms = std::chrono::duration<double, std::milli>(ti - tb).count();
      st.iterate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - ti).count();
      st.multigrid = true;
      st.levels = mg.levels();
      st.iterations = mr.iterations;
      st.relative_residual = mr.relative_residual;
      st.converged = mr.converged;
      done = mr.converged && q.allFinite();
      if (!done) st.fallback = true;  // IC-PCG below
    }
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
        cg;
    if (!done) {
      cg.setTolerance(params.tolerance);
      cg.setMaxIterations(params.max_iterations);
      const auto tb = std::chrono::steady_clock::now();
      cg.compute(A);
      const auto ti = std::chrono::steady_clock::now();
      st.precond_ms = std::chrono::duration<double, std::milli>(ti - tb).count();
      if (cg.info() == Eigen::Success) {
        q = cg.solve(b);
        st.iterate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - ti).count();
        st.iterations = int(cg.iterations());
        st.relative_residual = cg.error();
        st.converged = cg.info() == Eigen::Success;
      }
    }
    if (!done && (cg.info() != Eigen::Success || !q.allFinite())) {
      // Incomplete-Cholesky breakdown (tiny fractional faces can make the factor indefinite):
      // fall back to Jacobi-preconditioned CG on the same system.
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> jcg;
      jcg.setTolerance(params.tolerance);
      jcg.setMaxIterations(4 * params.max_iterations);
      jcg.compute(A);
      q = jcg.solve(b);
      st.iterations = int(jcg.iterations());
      st.relative_residual = jcg.error();
      st.converged = jcg.info() == Eigen::Success && q.allFinite();
      st.fallback = true;
      if (!q.allFinite()) q.setZero();
    }
  }
  const auto Q = [&](int i, int j, int k) { return id(i, j, k) >= 0 ? q[id(i, j, k)] : 0.0; };

  // Velocity update on every face.
  Array3<unsigned char>* valid[3] = {valid_u, valid_v, valid_w};
  for (int a = 0; a < 3; ++a) {
    Array3f& ua = *c.vel[a];
    const Array3f& wa = *c.wt[a];
    const Array3f& sa = *c.us[a];
    if (valid[a]) valid[a]->resize(ua.nx, ua.ny, ua.nz, 0);
    for (int k = 0; k < ua.nz; ++k)
      for (int j = 0; j < ua.ny; ++j)
        for (int i = 0; i < ua.nx; ++i) {
          if (wa(i, j, k) <= 0.f) {
            ua(i, j, k) = sa(i, j, k);
            continue;
          }
          int li = i, lj = j, lk = k;  // low cell
          (a == 0 ? li : a == 1 ? lj : lk) -= 1;
          const bool lin = c.inGrid(li, lj, lk), hin = c.inGrid(i, j, k);
          const bool lf = lin && id(li, lj, lk) >= 0, hf = hin && id(i, j, k) >= 0;
          if (!lf && !hf) continue;
          double ql, qh;
          if (lf && hf) {
            ql = Q(li, lj, lk);
            qh = Q(i, j, k);
          } else if (lf) {
            ql = Q(li, lj, lk);
            if (!hin) qh = -ql;  // open top
            else {
              const double th = theta((*liquid_phi)(li, lj, lk), (*liquid_phi)(i, j, k));
              qh = (th - 1.0) / th * ql;
            }
          } else {
            qh = Q(i, j, k);
            const double th = theta((*liquid_phi)(i, j, k), (*liquid_phi)(li, lj, lk));
            ql = (th - 1.0) / th * qh;
          }
          ua(i, j, k) = float(ua(i, j, k) - (qh - ql));
          if (valid[a]) (*valid[a])(i, j, k) = 1;
        }
  }
  if (pressure) {
    pressure->resize(nx, ny, nz, 0.f);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) (*pressure)(i, j, k) = float(Q(i, j, k));
  }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (id(i, j, k) >= 0)
          st.max_divergence_after = std::max(
              st.max_divergence_after, std::abs(c.divergence(i, j, k) - (target ? double((*target)(i, j, k)) : 0.0)));
  st.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (std::getenv("FIV_PRESSURE_DEBUG"))
    std::fprintf(stderr, "pressure: n=%d total %.1f ms, precond %.1f ms, iterate %.1f ms, %d it, target %d\n", n, st.solve_ms,
                 st.precond_ms, st.iterate_ms, st.iterations, target != nullptr);
  return st;
}

}  // namespace fluid
}  // namespace fiv
