// Eulerian fluid solver of the fluid stage (paper §5): one-way coupled to moving solids given as
// closed meshes with per-vertex velocities. Liquids: FLIP/PIC particles on a MAC grid, liquid
// level set splatted from the particles, implicit viscosity. Smoke: density and temperature with
// buoyancy, MacCormack advection and vorticity confinement. Pressure: variational moving-solid
// projection (pressure.h). Deterministic for a given input. Only std, Eigen and fiv types here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/fluid_params.h"
#include "fluid_in_video/fluid/mac_grid.h"
#include "fluid_in_video/fluid/particle_arrays.h"
#include "fluid_in_video/fluid/pressure.h"

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace fiv {
namespace fluid {

struct StepReport {
  int substeps = 0;
  double dt_min = 0.0, dt_max = 0.0;     // s
  int pressure_iterations_max = 0;       // over the sub-steps
  double pressure_ms = 0.0;              // total
  double pressure_cg_ms = 0.0;           // of which in the iterations of the velocity projection (build of the preconditioner excluded)
  double pressure_assemble_ms = 0.0;     // of which assembling the systems (labels, stencil, right-hand side, null spaces)
  double pressure_iteration_bytes = 0.0;  // bytes one MGPCG iteration of the last velocity projection streams (bandwidth model)
  int pressure_unknowns = 0;             // of the last velocity projection
  int pressure_levels = 0;               // multigrid levels (0: IC-PCG)
  double max_relative_divergence = 0.0;  // max|div u| dx / max|u| after the last projection
  double max_fluid_speed = 0.0;          // m/s
  double max_solid_speed = 0.0;          // m/s (near the solid surface)
  std::size_t particles = 0;
  std::size_t particles_pushed_out = 0;  // liquid particles found inside a solid and moved out
  bool converged = true;
  // Wall-clock ms of the liquid step's phases (summed over the sub-steps; fiv_fluid_bench --phases).
  struct Phases {
    double solid = 0, sort = 0, p2g = 0, surface = 0, pressure = 0, extrapolate = 0, advect = 0, density = 0, rest = 0;
  } phase_ms;
};

class FluidSolver {
 public:
  // Invalid params: solver has no grid (ok() false, with params.validate()'s reason).
  explicit FluidSolver(const FluidParams& params);

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const FluidParams& params() const { return params_; }
  const GridSpec& grid() const { return grid_; }
  double time() const { return time_; }

  // Live-changeable physical parameters (viscosity, flip ratio, buoyancy, vorticity, cfl,
  // gravity, tolerances, dissipation); the domain, voxel size and kind are kept. Empty on success.
  std::string updateParams(const FluidParams& params);

  // Authoring (world frame). Empty string on success, else the reason (nothing added).
  std::string addVolume(const InitialVolume& volume);
  std::string addEmitter(const Emitter& emitter);
  std::string addDrain(const Drain& drain);
  const std::vector<Emitter>& emitters() const { return emitters_; }
  void setEmittersEnabled(bool on) { emitters_enabled_ = on; }  // all emitters (on top of each one's flag)
  // Live authoring of emitter i (index in emitters()): a new position (inside the domain) and
  // direction (non-zero, normalized here), or on/off. Empty on success, else the reason (unchanged).
  std::string moveEmitter(std::size_t i, const Eigen::Vector3d& position, const Eigen::Vector3d& direction);
  std::string setEmitterEnabled(std::size_t i, bool on);
  bool emitterEnabled(std::size_t i) const { return i < emitter_on_.size() && emitter_on_[i] != 0; }

  // Solids (world frame, closed meshes). The static solid (background) is rasterized once.
  // Moving solids are key frames at simulation times; between the last two the signed distance
  // and velocity fields are blended linearly by time. An invalid mesh (empty, open, NaN, outside
  // the domain) is rejected with the reason and the last valid solid is kept.
  std::string setStaticSolid(const Mesh& mesh);
  std::string addMovingSolidKeyframe(const Mesh& mesh, double time);
  void clearMovingSolid();

  // One step of dt (no sub-steps; tests and benchmarks). Solid boundary at time() + dt.
  StepReport step(double dt);
  // Sub-steps (CFL on fluid and solid speeds) up to simulation time t.
  StepReport advanceTo(double t);

  // Outputs. Liquid level set (cell centres, m, negative inside; redistanced), smoke density and
  // temperature (cell centres), liquid surface mesh (world frame).
  VoxelGrid liquidLevelSet() const;
  VoxelGrid smokeDensity() const;
  VoxelGrid smokeTemperature() const;
  Mesh liquidSurface() const;
  // Liquid volume (m^3) of the output level set: sum of clamp(1/2 - phi/dx, 0, 1) dx^3 over the
  // cells whose centre is outside the solids. With params().volume_matched_surface it equals
  // particleVolume() unless the iso-shift hit its cap.
  double liquidVolume() const;
  // rawLiquidVolume: the same sum over all cells of the simulation's unshifted particle-density
  // level set without the solid mirror images (the old liquidVolume()); particleVolume: count x
  // (dx / particles_per_axis)^3, with a narrow band plus the interior's fill x dx^3 and the roundings
  // of fill carried into air to whole particles (so that the band's conversions keep it); surfaceIsoShift: the shift (m, positive = the surface moved
  // outwards) of the output level set now.
  double rawLiquidVolume() const;
  double particleVolume() const;
  double surfaceIsoShift() const;
  // Liquid volume in cells whose centre lies deeper than `depth` inside a solid (m^3), from the
  // liquid surface (with its iso-shift) read without the mirror images across solids.
  double liquidVolumeInsideSolid(double depth) const;
  // The liquid's particles (stored as floats: ParticleArrays); the two copies are made per call and,
  // with a narrow band, also hold the interior's cells as n^3 lattice points each (velocity: the
  // grid's), so that a surface built from them is not hollow.
  const ParticleArrays& particles() const { return particles_; }
  std::size_t particleCount() const { return particles_.size(); }
  std::vector<Eigen::Vector3d> particlePositions() const;
  std::vector<Eigen::Vector3d> particleVelocities() const;
  // Narrow band: the interior's fill per cell (the fraction of the cell's volume carried on the grid,
  // without particles; 0 outside the interior) and the number of cells it covers.
  const Array3f& interiorFill() const { return interior_; }
  std::size_t interiorCellCount() const { return interior_cells_; }
  double totalSmoke() const;  // sum of density * dx^3
  double smokeInsideSolid(double depth) const;

  // Fields for tests and tools.
  const Array3f& u() const { return u_; }
  const Array3f& v() const { return v_; }
  const Array3f& w() const { return w_; }
  const Array3f& density() const { return dens_; }
  const SolidField& solid() const { return solid_; }
  const FaceWeights& faceWeights() const { return weights_; }
  Array3f rawLiquidPhi() const { return liquidPhiFromParticles(false); }
  double solidPhiAt(const Eigen::Vector3d& p) const;
  Eigen::Vector3d velocityAt(const Eigen::Vector3d& p) const;
  // .vdb export of the level set / density (and temperature); empty on success.
  std::string writeVdb(const std::string& path) const;

 private:
  void stepLiquid(double dt, StepReport* rep);
  void stepSmoke(double dt, StepReport* rep);
  void updateSolid(double t);
  // Particles sorted by cell, grouped in slabs of kSlabCells cells along y or z (the longer)
  // (scratch_.slab_start), so that the passes stream through memory and slabs two apart can be
  // splatted at the same time.
  void sortParticles();
  // P2G of the velocity (trilinear, faces marked where some weight arrived) and the particle
  // density with the mirror images across solids, in one pass over the sorted particles.
  void particlesToGrid();
  // Particle density splatted to the cells (1 = full), mirrored at walls, and (images, optional)
  // the density of the particles' mirror images across nearby solid surfaces. Any particle order:
  // two halves of the particles are splatted at once, the second into tmp_plain / tmp_images,
  // and added in that order (the same sums on any number of threads).
  void particleDensity(Array3f* plain, Array3f* images, Array3f* tmp_plain, Array3f* tmp_images) const;
  // phi = (1/2 - rho) dx / 0.75 (zero crossing unbiased for flat surfaces).
  void densityToPhi(Array3f* rho) const;
  Array3f liquidPhiFromParticles(bool mirror_solids = true) const;
  // The liquid surface (simulation and outputs): liquidPhiFromParticles(mirror_solids) minus the volume-matching iso-shift
  // (computed on the mirrored level set over the cells outside solids), *shift set when given.
  Array3f surfacePhi(bool mirror_solids, double* shift = nullptr) const;
  double isoShift(const Array3f& raw_phi, std::vector<double>* band) const;
  // Moves the particles by the density projection and pushes them out of solids; false when
  // nothing was to be corrected (nothing moved).
  bool correctDensity(StepReport* rep);
  // G2P, RK2 advection, push-out of solids and the density splat of the moved particles (into
  // scratch_.rho and scratch_.rho_images), in one pass over kDensityChunks chunks of particles.
  void advectParticles(double dt, StepReport* rep);
  // Narrow band (narrow_band.cpp). interiorDensity: the density the interior's fill splats as n^3
  // lattice particles per full cell (folded at the walls, as the particles' splat), into *out (t1, t2: scratch).
  // The band's grid passes run over the slabs near the fill only (interior_z_), zero elsewhere.
  // interiorToGrid: the interior's P2G weights per face and its velocity, the last step's field
  // advected semi-Lagrangian over dt (scratch_.nb_w, nb_u, nb_rho); particlesToGrid adds them.
  // updateInterior: after the advection, the fill advected in flux form with the projected velocity,
  // then the particles in the cells deeper than the band below the merged surface turned into fill
  // and the fill outside them into particles (scratch_.rho updated; the volume is kept).
  void interiorDensity(Array3f* out, Array3f* t1, Array3f* t2) const;
  void interiorToGrid(double dt);
  // The fill moved in flux form (donor cell) through the faces' open fractions by the face field
  // vel x scale (cells): what leaves a cell enters its neighbour, so its sum is kept; a cell's
  // outflow is scaled down to its fill where its faces' Courant numbers add up above 1.
  void advectFill(const Array3f* const vel[3], double scale);
  void updateInterior(double dt);
  bool bandActive() const { return params_.narrow_band_cells > 0 && interior_cells_ > 0; }
  void emitLiquid(double dt);
  void emitSmoke(double dt);
  void applyDrains();
  void applyViscosity(double dt, const Array3f& phi);
  void pushOutOfSolids(StepReport* rep);
  void project(double dt, const Array3f* phi, StepReport* rep, Array3<unsigned char>* vu, Array3<unsigned char>* vv,
               Array3<unsigned char>* vw);
  double maxSolidSpeed() const;
  double maxFluidSpeed() const;
  Eigen::Vector3d sampleVel(const Array3f& u, const Array3f& v, const Array3f& w, const Eigen::Vector3d& p) const;
  Eigen::Vector3d clampToDomain(const Eigen::Vector3d& p) const;
  float cellSolidPhi(int i, int j, int k) const { return cell_phi_(i, j, k); }

  FluidParams params_;
  std::string error_;
  GridSpec grid_;
  double time_ = 0.0;
  Array3f u_, v_, w_;
  Array3f dens_, temp_;
  ParticleArrays particles_;
  SolidField static_solid_, solid_;
  struct Key {
    double time;
    SolidField field;
  };
  std::vector<Key> keys_;  // at most two: the previous and the latest key frame
  FaceWeights weights_;
  std::vector<Emitter> emitters_;
  std::vector<double> emit_carry_;
  std::vector<unsigned char> emitter_on_;  // per emitter, 1 = emitting
  std::vector<Drain> drains_;
  bool emitters_enabled_ = true;
  PressureWorkspace pressure_ws_;  // buffers of the velocity projection, kept between steps (its last pressure: the warm start)
  PressureWorkspace density_ws_;   // the same for the particles' density projection
  double last_dt_ = 0.0;           // of the last velocity projection (scales its warm start)
  // Solid of the last updateSolid (recomputed when one of these changes) and, per cell, the mean
  // and the minimum of its 8 node distances.
  std::uint64_t solid_version_ = 1;
  struct {
    std::uint64_t version;
    const SolidField *a, *b;
    double alpha;
  } solid_cache_{0, nullptr, nullptr, 0.0};
  Array3f cell_phi_, cell_phi_min_;
  // Buffers of the liquid step, kept between steps (a step allocates nothing once they are sized).
  struct Scratch {
    ParticleArrays sorted;                      // sort target
    std::vector<std::uint32_t> key;             // per particle: cell key in slab order
    std::vector<std::uint32_t> count;           // per sort chunk and key
    std::vector<std::size_t> slab_start;        // first particle of each slab, and the end
    std::vector<unsigned char> gone;            // per particle: left through the open top
    Array3f u_old, v_old, w_old;                // velocity before the forces
    Array3f u_acc, v_acc, w_acc;                // velocity the forces added (gravity less the pressure's hold)
    std::vector<float> p2g[3];                  // P2G per face of u, v, w: weighted velocity sum and weight sum side by side
    Array3<unsigned char> mu, mv, mw, next;     // faces with a value (P2G, projection), extrapolation front
    Array3f rho, rho_images, phi, phi_p, target, du, dv, dw;
    std::vector<double> band;                   // cells near the surface (iso-shift)
    std::vector<std::size_t> offsets;           // sort: per key block
    Array3f rho2, images2;                      // second half of an output's density splat
    std::vector<Array3f> rho_chunk, images_chunk;  // per particle chunk of the advection pass
    int slab_axis = 0;
    std::vector<double> sums;                   // per-block partial sums
    std::vector<std::vector<std::size_t>> front, front_next;  // extrapolation: faces filled by the last layer, per plane
    Array3f nb_w[3], nb_u[3], nb_c[3], nb_rho, nb_t1, nb_t2, nb_t3;  // narrow band: the interior's face weights, velocity, fluxes, density
    Array3<unsigned char> nb_deep, nb_liquid;        // narrow band: the cells deeper than the band, the liquid's cells
    std::vector<std::size_t> nb_slab_cells;          // narrow band: cells with fill per slab
  } scratch_;
  Array3f interior_;                  // narrow band: the interior's fill (empty until the first step)
  std::size_t interior_cells_ = 0;    // cells with fill
  double interior_volume_ = 0.0;      // sum of the fill (cells)
  int interior_z_[2] = {0, 0};        // the slabs [z0, z1) that hold fill
  void countInterior();               // interior_cells_, interior_volume_, interior_z_ from interior_
  double band_volume_offset_ = 0.0;   // m^3: the roundings of fill left in air to whole particles (particleVolume())
  SolidField still_;  // zero solid velocity (the density projection moves particles, not the solid)
  std::mt19937 rng_;
};

}  // namespace fluid
}  // namespace fiv
