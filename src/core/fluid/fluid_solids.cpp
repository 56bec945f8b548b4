// FluidSolver's solid boundaries: the static solid and the moving key frames, their blend in
// time, the signed distance lookups and the push-out of particles found inside a solid.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "fluid_in_video/fluid/vdb_bridge.h"

#include <cmath>

namespace fiv {
namespace fluid {

std::string FluidSolver::setStaticSolid(const Mesh& mesh) {
  if (!ok()) return error_;
  SolidField f;
  const std::string e = rasterizeSolid(mesh, grid_, &f);
  if (!e.empty()) return e;
  static_solid_ = std::move(f);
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
  return "";
}

void FluidSolver::clearMovingSolid() { keys_.clear(); }

void FluidSolver::updateSolid(double t) {
  solid_ = static_solid_;
  if (!keys_.empty()) {
    const SolidField* a = &keys_.back().field;
    const SolidField* b = nullptr;
    double alpha = 0.0;
    if (keys_.size() == 2 && t < keys_[1].time) {
      if (t <= keys_[0].time) {
        a = &keys_[0].field;
      } else {
        a = &keys_[0].field;
        b = &keys_[1].field;
        alpha = (t - keys_[0].time) / (keys_[1].time - keys_[0].time);
      }
    }
    const auto mix = [&](const Array3f& x, const Array3f* y, std::size_t q) {
      return y ? float((1 - alpha) * x.a[q] + alpha * y->a[q]) : x.a[q];
    };
    Array3f mphi = a->phi;
    for (std::size_t q = 0; q < mphi.a.size(); ++q) mphi.a[q] = mix(a->phi, b ? &b->phi : nullptr, q);
    const Array3f* mv[3] = {&a->u, &a->v, &a->w};
    const Array3f* mvb[3] = {b ? &b->u : nullptr, b ? &b->v : nullptr, b ? &b->w : nullptr};
    Array3f* sv[3] = {&solid_.u, &solid_.v, &solid_.w};
    const Array3f& sphi = static_solid_.phi;
    for (int c = 0; c < 3; ++c) {
      Array3f& out = *sv[c];
      for (int k = 0; k < out.nz; ++k)
        for (int j = 0; j < out.ny; ++j)
          for (int i = 0; i < out.nx; ++i) {
            // face phi: mean of the 4 nodes of the face
            double pm = 0, ps = 0;
            for (int q = 0; q < 4; ++q) {
              int ni = i, nj = j, nk = k;
              const int d1 = q & 1, d2 = q >> 1;
              if (c == 0) { nj += d1; nk += d2; }
              else if (c == 1) { ni += d1; nk += d2; }
              else { ni += d1; nj += d2; }
              pm += mphi(ni, nj, nk);
              ps += sphi(ni, nj, nk);
            }
            if (pm < ps) out.a[out.idx(i, j, k)] = mix(*mv[c], mvb[c], out.idx(i, j, k));
          }
    }
    for (std::size_t q = 0; q < solid_.phi.a.size(); ++q) solid_.phi.a[q] = std::min(solid_.phi.a[q], mphi.a[q]);
  }
  computeFaceWeights(grid_, solid_, params_.open_top, &weights_);
}

float FluidSolver::cellSolidPhi(int i, int j, int k) const {
  const auto& p = solid_.phi;
  float s = 0;
  for (int q = 0; q < 8; ++q) s += p(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2));
  return s / 8.f;
}

double FluidSolver::solidPhiAt(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d f = (p - grid_.origin) / grid_.dx;
  return solid_.phi.lerp(f.x(), f.y(), f.z());
}

double FluidSolver::maxSolidSpeed() const {
  double m = 0;
  const Array3f* sv[3] = {&solid_.u, &solid_.v, &solid_.w};
  const Array3f* wt[3] = {&weights_.u, &weights_.v, &weights_.w};
  for (int c = 0; c < 3; ++c)
    for (std::size_t q = 0; q < sv[c]->a.size(); ++q)
      if (wt[c]->a[q] < 1.f) m = std::max(m, double(std::abs(sv[c]->a[q])));
  return m * std::sqrt(3.0);
}

void FluidSolver::pushOutOfSolids(StepReport* rep) {
  const double h = 0.25 * grid_.dx, margin = 0.05 * grid_.dx;
  for (auto& p : px_) {
    double phi = solidPhiAt(p);
    if (phi >= 0) continue;
    ++rep->particles_pushed_out;
    for (int it = 0; it < 4 && phi < margin; ++it) {
      Eigen::Vector3d g(solidPhiAt(p + Eigen::Vector3d(h, 0, 0)) - solidPhiAt(p - Eigen::Vector3d(h, 0, 0)),
                        solidPhiAt(p + Eigen::Vector3d(0, h, 0)) - solidPhiAt(p - Eigen::Vector3d(0, h, 0)),
                        solidPhiAt(p + Eigen::Vector3d(0, 0, h)) - solidPhiAt(p - Eigen::Vector3d(0, 0, h)));
      const double gn = g.norm();
      if (gn < 1e-12) break;
      p = clampToDomain(p + (margin - phi) * g / gn);
      phi = solidPhiAt(p);
    }
  }
}


}  // namespace fluid
}  // namespace fiv
