// FluidSolver's liquid step: FLIP/PIC particles, the particle-density level set with its
// volume-matching iso-shift, the implicit density projection, emitters and viscosity.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "solver_util.h"

#include <Eigen/Geometry>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace fiv {
namespace fluid {

using detail::emitOverlap;
using detail::faceOffset;

namespace {

// Fills faces not marked valid by averaging valid 6-neighbours, `layers` times.
void extrapolate(Array3f* f, Array3<unsigned char> valid, int layers) {
  Array3<unsigned char> next = valid;
  for (int l = 0; l < layers; ++l) {
    bool changed = false;
    for (int k = 0; k < f->nz; ++k)
      for (int j = 0; j < f->ny; ++j)
        for (int i = 0; i < f->nx; ++i) {
          if (valid(i, j, k)) continue;
          double s = 0;
          int c = 0;
          const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
          for (const auto& d : nb) {
            const int a = i + d[0], b = j + d[1], e = k + d[2];
            if (valid.inside(a, b, e) && valid(a, b, e)) {
              s += (*f)(a, b, e);
              ++c;
            }
          }
          if (c) {
            (*f)(i, j, k) = float(s / c);
            next(i, j, k) = 1;
            changed = true;
          }
        }
    valid = next;
    if (!changed) break;
  }
}

}  // namespace

// ------------------------------------------------------------------------------------------
// Liquid

Array3f FluidSolver::particleDensity(bool mirror_solids) const {
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  Array3f rho(nx, ny, nz, 0.f);
  const double n3 = std::pow(double(params_.particles_per_axis), 3);
  const auto splat = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d f = (p - grid_.origin) / grid_.dx - Eigen::Vector3d::Constant(0.5);
    const int i0 = int(std::floor(f.x())), j0 = int(std::floor(f.y())), k0 = int(std::floor(f.z()));
    const double fx = f.x() - i0, fy = f.y() - j0, fz = f.z() - k0;
    for (int q = 0; q < 8; ++q) {
      const int di = q & 1, dj = (q >> 1) & 1, dk = q >> 2;
      // Weight falling beyond a wall is mirrored back into the wall's cell (the walls are
      // solid, not air), so a cell against a wall reads as full.
      const int i = std::clamp(i0 + di, 0, nx - 1), j = std::clamp(j0 + dj, 0, ny - 1), k = std::clamp(k0 + dk, 0, nz - 1);
      const double wgt = (di ? fx : 1 - fx) * (dj ? fy : 1 - fy) * (dk ? fz : 1 - fz);
      rho(i, j, k) += float(wgt / n3);
    }
  };
  const double h = 0.25 * grid_.dx;
  for (const auto& p : px_) {
    splat(p);
    if (!mirror_solids) continue;
    // Mirror image across a nearby solid surface: the solid reads as liquid-filled there too,
    // so that the free surface meets solids without a dip.
    const double phi = solidPhiAt(p);
    if (phi < 0 || phi >= grid_.dx) continue;
    Eigen::Vector3d g(solidPhiAt(p + Eigen::Vector3d(h, 0, 0)) - solidPhiAt(p - Eigen::Vector3d(h, 0, 0)),
                      solidPhiAt(p + Eigen::Vector3d(0, h, 0)) - solidPhiAt(p - Eigen::Vector3d(0, h, 0)),
                      solidPhiAt(p + Eigen::Vector3d(0, 0, h)) - solidPhiAt(p - Eigen::Vector3d(0, 0, h)));
    const double gn = g.norm();
    if (gn < 1e-12) continue;
    splat(p - 2 * phi * g / gn);
  }
  return rho;
}

Array3f FluidSolver::liquidPhiFromParticles(bool mirror_solids) const {
  Array3f rho = particleDensity(mirror_solids);
  for (std::size_t q = 0; q < rho.a.size(); ++q) {
    const double r = std::min(double(rho.a[q]), 1.5);
    rho.a[q] = float((0.5 - r) * grid_.dx / 0.75);
  }
  return rho;
}

