// FluidSolver: construction, parameters, authoring, time stepping, outputs. The liquid step is in
// fluid_liquid.cpp, the smoke step in fluid_smoke.cpp, the solid boundaries in fluid_solids.cpp.
#include "fluid_in_video/fluid/fluid_solver.h"

#include "fluid_in_video/fluid/vdb_bridge.h"
#include "parallel.h"
#include "solver_util.h"

#include <cmath>
#include <limits>

namespace fiv {
namespace fluid {

using detail::kFar;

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
  updateSolid(time_);
}

std::string FluidSolver::updateParams(const FluidParams& p) {
  const std::string e = p.validate();
  if (!e.empty()) return e;
  if (p.kind != params_.kind || p.voxel_size != params_.voxel_size || p.domain_min != params_.domain_min ||
      p.domain_max != params_.domain_max || p.open_top != params_.open_top ||
      p.narrow_band_cells != params_.narrow_band_cells)
    return "kind, domain, voxel_size, open_top and narrow_band_cells cannot change on a running solver";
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
          particles_.push(p, vol.velocity);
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


Eigen::Vector3d FluidSolver::sampleVel(const Array3f& u, const Array3f& v, const Array3f& w,
                                       const Eigen::Vector3d& p) const {
  const detail::GridMap gm(grid_);
  return detail::sampleFaces(gm, u, v, w, p);
}

Eigen::Vector3d FluidSolver::velocityAt(const Eigen::Vector3d& p) const { return sampleVel(u_, v_, w_, p); }

Eigen::Vector3d FluidSolver::clampToDomain(const Eigen::Vector3d& p) const {
  const double m = 1e-3 * grid_.dx;
  const Eigen::Vector3d lo = grid_.origin.array() + m, hi = grid_.maxCorner().array() - m;
  return p.cwiseMax(lo).cwiseMin(hi);
}

double FluidSolver::maxFluidSpeed() const {
  const std::ptrdiff_t block = 4096;
  if (params_.kind == FluidKind::kLiquid) {  // max |v| = sqrt(max |v|^2)
    const std::ptrdiff_t n = std::ptrdiff_t(particles_.size());
    return std::sqrt(detail::parallelMax((n + block - 1) / block, 0.0, [&](std::ptrdiff_t b) {
      double m = 0;
      for (std::ptrdiff_t p = b * block; p < std::min(n, (b + 1) * block); ++p)
        m = std::max(m, particles_.velocity(std::size_t(p)).squaredNorm());
      return m;
    }));
  }
  double m = 0;
  for (const Array3f* a : {&u_, &v_, &w_})
    for (float x : a->a) m = std::max(m, double(std::abs(x)));
  return m * std::sqrt(3.0);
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
    total.pressure_assemble_ms += r.pressure_assemble_ms;
    total.pressure_iteration_bytes = r.pressure_iteration_bytes;
    total.pressure_unknowns = r.pressure_unknowns;
    total.pressure_levels = r.pressure_levels;
    total.max_relative_divergence = r.max_relative_divergence;
    total.max_fluid_speed = r.max_fluid_speed;
    total.max_solid_speed = std::max(total.max_solid_speed, r.max_solid_speed);
    total.particles = r.particles;
    total.particles_pushed_out += r.particles_pushed_out;
    total.converged = total.converged && r.converged;
    StepReport::Phases& a = total.phase_ms;
    const StepReport::Phases& b = r.phase_ms;
    a.solid += b.solid;
    a.sort += b.sort;
    a.p2g += b.p2g;
    a.surface += b.surface;
    a.pressure += b.pressure;
    a.extrapolate += b.extrapolate;
    a.advect += b.advect;
    a.density += b.density;
    a.rest += b.rest;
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
  rep.particles = particles_.size();
  return rep;
}

void FluidSolver::project(double dt, const Array3f* phi, StepReport* rep, Array3<unsigned char>* vu,
                          Array3<unsigned char>* vv, Array3<unsigned char>* vw) {
  PressureParams pp;
  pp.tolerance = params_.pressure_tolerance;
  pp.max_iterations = params_.pressure_max_iterations;
  pp.solver = params_.pressure_solver;
  pp.warm_start = last_dt_ > 0 ? dt / last_dt_ : 0.0;  // q = p dt / (rho dx)
  last_dt_ = dt;
  const PressureStats st = projectPressure(grid_, weights_, solid_, phi, params_.open_top, pp, &u_, &v_, &w_, vu, vv, vw,
                                           nullptr, nullptr, &pressure_ws_);
  rep->pressure_iterations_max = std::max(rep->pressure_iterations_max, st.iterations);
  rep->pressure_ms += st.solve_ms;
  rep->pressure_cg_ms += st.iterate_ms;
  rep->pressure_assemble_ms += st.assemble_ms;
  rep->pressure_iteration_bytes = st.iteration_bytes;
  rep->pressure_unknowns = st.unknowns;
  rep->pressure_levels = st.levels;
  rep->converged = rep->converged && (st.converged || st.unknowns == 0);
  double umax = 0;
  for (const Array3f* a : {&u_, &v_, &w_})
    for (float x : a->a) umax = std::max(umax, double(std::abs(x)));
  rep->max_relative_divergence = umax > 0 ? st.max_divergence_after / umax : 0.0;
}

void FluidSolver::applyDrains() {
  if (drains_.empty()) return;
  if (params_.kind == FluidKind::kLiquid) {
    std::size_t o = 0;
    for (std::size_t p = 0; p < particles_.size(); ++p) {
      bool drained = false;
      const Eigen::Vector3d x = particles_.position(p);
      for (const auto& d : drains_) drained = drained || d.shape.contains(x);
      if (drained) continue;
      particles_.copy(p, o);
      ++o;
    }
    particles_.resize(o);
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
  return double(particles_.size()) * std::pow(grid_.dx / params_.particles_per_axis, 3) +
         interior_volume_ * std::pow(grid_.dx, 3) + band_volume_offset_;
}

double FluidSolver::surfaceIsoShift() const {
  if (!ok() || params_.kind != FluidKind::kLiquid) return 0.0;
  std::vector<double> band;
  return isoShift(liquidPhiFromParticles(true), &band);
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
