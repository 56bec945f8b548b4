// FluidSolver's smoke step: semi-Lagrangian velocity advection, MacCormack scalars, buoyancy,
// vorticity confinement, projection.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "solver_util.h"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

namespace fiv {
namespace fluid {

using detail::emitOverlap;
using detail::faceOffset;

// ------------------------------------------------------------------------------------------
// Smoke

namespace {
// Semi-Lagrangian sample of a cell-centred field (index offset 0.5) at world position p.
inline double sampleCell(const Array3f& f, const GridSpec& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d x = (p - g.origin) / g.dx - Eigen::Vector3d::Constant(0.5);
  return f.lerp(x.x(), x.y(), x.z());
}
}  // namespace

void FluidSolver::emitSmoke(double dt) {
  if (!emitters_enabled_) return;
  for (std::size_t e = 0; e < emitters_.size(); ++e) {
    const Emitter& em = emitters_[e];
    const double active = emitOverlap(em, time_, dt);
    if (active <= 0 || !emitter_on_[e]) continue;
    const double len = std::max(grid_.dx, em.speed * dt);
    const double cyl = M_PI * em.radius * em.radius * len;
    for (int k = 0; k < grid_.n.z(); ++k)
      for (int j = 0; j < grid_.n.y(); ++j)
        for (int i = 0; i < grid_.n.x(); ++i) {
          const Eigen::Vector3d c = grid_.origin + grid_.dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          const Eigen::Vector3d r = c - em.position;
          const double along = r.dot(em.direction);
          if (along < -0.5 * grid_.dx || along > len || (r - along * em.direction).norm() > em.radius) continue;
          if (cellSolidPhi(i, j, k) < 0) continue;
          dens_(i, j, k) += float(em.rate * active / cyl);
          temp_(i, j, k) = std::max(temp_(i, j, k), float(params_.ambient_temperature + em.temperature));
          const Eigen::Vector3d vel = em.speed * em.direction;
          u_(i, j, k) = u_(i + 1, j, k) = float(vel.x());
          v_(i, j, k) = v_(i, j + 1, k) = float(vel.y());
          w_(i, j, k) = w_(i, j, k + 1) = float(vel.z());
        }
  }
}

void FluidSolver::stepSmoke(double dt, StepReport* rep) {
  emitSmoke(dt);
  const double dx = grid_.dx;
  // Advect velocity (semi-Lagrangian, RK2 back-trace).
  const Array3f u0 = u_, v0 = v_, w0 = w_;
  Array3f* comp[3] = {&u_, &v_, &w_};
  const Array3f* old[3] = {&u0, &v0, &w0};
  for (int a = 0; a < 3; ++a) {
    Array3f& f = *comp[a];
    const Eigen::Vector3d off = faceOffset(a);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const Eigen::Vector3d x = grid_.origin + dx * (Eigen::Vector3d(i, j, k) + off);
          const Eigen::Vector3d mid = x - 0.5 * dt * sampleVel(u0, v0, w0, x);
          const Eigen::Vector3d back = clampToDomain(x - dt * sampleVel(u0, v0, w0, mid));
          const Eigen::Vector3d bi = (back - grid_.origin) / dx - off;
          f(i, j, k) = old[a]->lerp(bi.x(), bi.y(), bi.z());
        }
  }
  // Advect density and temperature (MacCormack with clamping, or semi-Lagrangian).
  const auto advectScalar = [&](Array3f* s) {
    const Array3f s0 = *s;
    Array3f fwd = s0;
    const auto trace = [&](const Eigen::Vector3d& x, double h) {
      const Eigen::Vector3d mid = x - 0.5 * h * sampleVel(u0, v0, w0, x);
      return clampToDomain(x - h * sampleVel(u0, v0, w0, mid));
    };
    for (int k = 0; k < s->nz; ++k)
      for (int j = 0; j < s->ny; ++j)
        for (int i = 0; i < s->nx; ++i) {
          const Eigen::Vector3d x = grid_.origin + dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          fwd(i, j, k) = float(sampleCell(s0, grid_, trace(x, dt)));
        }
    if (!params_.maccormack) {
      *s = fwd;
      return;
    }
    for (int k = 0; k < s->nz; ++k)
      for (int j = 0; j < s->ny; ++j)
        for (int i = 0; i < s->nx; ++i) {
          const Eigen::Vector3d x = grid_.origin + dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          const double bwd = sampleCell(fwd, grid_, trace(x, -dt));
          double val = fwd(i, j, k) + 0.5 * (s0(i, j, k) - bwd);
          // clamp to the values around the back-traced point
          const Eigen::Vector3d b = (trace(x, dt) - grid_.origin) / dx - Eigen::Vector3d::Constant(0.5);
          const int i0 = std::clamp(int(std::floor(b.x())), 0, s->nx - 1), j0 = std::clamp(int(std::floor(b.y())), 0, s->ny - 1),
                    k0 = std::clamp(int(std::floor(b.z())), 0, s->nz - 1);
          double lo = std::numeric_limits<double>::max(), hi = -lo;
          for (int q = 0; q < 8; ++q) {
            const int a = std::min(i0 + (q & 1), s->nx - 1), bb = std::min(j0 + ((q >> 1) & 1), s->ny - 1),
                      c = std::min(k0 + (q >> 2), s->nz - 1);
            lo = std::min(lo, double(s0(a, bb, c)));
            hi = std::max(hi, double(s0(a, bb, c)));
          }
          (*s)(i, j, k) = float(std::clamp(val, lo, hi));
        }
  };
  advectScalar(&dens_);
  advectScalar(&temp_);