// Volume-matching iso-shift of the liquid surface (the simulation's and the outputs': one surface). The density level set's volume
// sum_cells clamp((rho - 1/8) / (3/4), 0, 1) is a nonlinear function of the particle density while
// the particles' volume is sum_cells rho (the splat conserves weight, walls mirror it back): cells
// above the rest density count as 1, thin sheets and spray (rho < 1/2) count less than rho,
// a smeared surface (1/2 < rho < 1) counts more. On the dam break (32x8x24, 2 s) these terms are
// each 0.5-3 % of the volume and their sum swings with the splash: worst drift 1.53 % with the
// unshifted level set, the particle count exact. The output level set is therefore shifted by one
// global s (phi - s) chosen so that its volume equals the particles' volume: V(s) is piecewise
// linear and non-decreasing in s, solved by bisection over the cells within the cap of the surface
// (the rest count 0 or 1 whatever s is). The pressure solve, the velocity extrapolation, the
// viscosity and the density projection read this shifted level set too (stepLiquid,
// correctDensity), so the simulated free surface is the one shown and holds the particles'
// volume. Measured on the dam break with the one surface: |s| <= 0.037 dx (<= 0.060 dx over 7
// nearby settings: cfl 0.9-1.1, seed jitter 0.3 with 3 seeds; docs/fluid.md), far below the cap;
// cost +0.8 ms per call, about +10 % per sub-step there.
double FluidSolver::isoShift(const Array3f& phi) const {
  if (!params_.volume_matched_surface || px_.empty()) return 0.0;
  const double dx = grid_.dx, cap = std::max(0.0, params_.max_surface_shift);
  if (cap <= 0) return 0.0;
  const double target = particleVolume() / std::pow(dx, 3);  // in cells
  // a = 1/2 - phi/dx is the cell's fill before the shift; with the shift it is clamp(a + s/dx, 0, 1).
  // Cells whose centre is inside a solid are not liquid volume (the mirrored images fill them).
  std::vector<double> band;
  double full = 0;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i) {
        const double a = 0.5 - phi(i, j, k) / dx;
        if (a <= -cap || cellSolidPhi(i, j, k) < 0) continue;
        if (a >= 1 + cap) full += 1;
        else band.push_back(a);
      }
  const auto volume = [&](double t) {  // t = s / dx
    double v = full;
    for (double a : band) v += std::clamp(a + t, 0.0, 1.0);
    return v;
  };
  if (volume(cap) <= target) return cap * dx;
  if (volume(-cap) >= target) return -cap * dx;
  double lo = -cap, hi = cap;
  for (int it = 0; it < 40; ++it) {  // 2^-40 of a cell
    const double mid = 0.5 * (lo + hi);
    (volume(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) * dx;
}

Array3f FluidSolver::surfacePhi(bool mirror_solids, double* shift) const {
  // The shift is measured on the level set mirrored across solid surfaces: without the images,
  // liquid resting on a solid reads as a free surface there (under-dense) and the shift would grow
  // with the contact area (sphere pushed through a tank: more liquid counted inside the sphere).
  Array3f phi = liquidPhiFromParticles(true);
  const double s = isoShift(phi);
  if (shift) *shift = s;
  if (!mirror_solids) phi = liquidPhiFromParticles(false);
  if (s != 0)
    for (float& x : phi.a) x = float(x - s);
  return phi;
}

// Implicit density projection (Kugelstadt, Longva, Thuerey, Bender 2019): particles bunched
// above the rest density are spread by a displacement field -grad(psi) whose divergence
// removes the excess, solved with the same variational operator as the pressure. Keeps the
// liquid volume that the level set sees constant; the velocity is not touched.
void FluidSolver::correctDensity(StepReport* rep) {
  if (params_.density_correction <= 0 || px_.empty()) return;
  // Mirrored at the walls only: mirror images at curved or sharp solid features overlap and
  // would read as a permanent excess that keeps the particles moving.
  const Array3f rho = particleDensity(false);
  const Array3f phi = surfacePhi(true);  // the one liquid surface (as the pressure solve)
  Array3f phi_p = phi, target(grid_.n.x(), grid_.n.y(), grid_.n.z(), 0.f);
  bool any = false;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i) {
        if (cellSolidPhi(i, j, k) < 0) {
          phi_p(i, j, k) = std::min(phi_p(i, j, k), float(-0.5 * grid_.dx));
          continue;
        }
        if (phi(i, j, k) >= 0) continue;
        // Interior cells (no air or solid neighbour) are driven to the rest density both ways; cells at
        // the free surface are only spread (they are partly empty by nature).
        bool interior = true;
        const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
        for (const auto& d : nb) {
          const int a = i + d[0], b = j + d[1], c = k + d[2];
          // air, or a solid (whose missing particles make the neighbour read under-dense)
          if (phi.inside(a, b, c) && (phi(a, b, c) >= 0 || cellSolidPhi(a, b, c) < 0)) interior = false;
        }
        double excess = rho(i, j, k) - 1.0;
        if (!interior) excess = std::max(excess, 0.0);
        if (std::abs(excess) > 0.02) {
          target(i, j, k) = float(params_.density_correction * std::clamp(excess, -0.5, 0.5) * grid_.dx);
          any = true;
        }
      }
  if (!any) return;
  SolidField still = solid_;
  for (Array3f* a : {&still.u, &still.v, &still.w}) a->fill(0.f);
  Array3f du(u_.nx, u_.ny, u_.nz, 0.f), dv(v_.nx, v_.ny, v_.nz, 0.f), dw(w_.nx, w_.ny, w_.nz, 0.f);
  PressureParams pp;
  pp.tolerance = 1e-4;  // a position correction: no need for the pressure's precision
  pp.max_iterations = params_.pressure_max_iterations;
  pp.solver = params_.pressure_solver;
  const PressureStats st = projectPressure(grid_, weights_, still, &phi_p, params_.open_top, pp, &du, &dv, &dw, nullptr,
                                           nullptr, nullptr, nullptr, &target, &pressure_ws_);
  rep->pressure_ms += st.solve_ms;
  rep->pressure_assemble_ms += st.assemble_ms;
  // Walls are a one-sided constraint for a position correction: a particle may be moved away from
  // a domain wall, never into it. The solve above has zero normal displacement on the wall faces,
  // so a particle pressed against a wall moves by only (its distance / dx) of the first interior
  // face's displacement and the clusters left on the walls by the splash stay (40 % of the
  // over-density at the dam break's worst frame sat in wall cells). The wall face takes the first
  // interior face's displacement when that points away from the wall (else it stays 0). Dam break,
  // worst raw level-set drift over 8 nearby settings (cfl 0.9-1.1, seed jitter 0.3 with 3 seeds):
  // mean 1.53 % -> 1.27 %, max 1.90 % -> 1.54 %, same cost.
  if (params_.density_wall_release) {
    const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) {
        du(0, j, k) = std::max(0.f, du(1, j, k));
        du(nx, j, k) = std::min(0.f, du(nx - 1, j, k));
      }
    for (int k = 0; k < nz; ++k)
      for (int i = 0; i < nx; ++i) {
        dv(i, 0, k) = std::max(0.f, dv(i, 1, k));
        dv(i, ny, k) = std::min(0.f, dv(i, ny - 1, k));
      }
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        dw(i, j, 0) = std::max(0.f, dw(i, j, 1));
        if (!params_.open_top) dw(i, j, nz) = std::min(0.f, dw(i, j, nz - 1));
      }
  }
  for (auto& p : px_) p = clampToDomain(p + sampleVel(du, dv, dw, p));
}

