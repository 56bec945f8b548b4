// Pressure projection with moving solids by the variational fractional-face-area method of
// Batty, Bertails and Bridson, "A Fast Variational Framework for Accurate Solid-Fluid Coupling"
// (SIGGRAPH 2007), with a ghost-fluid free surface (Gibou et al. 2002) for liquids. Solved by
// multigrid-preconditioned CG (multigrid.h, McAdams et al. 2010) or, as the baseline, Eigen's
// conjugate gradients with an incomplete-Cholesky preconditioner. Only std and Eigen here.
#pragma once

#include "fluid_in_video/fluid/fluid_params.h"
#include "fluid_in_video/fluid/mac_grid.h"

#include <memory>

namespace fiv {
namespace fluid {

// Open (fluid) area fraction of every face in [0, 1], from the solid's node signed distance:
// 1 - (fraction of the face square inside the solid), the 4-corner marching-squares area
// estimate of Batty et al. Faces on the domain box are walls (0), except the top with open_top.
struct FaceWeights {
  Array3f u, v, w;
};
void computeFaceWeights(const GridSpec& grid, const SolidField& solid, bool open_top, FaceWeights* weights);

// Fraction of the segment between two samples that is inside (phi < 0).
float fractionInside(float phi_a, float phi_b);
// Fraction of a unit square inside, from the corner values in cyclic order.
float fractionInside(float phi_bl, float phi_br, float phi_tr, float phi_tl);

struct PressureParams {
  double tolerance = 1e-7;   // relative residual |r|_2 / |b|_2
  int max_iterations = 2000;
  PressureSolver solver = PressureSolver::kMultigrid;
  // > 0: MGPCG starts from the workspace's last solution times this (on the cells that are fluid
  // now; e.g. the ratio of the time steps, q being p dt / (rho dx)); 0: from zero. The answer is the
  // same to the tolerance; the iterations are fewer when the pressure changes little per step.
  double warm_start = 0.0;
  bool divergence_after = true;  // PressureStats::max_divergence_after (a pass over the fluid cells); false: left 0
};

struct PressureStats {
  int unknowns = 0;
  int iterations = 0;
  double relative_residual = 0.0;
  double max_divergence_before = 0.0;  // max over fluid cells of |div(w u + (1-w) u_solid)| * dx, m/s
  double max_divergence_after = 0.0;
  double solve_ms = 0.0;      // whole call (assembly, preconditioner, iterations, velocity update)
  double assemble_ms = 0.0;   // cell labels, stencil, right-hand side and null spaces
  double iterate_ms = 0.0;    // the CG iterations alone
  double precond_ms = 0.0;    // building the preconditioner (IC factor or multigrid levels)
  double iteration_bytes = 0.0;  // MGPCG: bytes one iteration streams (V-cycle + CG vectors; the bandwidth model of fiv_fluid_bench)
  bool converged = false;
  bool multigrid = false;  // solved by MGPCG (else IC-PCG or its fallback)
  int levels = 0;          // multigrid levels
  bool fallback = false;  // MGPCG failed (IC-PCG used) or the incomplete-Cholesky factor broke down (Jacobi-PCG used)
};

// Buffers of the pressure solve (stencil, right-hand side, multigrid levels, CG vectors), kept
// between calls on the same grid so that a step allocates nothing. Copying gives a fresh one.
class PressureWorkspace {
 public:
  PressureWorkspace();
  ~PressureWorkspace();
  PressureWorkspace(const PressureWorkspace&);
  PressureWorkspace& operator=(const PressureWorkspace&);
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Makes (u, v, w) discretely divergence-free in the fluid cells, with the solid's velocity on
// the covered part of every face: sum over faces of (w u + (1-w) u_solid) . n = 0.
// liquid_phi: cell-centred liquid level set (negative inside; cells inside solids should be
// marked liquid by the caller) or nullptr for smoke (every cell with an open face is fluid).
// Faces of zero weight get the solid velocity. valid (optional, same shapes as the velocity)
// is set to 1 on faces whose velocity the projection determined. pressure (optional) receives
// q = p dt / (rho dx) per cell, in m/s (0 outside the fluid).
PressureStats projectPressure(const GridSpec& grid, const FaceWeights& weights, const SolidField& solid,
                              const Array3f* liquid_phi, bool open_top, const PressureParams& params,
                              Array3f* u, Array3f* v, Array3f* w, Array3<unsigned char>* valid_u = nullptr,
                              Array3<unsigned char>* valid_v = nullptr, Array3<unsigned char>* valid_w = nullptr,
                              Array3f* pressure = nullptr, const Array3f* target_divergence = nullptr,
                              PressureWorkspace* workspace = nullptr);
// target_divergence (optional, cells): the divergence * dx each fluid cell should end up with
// instead of 0 (used by the implicit density projection of the particles). workspace (optional):
// buffers reused from the last call (a temporary one without it).

// max over fluid cells of |div(w u + (1-w) u_solid)| * dx (m/s), fluid as in projectPressure.
double maxDivergence(const GridSpec& grid, const FaceWeights& weights, const SolidField& solid,
                     const Array3f* liquid_phi, const Array3f& u, const Array3f& v, const Array3f& w);

}  // namespace fluid
}  // namespace fiv
