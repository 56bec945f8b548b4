#include "fluid_in_video/fluid/fluid_solver.h"

#include "fluid_in_video/fluid/vdb_bridge.h"

#include <Eigen/Geometry>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace fiv {
namespace fluid {
namespace {

constexpr float kFar = 1e3f;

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

// Seconds of [t, t + dt) during which the emitter is on.
double emitOverlap(const Emitter& em, double t, double dt) {
  const double end = em.duration < 0 ? std::numeric_limits<double>::infinity() : em.start + em.duration;
  return std::max(0.0, std::min(t + dt, end) - std::max(t, em.start));
}

// Face sample offsets in index space: component a sits at integer index along a, half elsewhere.
inline Eigen::Vector3d faceOffset(int a) {
  Eigen::Vector3d o(0.5, 0.5, 0.5);
  o[a] = 0.0;
  return o;
}

}  // namespace

FluidSolver::FluidSolver(const FluidParams& params) : params_(params), rng_(params.seed) {
  error_ = params_.validate();
  if (!error_.empty()) return;
  grid_.n = params_.cells();
  grid_.dx = params_.voxel_size;
  grid_.origin = params_.domain_min;
  const int nx = grid_.n.x(), ny = grid_.n.y(), nz = grid_.n.z();
  u_.resize(nx + 1, ny, nz, 0.f);
  v_.resize(nx, ny + 1, nz, 0.f);
  w_.resize(nx, ny, nz + 1, 0.f);
  if (params_.kind == FluidKind::kSmoke) {
    dens_.resize(nx, ny, nz, 0.f);
    temp_.resize(nx, ny, nz, float(params_.ambient_temperature));
  }
  static_solid_.clear(grid_, kFar);
  solid_ = static_solid_;
  computeFaceWeights(grid_, solid_, params_.open_top, &weights_);
}

std::string FluidSolver::updateParams(const FluidParams& p) {
  const std::string e = p.validate();
  if (!e.empty()) return e;
  if (p.kind != params_.kind || p.voxel_size != params_.voxel_size || p.domain_min != params_.domain_min ||
      p.domain_max != params_.domain_max || p.open_top != params_.open_top)
    return "kind, domain, voxel_size and open_top cannot change on a running solver";
  params_ = p;
  return "";
}

std::string FluidSolver::addVolume(const InitialVolume& vol) {
  if (!ok()) return error_;
  std::string e = vol.shape.validate();
  if (!e.empty()) return e;
  Array3<unsigned char> inside;
  if (vol.shape.type == ShapeType::kMesh) {
    e = meshInsideCells(vol.shape.mesh, grid_, &inside);
    if (!e.empty()) return e;
  }
  const double dx = grid_.dx;
  const int n = params_.particles_per_axis;
  std::uniform_real_distribution<double> jit(-0.5, 0.5);
  std::size_t added = 0;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i) {
        const Eigen::Vector3d c = grid_.origin + dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        if (params_.kind == FluidKind::kSmoke) {
          const bool in = vol.shape.type == ShapeType::kMesh ? inside(i, j, k) != 0 : vol.shape.contains(c);
          if (in && cellSolidPhi(i, j, k) >= 0) {
            dens_(i, j, k) += float(vol.density);
            temp_(i, j, k) = float(params_.ambient_temperature + vol.temperature);
            ++added;
          }
          continue;
        }
        if (vol.shape.type == ShapeType::kMesh && !inside(i, j, k)) continue;
        for (int c3 = 0; c3 < n * n * n; ++c3) {
          Eigen::Vector3d off((c3 % n + 0.5) / n, ((c3 / n) % n + 0.5) / n, (c3 / (n * n) + 0.5) / n);
          if (params_.seed_jitter > 0)
            off += params_.seed_jitter / n * Eigen::Vector3d(jit(rng_), jit(rng_), jit(rng_));
          const Eigen::Vector3d p = grid_.origin + dx * (Eigen::Vector3d(i, j, k) + off);
          if (vol.shape.type != ShapeType::kMesh && !vol.shape.contains(p)) continue;
          if (solidPhiAt(p) < 0) continue;
          px_.push_back(p);
          pv_.push_back(vol.velocity);
          ++added;
        }
      }
  if (added == 0) return "initial volume contains no free cell of the domain";
  return "";
}