void FluidSolver::particlesToGrid(Array3f* u, Array3f* v, Array3f* w, Array3<unsigned char>* mu,
                                  Array3<unsigned char>* mv, Array3<unsigned char>* mw) const {
  Array3f* comp[3] = {u, v, w};
  Array3<unsigned char>* mark[3] = {mu, mv, mw};
  for (int a = 0; a < 3; ++a) {
    Array3f& f = *comp[a];
    Array3f wsum(f.nx, f.ny, f.nz, 0.f);
    f.fill(0.f);
    const Eigen::Vector3d off = faceOffset(a);
    for (std::size_t p = 0; p < px_.size(); ++p) {
      const Eigen::Vector3d x = (px_[p] - grid_.origin) / grid_.dx - off;
      const int i0 = int(std::floor(x.x())), j0 = int(std::floor(x.y())), k0 = int(std::floor(x.z()));
      const double fx = x.x() - i0, fy = x.y() - j0, fz = x.z() - k0;
      for (int q = 0; q < 8; ++q) {
        const int di = q & 1, dj = (q >> 1) & 1, dk = q >> 2;
        const int i = i0 + di, j = j0 + dj, k = k0 + dk;
        if (!f.inside(i, j, k)) continue;
        const double wgt = (di ? fx : 1 - fx) * (dj ? fy : 1 - fy) * (dk ? fz : 1 - fz);
        f(i, j, k) += float(wgt * pv_[p][a]);
        wsum(i, j, k) += float(wgt);
      }
    }
    mark[a]->resize(f.nx, f.ny, f.nz, 0);
    for (std::size_t q = 0; q < f.a.size(); ++q) {
      if (wsum.a[q] > 1e-6f) {
        f.a[q] /= wsum.a[q];
        mark[a]->a[q] = 1;
      } else {
        f.a[q] = 0.f;
      }
    }
  }
}

