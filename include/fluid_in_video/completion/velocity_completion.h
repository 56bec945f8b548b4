// Velocity completion (paper §4.2): velocities for every vertex of a closed mesh from the
// velocities measured on some of its vertices, by minimising the rigidity cost
//   C(v) = sum over edges (a,b) of ( d_ab^T (v_b - v_a) )^2,   d_ab = unit edge direction,
// plus a weak regulariser  lambda * sum_edges |(v_b - v_a) - (g_b - g_a)|^2  (a uniform Laplacian
// of the deviation from g, the least-squares rigid motion of the component's measured
// vertices, so that rigid fields cost nothing), with the measured
// vertices as hard constraints (eliminated from the system). Solved per call by
// conjugate gradients, preconditioned by the inverses of the 3x3 diagonal blocks (the default
// below 100k unknowns, where it is fastest) or by one V-cycle of our smoothed-aggregation algebraic
// multigrid (rigid-motion near-null space, symmetric Gauss-Seidel; iterations nearly flat in the
// mesh size; the default from there), or by Jacobi or incomplete Cholesky, or solved directly
// (Eigen SimplicialLDLT, for comparison; SuiteSparse CHOLMOD was measured slower, docs/completion.md);
// warm-started from the
// fallback velocities, else from the rigid fit. ROS-free.
//
// Why a regulariser: the rigidity cost alone has a null space beyond the rigid motions (a vertex
// may rotate about an edge through two measured neighbours; a flat region can flex
// out of plane), so the system is singular on many real meshes. The weakest fix that keeps rigid
// motions exact is that Laplacian of the deviation from the rigid fit, with a weight far below
// the rigidity weight (the rigidity blocks d d^T have unit scale). Its measured effect is in docs/completion.md.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <string>
#include <vector>

namespace fiv {
namespace completion {

// How the linear system is solved (docs/completion.md, "Velocity completion", has the timings).
enum class VelocitySolver {
  kAuto,         // default: kBlockJacobiCg below amg_min_unknowns, kMultigridCg from there (measured crossover)
  kMultigridCg,  // CG + smoothed-aggregation AMG V-cycle (iterations flat; pays a setup)
  kJacobiCg,     // CG + diagonal preconditioner (the first version; iterations ~ sqrt(n))
  kIncompleteCholeskyCg,  // CG + Eigen IncompleteCholesky
  kDirect,       // Eigen SimplicialLDLT (AMD ordering): no iterations; comparison line
  kBlockJacobiCg,  // CG on 3x3 block rows + the inverses of the diagonal blocks
};

struct VelocityCompletionParams {
  double laplacian_weight = 1e-2;   // dimensionless, relative to the unit-scale rigidity term
  double tolerance = 1e-6;          // relative residual |r|/|b| at which CG stops
  int max_iterations = 2000;        // CG iterations per component (per call: all components at once)
  VelocitySolver solver = VelocitySolver::kAuto;
  // kAuto: from this many scalar unknowns (3 per free vertex) the multigrid solve is used
  // (measured crossover with block Jacobi near 100k; docs/completion.md).
  int amg_min_unknowns = 100000;
  bool incomplete_cholesky = false; // kept for old callers: true selects kIncompleteCholeskyCg
  // Multigrid (kMultigridCg) only:
  int amg_coarse_size = 600;        // unknowns (scalars) at which coarsening stops (direct solve there)
  int amg_max_levels = 12;          // levels, finest included
  double amg_strength = 0.08;       // strength-of-connection threshold (dimensionless, 0..1)
  int amg_smoothing_sweeps = 1;     // Gauss-Seidel sweeps before (forward) and after (backward)
  int amg_aggressive_levels = 1;    // levels (from the finest) coarsened twice as hard (aggregates of aggregates):
                                    // more but cheaper cycles, less CPU in all (docs/completion.md)
  int amg_smoothed_levels = 12;     // levels (from the finest) with a smoothed prolongator; coarser ones: plain aggregation
  bool amg_rigid_rotations = true;  // near-null space: translations + rotations (else translations only)
  std::string validate() const;     // empty when usable
};

struct VelocityCompletionResult {
  std::vector<Eigen::Vector3f> velocities;  // one per vertex, m/s (measured ones copied)
  int components = 0;                       // connected components of the mesh
  int components_without_measurement = 0;   // those given the fallback (or zero)
  bool used_fallback = false;               // a fallback vector was given and used for them
  int iterations = 0;                       // CG iterations (0 for kDirect)
  double residual = 0.0;                    // relative residual |b - Hx| / |b| reached
  int unknowns = 0;                         // scalar unknowns of the system (3 per free vertex)
  int amg_levels = 0;                       // multigrid levels built (kMultigridCg)
  double amg_operator_complexity = 0.0;     // sum of nnz over levels / nnz of the finest
  double ms_setup = 0.0;                    // assembly + preconditioner / factorisation, ms
  double ms_solve = 0.0;                    // iterations (or triangular solves), ms
  bool converged = true;
  std::string error;                        // empty on success; else why nothing was solved
};

// mesh: positions and triangles (other attributes ignored). measured[i] != 0 marks vertex i as
// measured with velocity measured_velocities[i] (both arrays one per vertex). fallback: one per
// vertex or empty; used as the velocity of components with no measured vertex (else zero) and as
// the CG start. Degenerate input (size mismatch, non-finite measured velocity) returns an error
// and zero velocities; never throws.
VelocityCompletionResult completeVelocities(const Mesh& mesh, const std::vector<std::uint8_t>& measured,
                                            const std::vector<Eigen::Vector3f>& measured_velocities,
                                            const std::vector<Eigen::Vector3f>& fallback,
                                            const VelocityCompletionParams& params = VelocityCompletionParams());

}  // namespace completion
}  // namespace fiv
