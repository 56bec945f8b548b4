// Parameters of the Eulerian fluid solver (paper §5): a uniform MAC grid over an axis-aligned
// box of the gravity-aligned world frame (fiv_world, z up), liquid (FLIP particles + level set)
// or smoke (density + temperature). Only std and Eigen here.
#pragma once

#include <Eigen/Core>

#include <string>

namespace fiv {
namespace fluid {

enum class FluidKind { kLiquid, kSmoke };
// Pressure solver: multigrid-preconditioned CG (McAdams et al. 2010, the default; iterations
// nearly flat in the grid size) or Eigen's incomplete-Cholesky CG (the baseline).
enum class PressureSolver { kMultigrid, kIncompleteCholesky };

struct FluidParams {
  FluidKind kind = FluidKind::kLiquid;
  Eigen::Vector3d domain_min{-1.0, -1.0, 0.0};  // m, world frame, box corner
  Eigen::Vector3d domain_max{1.0, 1.0, 2.0};    // m
  double voxel_size = 0.04;                     // m, cubic cells (the box is rounded up to whole cells)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};     // m/s^2, world frame
  bool open_top = false;                        // top face (+z) open: p = 0 there, particles leaving are deleted
  double density = 1000.0;                      // kg/m^3 (scales the reported pressure only: one-way coupling)
  double cfl = 1.0;                             // max cells travelled per sub-step (fluid and solid speeds)
  int max_substeps = 40;                        // per advanceTo() call; beyond it the step grows (logged)
  double min_substep = 1e-4;                    // s
  double pressure_tolerance = 1e-7;             // relative residual of the pressure CG (|r|_2/|b|_2)
  int pressure_max_iterations = 2000;
  PressureSolver pressure_solver = PressureSolver::kMultigrid;  // "mgpcg" | "icpcg"
  // Liquid
  double flip_ratio = 0.95;                     // 1 = pure FLIP, 0 = PIC
  double viscosity = 0.0;                       // m^2/s kinematic; > 0: implicit (backward Euler) solve
  int particles_per_axis = 2;                   // seeding: n^3 particles per cell
  double seed_jitter = 0.0;                     // fraction of the particle spacing (0 = lattice, deterministic anyway)
  double density_correction = 1.0;              // implicit density projection of the particles (Kugelstadt et al.
                                                // 2019): fraction of the over-density (above 1.05) removed per step (0 = off)
  bool density_wall_release = true;             // the density projection may move particles off the domain walls
                                                // (one-sided wall constraint; false = zero normal displacement)
  // The liquid surface (the pressure solve's free surface, velocity extrapolation, viscosity and
  // density projection, and the outputs: level set, mesh, .vdb, liquidVolume()): the particle-density
  // level set with one global iso-shift so that its volume equals the particles' volume (count x
  // (voxel_size / particles_per_axis)^3, exact); false = the unshifted level set everywhere.
  // The shift is capped at max_surface_shift cells.
  bool volume_matched_surface = true;
  double max_surface_shift = 0.25;              // cells (>= 0); dam break: |shift| <= 0.060 cells measured
  // Narrow-band FLIP (Ferstl et al. 2016): particles only in the cells within narrow_band_cells
  // cells of the liquid's surface (or of a solid), the deeper interior carried on the grid as
  // full cells; 0 = off (particles everywhere), else in [2, 16]. Set before the first step.
  int narrow_band_cells = 0;
  // Smoke
  double buoyancy_density = 0.05;               // m/s^2 per unit density (pulls down)
  double buoyancy_temperature = 0.6;            // m/s^2 per kelvin above ambient (pushes up)
  double ambient_temperature = 0.0;             // K (relative)
  double vorticity = 0.15;                      // vorticity confinement epsilon (dimensionless, x dx)
  double density_dissipation = 0.0;             // 1/s exponential decay of smoke density
  double temperature_dissipation = 0.5;         // 1/s exponential cooling
  bool maccormack = true;                       // MacCormack (clamped) advection of density/temperature
  unsigned seed = 1;                            // RNG seed (emitters, jitter): deterministic runs

  Eigen::Vector3i cells() const;  // grid resolution from the box and the voxel size
  Eigen::Vector3d gridMax() const;  // the grid's max corner: domain_max rounded up to whole cells
  std::string validate() const;   // empty when usable, else the reason
};

// Presets (also in config/{water,honey,smoke}.yaml).
FluidParams waterPreset();
FluidParams honeyPreset();
FluidParams smokePreset();

}  // namespace fluid
}  // namespace fiv
