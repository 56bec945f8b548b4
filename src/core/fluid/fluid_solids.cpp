// FluidSolver's solid boundaries: the static solid and the moving key frames, their blend in
// time, the signed distance lookups and the push-out of particles found inside a solid.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "fluid_in_video/fluid/vdb_bridge.h"
#include "parallel.h"
#include "solver_util.h"

#include <algorithm>
#include <cmath>

namespace fiv {
namespace fluid {

std::string FluidSolver::setStaticSolid(const Mesh& mesh) {
  if (!ok()) return error_;
  SolidField f;
  const std::string e = rasterizeSolid(mesh, grid_, &f);
  if (!e.empty()) return e;
  static_solid_ = std::move(f);
  ++solid_version_;
  updateSolid(time_);
  return "";
}

std::string FluidSolver::addMovingSolidKeyframe(const Mesh& mesh, double t) {
  if (!ok()) return error_;
  if (!std::isfinite(t)) return "key frame time is not finite";
  if (!keys_.empty() && t <= keys_.back().time) return "key frame time does not increase";
  SolidField f;
  const std::string e = rasterizeSolid(mesh, grid_, &f);
  if (!e.empty()) return e;
  if (keys_.size() == 2) keys_.erase(keys_.begin());
  keys_.push_back({t, std::move(f)});
  ++solid_version_;
  return "";
}

void FluidSolver::clearMovingSolid() {
  keys_.clear();
  ++solid_version_;
}

// The solid of time t: the static solid, and the moving solid blended between its two key frames
// where it is nearer. Recomputed only when it changed (a new key frame or static solid, or t
// between two key frames); also caches per cell the mean and the minimum of the 8 node distances.
void FluidSolver::updateSolid(double t) {
  const SolidField* a = nullptr;
  const SolidField* b = nullptr;
  double alpha = 0.0;
  if (!keys_.empty()) {
    a = &keys_.back().field;
    if (keys_.size() == 2 && t < keys_[1].time) {
      a = &keys_[0].field;
      if (t > keys_[0].time) {
        b = &keys_[1].field;
        alpha = (t - keys_[0].time) / (keys_[1].time - keys_[0].time);
      }
    }
  }
  if (solid_cache_.version == solid_version_ && solid_cache_.a == a && solid_cache_.b == b &&
      solid_cache_.alpha == alpha)
    return;
  solid_cache_ = {solid_version_, a, b, alpha};
  const Array3f& sphi = static_solid_.phi;
  solid_.phi.resize(sphi.nx, sphi.ny, sphi.nz);
  const auto mixed = [&](const Array3f& x, const Array3f* y, std::size_t q) {
    return y ? float((1 - alpha) * x.a[q] + alpha * y->a[q]) : x.a[q];
  };
  // Face velocities: the static solid's, or the moving solid's where it is nearer (face phi: the
  // sum of the 4 nodes of the face).
  const Array3f* svel[3] = {&static_solid_.u, &static_solid_.v, &static_solid_.w};
  Array3f* out[3] = {&solid_.u, &solid_.v, &solid_.w};
  for (int c = 0; c < 3; ++c) {
    Array3f& o = *out[c];
    const Array3f& st = *svel[c];
    o.resize(st.nx, st.ny, st.nz);
    const Array3f* mv = a ? (c == 0 ? &a->u : c == 1 ? &a->v : &a->w) : nullptr;
    const Array3f* mvb = b ? (c == 0 ? &b->u : c == 1 ? &b->v : &b->w) : nullptr;
    detail::parallelFor(o.nz, [&](std::ptrdiff_t kk) {
      const int k = int(kk);
      for (int j = 0; j < o.ny; ++j)
        for (int i = 0; i < o.nx; ++i) {
          const std::size_t q = o.idx(i, j, k);
          o.a[q] = st.a[q];
          if (!a) continue;
          double pm = 0, ps = 0;
          for (int n = 0; n < 4; ++n) {
            int ni = i, nj = j, nk = k;
            const int d1 = n & 1, d2 = n >> 1;
            if (c == 0) { nj += d1; nk += d2; }
            else if (c == 1) { ni += d1; nk += d2; }
            else { ni += d1; nj += d2; }
            const std::size_t nq = sphi.idx(ni, nj, nk);
            pm += mixed(a->phi, b ? &b->phi : nullptr, nq);
            ps += sphi.a[nq];
          }
          if (pm < ps) o.a[q] = mixed(*mv, mvb, q);
        }
    });
  }
  detail::parallelFor(sphi.nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < sphi.ny; ++j)
      for (int i = 0; i < sphi.nx; ++i) {
        const std::size_t q = sphi.idx(i, j, k);
        solid_.phi.a[q] = a ? std::min(sphi.a[q], mixed(a->phi, b ? &b->phi : nullptr, q)) : sphi.a[q];
      }
  });
  computeFaceWeights(grid_, solid_, params_.open_top, &weights_);
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  cell_phi_.resize(nx, ny, nz);
  cell_phi_min_.resize(nx, ny, nz);
  const Array3f& p = solid_.phi;
  detail::parallelFor(nz, [&](std::ptrdiff_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        float s = 0, m = p(i, j, k);
        for (int q = 0; q < 8; ++q) {
          const float v = p(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2));
          s += v;
          m = std::min(m, v);
        }
        cell_phi_(i, j, k) = s / 8.f;
        cell_phi_min_(i, j, k) = m;
      }
  });
}

double FluidSolver::solidPhiAt(const Eigen::Vector3d& p) const {
  return detail::solidPhi(detail::GridMap(grid_), solid_.phi, p);
}

double FluidSolver::maxSolidSpeed() const {
  double m = 0;
  const Array3f* sv[3] = {&solid_.u, &solid_.v, &solid_.w};
  const Array3f* wt[3] = {&weights_.u, &weights_.v, &weights_.w};
  for (int c = 0; c < 3; ++c) {
    const std::ptrdiff_t n = std::ptrdiff_t(sv[c]->a.size()), block = 4096;
    m = detail::parallelMax((n + block - 1) / block, m, [&](std::ptrdiff_t b) {
      double x = 0;
      for (std::ptrdiff_t q = b * block; q < std::min(n, (b + 1) * block); ++q)
        if (wt[c]->a[std::size_t(q)] < 1.f) x = std::max(x, double(std::abs(sv[c]->a[std::size_t(q)])));
      return x;
    });
  }
  return m * std::sqrt(3.0);
}

void FluidSolver::pushOutOfSolids(StepReport* rep) {
  const detail::GridMap gm(grid_);
  const std::ptrdiff_t n = std::ptrdiff_t(particles_.size()), block = 2048;
  rep->particles_pushed_out += std::size_t(detail::orderedSum((n + block - 1) / block, &scratch_.sums, [&](std::ptrdiff_t b) {
    double pushed = 0;
    for (std::ptrdiff_t q = b * block; q < std::min(n, (b + 1) * block); ++q) {
      Eigen::Vector3d x = particles_.position(std::size_t(q));
      if (!detail::pushOut(gm, solid_.phi, cell_phi_min_, &x)) continue;
      particles_.setPosition(std::size_t(q), x);
      ++pushed;
    }
    return pushed;
  }, 1));
}

}  // namespace fluid
}  // namespace fiv
