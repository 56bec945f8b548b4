// The liquid surface the user sees, from the FLIP particles, with anisotropic kernels (Yu & Turk
// 2010, "Reconstructing surfaces of particle-based fluids using anisotropic kernels"): each
// particle near the surface spreads its volume over an ellipsoid aligned with the principal axes
// of its neighbourhood (long along the surface, a sheet or a jet; as thick as the bulk's kernel
// across), so that a pool is smooth and flat without the simulation cell's facets and thin sheets
// and jets stay whole with their volume. The iso-surface of the summed volume fraction (0.5: a
// flat bulk's surface is unbiased) becomes a signed distance on a grid finer than the
// simulation's (OpenVDB fogToSdf), and a mesh (OpenVDB volumeToMesh). Particles with few
// neighbours (spray) are drawn as drops of at least a voxel's radius, so that the grid resolves
// them. Only std, Eigen and fiv types here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/fluid/fluid_solver.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace fiv {
namespace fluid {

struct ParticleSurfaceParams {
  double voxel_size = 0.02;        // m, cell of the output level set (the default simulation cell is 0.04)
  double neighbour_radius = 2.5;   // particle spacings: neighbourhood of the covariance (weights 1 - (d/r)^3)
  double kernel_radius = 1.5;      // particle spacings: a kernel's support across its thinnest axis (the bulk's)
  double max_stretch = 4.0;        // >= 1: longest / shortest axis of a kernel (along a surface, sheet or jet)
  double smoothing = 0.0;          // 0..1: how far a surface particle's kernel moves to its neighbours' weighted
                                   // mean (Yu & Turk's Laplacian smoothing; > 0 pulls surfaces inwards)
  double interior_fill = 0.9;      // a particle whose 3 x 3 x 3 spacings around hold this share of a lattice's 27
                                   // particles is interior: a round kernel, no covariance (the surface does not
                                   // depend on it)
  int spray_neighbours = 6;        // fewer neighbours within neighbour_radius (a lattice: 64; a sheet one particle
                                   // thick: 20; a jet in single file: 4): spray, drawn as a drop
  double droplet_radius = 0.02;    // m, a drop's radius (at least about a voxel, so that the grid resolves it)
  double iso_value = 0.5;          // volume fraction on the surface
  double band_voxels = 3.0;        // the level set is clamped to +- this many voxels
  bool volume_matched = false;     // one shift of the kernels' surface (within a voxel) so that it holds their
                                   // particles' volume (count x spacing^3)
  // Domain faces (x-, x+, y-, y+, z-, z+) the particles are mirrored across (walls and floor of the
  // simulation, so the surface meets them square instead of curling away); the top stays open.
  std::array<bool, 6> mirror_faces{{true, true, true, true, true, false}};
  std::string validate() const;    // empty when usable, else the reason
};

// What particleLevelSet did (for tools and tests).
struct ParticleSurfaceStats {
  std::size_t particles = 0, mirror_images = 0;
  std::size_t interior = 0, surface = 0, drops = 0;  // kernels: round interior, anisotropic surface; drops (spray)
  double iso_shift = 0.0;                            // m, the volume-matching shift (positive = outwards)
  double kernels_ms = 0, splat_ms = 0, sdf_ms = 0, total_ms = 0;  // wall time of the phases, for profiling
};

// Signed distance (m, negative inside, quantity "level_set", background +band) on cell centres
// covering the box [domain_min, domain_max] (rounded up to whole voxels), frame of the positions.
// particle_spacing: the particles' rest spacing (m; the solver's voxel_size / particles_per_axis).
// No particles: all air. Returns an empty grid with *error on invalid params or input.
VoxelGrid particleLevelSet(const std::vector<Eigen::Vector3d>& positions, double particle_spacing,
                           const Eigen::Vector3d& domain_min, const Eigen::Vector3d& domain_max,
                           const ParticleSurfaceParams& params, std::string* error = nullptr,
                           ParticleSurfaceStats* stats = nullptr);

// The liquid surface of a liquid solver's particles over its domain (spacing voxel_size /
// particles_per_axis; an open top is not mirrored): what the compositor renders.
VoxelGrid liquidSurfaceLevelSet(const FluidSolver& solver, const ParticleSurfaceParams& params, std::string* error = nullptr,
                                ParticleSurfaceStats* stats = nullptr);

// Zero iso-surface of a level set grid (OpenVDB volumeToMesh, quads split), outward oriented, with
// vertex normals, in the grid's frame. Empty when the grid has no liquid.
Mesh levelSetSurface(const VoxelGrid& level_set);

}  // namespace fluid
}  // namespace fiv