  // Buoyancy along -gravity.
  const double gn = params_.gravity.norm();
  const Eigen::Vector3d up = gn > 0 ? Eigen::Vector3d(-params_.gravity / gn) : Eigen::Vector3d(0, 0, 1);
  for (int a = 0; a < 3; ++a) {
    if (std::abs(up[a]) < 1e-12) continue;
    Array3f& f = *comp[a];
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          int li = i, lj = j, lk = k;
          (a == 0 ? li : a == 1 ? lj : lk) -= 1;
          double d = 0, t = 0;
          int c = 0;
          for (int s = 0; s < 2; ++s) {
            const int ci = s ? i : li, cj = s ? j : lj, ck = s ? k : lk;
            if (!dens_.inside(ci, cj, ck)) continue;
            d += dens_(ci, cj, ck);
            t += temp_(ci, cj, ck) - params_.ambient_temperature;
            ++c;
          }
          if (!c) continue;
          const double force = (-params_.buoyancy_density * d + params_.buoyancy_temperature * t) / c;
          f(i, j, k) += float(dt * force * up[a]);
        }
  }
  // Vorticity confinement (Fedkiw, Stam, Jensen 2001).
  if (params_.vorticity > 0) {
    const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
    Array3<Eigen::Vector3f> uc(nx, ny, nz), om(nx, ny, nz, Eigen::Vector3f::Zero());
    Array3f mag(nx, ny, nz, 0.f);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
          uc(i, j, k) = Eigen::Vector3f(0.5f * (u_(i, j, k) + u_(i + 1, j, k)), 0.5f * (v_(i, j, k) + v_(i, j + 1, k)),
                                        0.5f * (w_(i, j, k) + w_(i, j, k + 1)));
    for (int k = 1; k < nz - 1; ++k)
      for (int j = 1; j < ny - 1; ++j)
        for (int i = 1; i < nx - 1; ++i) {
          const float h = float(2 * dx);
          const Eigen::Vector3f dX = (uc(i + 1, j, k) - uc(i - 1, j, k)) / h, dY = (uc(i, j + 1, k) - uc(i, j - 1, k)) / h,
                                dZ = (uc(i, j, k + 1) - uc(i, j, k - 1)) / h;
          om(i, j, k) = Eigen::Vector3f(dY.z() - dZ.y(), dZ.x() - dX.z(), dX.y() - dY.x());
          mag(i, j, k) = om(i, j, k).norm();
        }
    Array3<Eigen::Vector3f> force(nx, ny, nz, Eigen::Vector3f::Zero());
    for (int k = 2; k < nz - 2; ++k)
      for (int j = 2; j < ny - 2; ++j)
        for (int i = 2; i < nx - 2; ++i) {
          if (cellSolidPhi(i, j, k) < 0) continue;
          Eigen::Vector3f N(mag(i + 1, j, k) - mag(i - 1, j, k), mag(i, j + 1, k) - mag(i, j - 1, k),
                            mag(i, j, k + 1) - mag(i, j, k - 1));
          const float l = N.norm();
          if (l < 1e-9f) continue;
          N /= l;
          force(i, j, k) = float(params_.vorticity * dx) * N.cross(om(i, j, k));
        }
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 1; i < nx; ++i) u_(i, j, k) += float(dt * 0.5 * (force(i - 1, j, k).x() + force(i, j, k).x()));
    for (int k = 0; k < nz; ++k)
      for (int j = 1; j < ny; ++j)
        for (int i = 0; i < nx; ++i) v_(i, j, k) += float(dt * 0.5 * (force(i, j - 1, k).y() + force(i, j, k).y()));
    for (int k = 1; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) w_(i, j, k) += float(dt * 0.5 * (force(i, j, k - 1).z() + force(i, j, k).z()));
  }
  updateSolid(time_ + dt);
  project(dt, nullptr, rep, nullptr, nullptr, nullptr);
  // No smoke inside solids; dissipation; drains.
  const float kd = float(std::exp(-params_.density_dissipation * dt)), kt = float(std::exp(-params_.temperature_dissipation * dt));
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i) {
        if (cellSolidPhi(i, j, k) < 0) {
          dens_(i, j, k) = 0.f;
          temp_(i, j, k) = float(params_.ambient_temperature);
          continue;
        }
        dens_(i, j, k) *= kd;
        temp_(i, j, k) = float(params_.ambient_temperature + kt * (temp_(i, j, k) - params_.ambient_temperature));
      }
  applyDrains();
}

}  // namespace fluid
}  // namespace fiv