void FluidSolver::emitLiquid(double dt) {
  if (!emitters_enabled_) return;
  const double vp = std::pow(grid_.dx / params_.particles_per_axis, 3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (std::size_t e = 0; e < emitters_.size(); ++e) {
    const Emitter& em = emitters_[e];
    const double active = emitOverlap(em, time_, dt);
    if (active <= 0 || !emitter_on_[e]) continue;
    emit_carry_[e] += em.rate * active / vp;
    const int count = int(std::floor(emit_carry_[e]));
    emit_carry_[e] -= count;
    const Eigen::Vector3d d = em.direction;
    const Eigen::Vector3d t1 = d.unitOrthogonal(), t2 = d.cross(t1);
    for (int c = 0; c < count; ++c) {
      const double r = em.radius * std::sqrt(U(rng_)), ang = 2 * M_PI * U(rng_), along = U(rng_) * em.speed * dt;
      const Eigen::Vector3d p = em.position + r * (std::cos(ang) * t1 + std::sin(ang) * t2) + along * d;
      if (solidPhiAt(p) < 0) continue;
      px_.push_back(clampToDomain(p));
      pv_.push_back(em.speed * d);
    }
  }
}

void FluidSolver::applyViscosity(double dt, const Array3f& phi) {
  const double kf = params_.viscosity * dt / (grid_.dx * grid_.dx);
  Array3f* comp[3] = {&u_, &v_, &w_};
  const Array3f* wt[3] = {&weights_.u, &weights_.v, &weights_.w};
  const Array3f* us[3] = {&solid_.u, &solid_.v, &solid_.w};
  for (int a = 0; a < 3; ++a) {
    Array3f& f = *comp[a];
    const Array3f& wa = *wt[a];
    Array3<int> id(f.nx, f.ny, f.nz, -1);
    int n = 0;
    const auto liquidCell = [&](int i, int j, int k) { return phi.inside(i, j, k) && phi(i, j, k) < 0.f; };
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          if (wa(i, j, k) <= 0.f) continue;
          int li = i, lj = j, lk = k;
          (a == 0 ? li : a == 1 ? lj : lk) -= 1;
          if (liquidCell(i, j, k) || liquidCell(li, lj, lk)) id(i, j, k) = n++;
        }
    if (n == 0) continue;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(std::size_t(n) * 7);
    Eigen::VectorXd b(n), x0(n);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const int r = id(i, j, k);
          if (r < 0) continue;
          double diag = 1.0, rhs = f(i, j, k);
          const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
          for (const auto& d : nb) {
            const int ni = i + d[0], nj = j + d[1], nk = k + d[2];
            if (!f.inside(ni, nj, nk)) {  // beyond the wall: no-slip (wall at rest)
              diag += kf;
              continue;
            }
            if (id(ni, nj, nk) >= 0) {
              diag += kf;
              trip.emplace_back(r, id(ni, nj, nk), -kf);
            } else if (wa(ni, nj, nk) <= 0.f) {  // solid face: no-slip with the solid's velocity
              diag += kf;
              rhs += kf * (*us[a])(ni, nj, nk);
            }  // air: traction-free approximation (no term)
          }
          trip.emplace_back(r, r, diag);
          b[r] = rhs;
          x0[r] = f(i, j, k);
        }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setTolerance(1e-6);
    cg.setMaxIterations(500);
    cg.compute(A);
    const Eigen::VectorXd x = cg.solveWithGuess(b, x0);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i)
          if (id(i, j, k) >= 0) f(i, j, k) = float(x[id(i, j, k)]);
  }
}

static void dbgCheck(const char* where, const Array3f& u, const Array3f& v, const Array3f& w,
                     const std::vector<Eigen::Vector3d>& px, const std::vector<Eigen::Vector3d>& pv) {
  if (!std::getenv("FIV_FLUID_DEBUG")) return;
  int bad = 0;
  for (const Array3f* a : {&u, &v, &w})
    for (float x : a->a) bad += !std::isfinite(x);
  int badp = 0;
  for (std::size_t i = 0; i < px.size(); ++i) badp += !px[i].allFinite() || !pv[i].allFinite();
  if (bad || badp) std::fprintf(stderr, "NaN after %s: %d faces, %d particles\n", where, bad, badp);
}