std::string FluidSolver::addEmitter(const Emitter& em) {
  if (!ok()) return error_;
  const std::string e = em.validate();
  if (!e.empty()) return e;
  const Eigen::Vector3d lo = grid_.origin, hi = grid_.maxCorner();
  if ((em.position.array() < lo.array()).any() || (em.position.array() > hi.array()).any())
    return "emitter position lies outside the fluid domain";
  Emitter c = em;
  c.direction.normalize();
  emitters_.push_back(c);
  emit_carry_.push_back(0.0);
  emitter_on_.push_back(1);
  return "";
}

std::string FluidSolver::moveEmitter(std::size_t i, const Eigen::Vector3d& position, const Eigen::Vector3d& direction) {
  if (!ok()) return error_;
  if (i >= emitters_.size())
    return "no emitter " + std::to_string(i) + " (" + std::to_string(emitters_.size()) + " emitters)";
  Emitter c = emitters_[i];
  c.position = position;
  c.direction = direction;
  const std::string e = c.validate();
  if (!e.empty()) return e;
  const Eigen::Vector3d lo = grid_.origin, hi = grid_.maxCorner();
  if ((position.array() < lo.array()).any() || (position.array() > hi.array()).any())
    return "emitter position lies outside the fluid domain";
  c.direction.normalize();
  emitters_[i] = c;
  return "";
}

std::string FluidSolver::setEmitterEnabled(std::size_t i, bool on) {
  if (!ok()) return error_;
  if (i >= emitters_.size())
    return "no emitter " + std::to_string(i) + " (" + std::to_string(emitters_.size()) + " emitters)";
  emitter_on_[i] = on ? 1 : 0;
  return "";
}

std::string FluidSolver::addDrain(const Drain& d) {
  if (!ok()) return error_;
  if (d.shape.type == ShapeType::kMesh) return "mesh drains are not supported (use a box or a sphere)";
  const std::string e = d.shape.validate();
  if (!e.empty()) return e;
  drains_.push_back(d);
  return "";
}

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

Eigen::Vector3d FluidSolver::sampleVel(const Array3f& u, const Array3f& v, const Array3f& w,
                                       const Eigen::Vector3d& p) const {
  const Eigen::Vector3d f = (p - grid_.origin) / grid_.dx;
  return {u.lerp(f.x(), f.y() - 0.5, f.z() - 0.5), v.lerp(f.x() - 0.5, f.y(), f.z() - 0.5),
          w.lerp(f.x() - 0.5, f.y() - 0.5, f.z())};
}

Eigen::Vector3d FluidSolver::velocityAt(const Eigen::Vector3d& p) const { return sampleVel(u_, v_, w_, p); }

Eigen::Vector3d FluidSolver::clampToDomain(const Eigen::Vector3d& p) const {
  const double m = 1e-3 * grid_.dx;
  const Eigen::Vector3d lo = grid_.origin.array() + m, hi = grid_.maxCorner().array() - m;
  return p.cwiseMax(lo).cwiseMin(hi);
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

double FluidSolver::maxFluidSpeed() const {
  double m = 0;
  if (params_.kind == FluidKind::kLiquid) {
    for (const auto& v : pv_) m = std::max(m, v.norm());
  } else {
    for (const Array3f* a : {&u_, &v_, &w_})
      for (float x : a->a) m = std::max(m, double(std::abs(x)));
    m *= std::sqrt(3.0);
  }
  return m;
}

StepReport FluidSolver::advanceTo(double t) {
  StepReport total;
  if (!ok()) return total;
  int count = 0;
  total.dt_min = std::numeric_limits<double>::max();
  while (time_ < t - 1e-9) {
    const double remaining = t - time_;
    // Liquids: the speed gravity can add within a step (Bridson's sqrt(g dx) bound) counts too.
    const double g = params_.kind == FluidKind::kLiquid ? params_.gravity.norm() : 0.0;
    const double speed = std::max(maxFluidSpeed() + std::sqrt(grid_.dx * g), maxSolidSpeed());
    double dt = speed > 0 ? params_.cfl * grid_.dx / speed : remaining;
    dt = std::max(dt, params_.min_substep);
    if (count >= params_.max_substeps - 1) dt = remaining;
    if (dt >= remaining) dt = remaining;
    else dt = remaining / std::ceil(remaining / dt);  // even sub-steps
    const StepReport r = step(dt);
    ++count;
    total.dt_min = std::min(total.dt_min, dt);
    total.dt_max = std::max(total.dt_max, dt);
    total.pressure_iterations_max = std::max(total.pressure_iterations_max, r.pressure_iterations_max);
    total.pressure_ms += r.pressure_ms;
    total.pressure_cg_ms += r.pressure_cg_ms;
    total.pressure_unknowns = r.pressure_unknowns;
    total.pressure_levels = r.pressure_levels;
    total.max_relative_divergence = r.max_relative_divergence;
    total.max_fluid_speed = r.max_fluid_speed;
    total.max_solid_speed = std::max(total.max_solid_speed, r.max_solid_speed);
    total.particles = r.particles;
    total.particles_pushed_out += r.particles_pushed_out;
    total.converged = total.converged && r.converged;
  }
  total.substeps = count;
  if (count == 0) total.dt_min = 0;
  return total;
}

StepReport FluidSolver::step(double dt) {
  StepReport rep;
  if (!ok() || !(dt > 0)) return rep;
  rep.substeps = 1;
  rep.dt_min = rep.dt_max = dt;
  if (params_.kind == FluidKind::kLiquid) stepLiquid(dt, &rep);
  else stepSmoke(dt, &rep);
  time_ += dt;
  rep.max_fluid_speed = maxFluidSpeed();
  rep.max_solid_speed = maxSolidSpeed();
  rep.particles = px_.size();
  return rep;
}

void FluidSolver::project(double dt, const Array3f* phi, StepReport* rep, Array3<unsigned char>* vu,
                          Array3<unsigned char>* vv, Array3<unsigned char>* vw) {
  (void)dt;
  PressureParams pp;
  pp.tolerance = params_.pressure_tolerance;
  pp.max_iterations = params_.pressure_max_iterations;
  pp.solver = params_.pressure_solver;
  const PressureStats st = projectPressure(grid_, weights_, solid_, phi, params_.open_top, pp, &u_, &v_, &w_, vu, vv, vw);
  rep->pressure_iterations_max = std::max(rep->pressure_iterations_max, st.iterations);
  rep->pressure_ms += st.solve_ms;
  rep->pressure_cg_ms += st.iterate_ms;
  rep->pressure_unknowns = st.unknowns;
  rep->pressure_levels = st.levels;
  rep->converged = rep->converged && (st.converged || st.unknowns == 0);
  double umax = 0;
  for (const Array3f* a : {&u_, &v_, &w_})
    for (float x : a->a) umax = std::max(umax, double(std::abs(x)));
  rep->max_relative_divergence = umax > 0 ? st.max_divergence_after / umax : 0.0;
}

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
                                           nullptr, nullptr, nullptr, &target);
  rep->pressure_ms += st.solve_ms;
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