void FluidSolver::stepLiquid(double dt, StepReport* rep) {
  dbgCheck("start", u_, v_, w_, px_, pv_);
  emitLiquid(dt);
  Array3<unsigned char> mu, mv, mw;
  particlesToGrid(&u_, &v_, &w_, &mu, &mv, &mw);
  extrapolate(&u_, mu, 2);
  extrapolate(&v_, mv, 2);
  extrapolate(&w_, mw, 2);
  dbgCheck("p2g", u_, v_, w_, px_, pv_);
  const Array3f u_old = u_, v_old = v_, w_old = w_;
  const Eigen::Vector3d g = params_.gravity * dt;
  for (float& x : u_.a) x += float(g.x());
  for (float& x : v_.a) x += float(g.y());
  for (float& x : w_.a) x += float(g.z());

  updateSolid(time_ + dt);
  // One liquid surface: the pressure solve's free surface (Dirichlet boundary), the velocity
  // extrapolation (valid faces follow it) and the viscosity's liquid cells read the same
  // volume-matched level set as the outputs (surfacePhi: particle-density level set minus the
  // global iso-shift that gives it the particles' volume).
  const Array3f phi = surfacePhi(true);
  if (params_.viscosity > 0) applyViscosity(dt, phi);
  // Liquid level set extended into solids (Batty et al.): cells whose centre is inside a solid
  // count as liquid, so that the free surface never appears at a solid wall.
  Array3f phi_p = phi;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i)
        if (cellSolidPhi(i, j, k) < 0) phi_p(i, j, k) = std::min(phi_p(i, j, k), float(-0.5 * grid_.dx));
  Array3<unsigned char> vu, vv, vw;
  dbgCheck("visc", u_, v_, w_, px_, pv_);
  dbgCheck("solid", solid_.u, solid_.v, solid_.w, px_, pv_);
  project(dt, &phi_p, rep, &vu, &vv, &vw);
  dbgCheck("project", u_, v_, w_, px_, pv_);
  const int layers = int(std::ceil(params_.cfl)) + 3;
  extrapolate(&u_, vu, layers);
  extrapolate(&v_, vv, layers);
  extrapolate(&w_, vw, layers);
  // faces covered by the solid carry its velocity
  for (int a = 0; a < 3; ++a) {
    Array3f& f = a == 0 ? u_ : a == 1 ? v_ : w_;
    const Array3f& wa = a == 0 ? weights_.u : a == 1 ? weights_.v : weights_.w;
    const Array3f& sa = a == 0 ? solid_.u : a == 1 ? solid_.v : solid_.w;
    for (std::size_t q = 0; q < f.a.size(); ++q)
      if (wa.a[q] <= 0.f) f.a[q] = sa.a[q];
  }
  // G2P (FLIP/PIC blend) and RK2 advection through the divergence-free field.
  const double flip = params_.flip_ratio;
  const double top = grid_.maxCorner().z();
  std::size_t o = 0;
  for (std::size_t p = 0; p < px_.size(); ++p) {
    const Eigen::Vector3d vn = sampleVel(u_, v_, w_, px_[p]);
    const Eigen::Vector3d vo = sampleVel(u_old, v_old, w_old, px_[p]);
    pv_[p] = flip * (pv_[p] + vn - vo) + (1 - flip) * vn;
    const Eigen::Vector3d mid = px_[p] + 0.5 * dt * vn;
    Eigen::Vector3d x = px_[p] + dt * sampleVel(u_, v_, w_, mid);
    if (params_.open_top && x.z() >= top) continue;  // left through the open top
    px_[o] = clampToDomain(x);
    pv_[o] = pv_[p];
    ++o;
  }
  px_.resize(o);
  pv_.resize(o);
  dbgCheck("advect", u_, v_, w_, px_, pv_);
  pushOutOfSolids(rep);
  dbgCheck("push", u_, v_, w_, px_, pv_);
  correctDensity(rep);
  dbgCheck("density", u_, v_, w_, px_, pv_);
  pushOutOfSolids(rep);
  applyDrains();
}

}  // namespace fluid
}  // namespace fiv