void FluidSolver::applyDrains() {
  if (drains_.empty()) return;
  if (params_.kind == FluidKind::kLiquid) {
    std::size_t o = 0;
    for (std::size_t p = 0; p < px_.size(); ++p) {
      bool drained = false;
      for (const auto& d : drains_) drained = drained || d.shape.contains(px_[p]);
      if (drained) continue;
      px_[o] = px_[p];
      pv_[o] = pv_[p];
      ++o;
    }
    px_.resize(o);
    pv_.resize(o);
  } else {
    for (int k = 0; k < grid_.n.z(); ++k)
      for (int j = 0; j < grid_.n.y(); ++j)
        for (int i = 0; i < grid_.n.x(); ++i) {
          const Eigen::Vector3d c = grid_.origin + grid_.dx * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          for (const auto& d : drains_)
            if (d.shape.contains(c)) dens_(i, j, k) = 0.f;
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

// ------------------------------------------------------------------------------------------
// Outputs

VoxelGrid FluidSolver::liquidLevelSet() const {
  VoxelGrid g;
  if (!ok()) return g;
  Array3f phi = surfacePhi(true);
  redistance(grid_, &phi);
  g.origin = (grid_.origin + Eigen::Vector3d::Constant(0.5 * grid_.dx)).cast<float>();
  g.voxel_size = float(grid_.dx);
  g.dims = grid_.n;
  g.quantity = "level_set";
  g.background = float(4 * grid_.dx);
  g.data = phi.a;
  return g;
}

VoxelGrid FluidSolver::smokeDensity() const {
  VoxelGrid g;
  if (!ok()) return g;
  g.origin = (grid_.origin + Eigen::Vector3d::Constant(0.5 * grid_.dx)).cast<float>();
  g.voxel_size = float(grid_.dx);
  g.dims = grid_.n;
  g.quantity = "density";
  g.background = 0.f;
  g.data = dens_.a.empty() ? std::vector<float>(grid_.numCells(), 0.f) : dens_.a;
  return g;
}

VoxelGrid FluidSolver::smokeTemperature() const {
  VoxelGrid g = smokeDensity();
  g.quantity = "temperature";
  g.background = float(params_.ambient_temperature);
  if (!temp_.a.empty()) g.data = temp_.a;
  return g;
}

Mesh FluidSolver::liquidSurface() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return Mesh();
  return levelSetToMesh(surfacePhi(true), grid_);
}

namespace {
double levelSetVolume(const Array3f& phi, double dx) {
  double v = 0;
  for (float x : phi.a) v += std::clamp(0.5 - x / dx, 0.0, 1.0);
  return v * std::pow(dx, 3);
}
}  // namespace

double FluidSolver::liquidVolume() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  const Array3f phi = surfacePhi(true);
  double v = 0;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i)
        if (cellSolidPhi(i, j, k) >= 0) v += std::clamp(0.5 - phi(i, j, k) / grid_.dx, 0.0, 1.0);
  return v * std::pow(grid_.dx, 3);
}

double FluidSolver::rawLiquidVolume() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  return levelSetVolume(liquidPhiFromParticles(false), grid_.dx);
}

double FluidSolver::particleVolume() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  return double(px_.size()) * std::pow(grid_.dx / params_.particles_per_axis, 3);
}

double FluidSolver::surfaceIsoShift() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  return isoShift(liquidPhiFromParticles(true));
}

double FluidSolver::liquidVolumeInsideSolid(double depth) const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  // The one liquid surface (the simulation's and the outputs', with its volume-matching shift),
  // read without the mirror images across solids: the images fill the solid's first cells by
  // design and would count as a leak.
  const Array3f phi = surfacePhi(false);
  double v = 0;
  for (int k = 0; k < grid_.n.z(); ++k)
    for (int j = 0; j < grid_.n.y(); ++j)
      for (int i = 0; i < grid_.n.x(); ++i)
        if (cellSolidPhi(i, j, k) < -depth) v += std::clamp(0.5 - phi(i, j, k) / grid_.dx, 0.0, 1.0);
  return v * std::pow(grid_.dx, 3);
}

double FluidSolver::totalSmoke() const {
  double s = 0;
  for (float x : dens_.a) s += x;
  return s * std::pow(grid_.dx, 3);
}

double FluidSolver::smokeInsideSolid(double depth) const {
  double s = 0;
  for (int k = 0; k < dens_.nz; ++k)
    for (int j = 0; j < dens_.ny; ++j)
      for (int i = 0; i < dens_.nx; ++i)
        if (cellSolidPhi(i, j, k) < -depth) s += dens_(i, j, k);
  return s * std::pow(grid_.dx, 3);
}

std::string FluidSolver::writeVdb(const std::string& path) const {
  if (!ok()) return error_;
  if (params_.kind == FluidKind::kLiquid) {
    Array3f phi = surfacePhi(true);
    redistance(grid_, &phi);
    return fluid::writeVdb(path, grid_, {{"level_set", &phi}});
  }
  return fluid::writeVdb(path, grid_, {{"density", &dens_}, {"temperature", &temp_}});
}

}  // namespace fluid
}  // namespace fiv
