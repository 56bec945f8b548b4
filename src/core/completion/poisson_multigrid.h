// Internal to fiv_core_completion: the linear solve of solvePoissonIndicator (surface_completion.h).
//
//   ScreenedPoissonSolver s;
//   s.setup(grid, sample_points, screening_weights);
//   int iterations = s.solve(b, &x, tolerance, max_iterations, &relative_residual);
//
// The operator, on a regular grid of nodes whose border is held at zero (Dirichlet):
//   (A x)_p = 6 x_p - (sum of p's six neighbours) + sum_s sw_s w_sp (w_s . x)   (interior p),
// w_s the trilinear weights of sample s on the 8 nodes of its cell. Conjugate gradients,
// preconditioned by one geometric multigrid V-cycle: coarse grids of twice the spacing, trilinear
// prolongation P and restriction P^T, coarse operators 2 L + S (the Galerkin product P^T L P of
// the 7-point Laplacian is close to twice the coarse one; P^T S P is exactly the coarse screening:
// a fine trilinear interpolant of a coarse trilinear function is that function), damped Jacobi
// before and after (the same sweeps, so the V-cycle is symmetric and CG stays valid), a sparse
// Cholesky factorisation on the coarsest grid. Loops over z-slabs run on OpenCV's thread pool.
// Keep one object for many solves: setup() reuses the memory of the previous hierarchy.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace fiv {
namespace completion {
namespace internal {

struct PoissonGrid {
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // nodes per axis
  float h = 0.f;                                   // node spacing, m
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
};

class ScreenedPoissonSolver {
 public:
  ScreenedPoissonSolver();
  ~ScreenedPoissonSolver();
  // points: the samples (each inside the grid with its whole cell); sw: their screening weights
  // (0: the sample does not screen). threads: of the grid loops (1 = serial).
  void setup(const PoissonGrid& grid, const std::vector<Eigen::Vector3f>& points, const std::vector<double>& sw,
             int threads = 1);
  // Solves A x = b on the interior nodes from the start *x (border entries of b and x must be 0).
  // Stops at |b - A x| <= tolerance |b| or after max_iterations; returns the iterations, *relative
  // gets the relative residual reached.
  int solve(const std::vector<double>& b, std::vector<double>* x, double tolerance, int max_iterations,
            double* relative);
  int levels() const;
  struct Level;  // one grid of the hierarchy (defined in the .cpp)

 private:
  void vcycle(int l);
  std::vector<std::unique_ptr<Level>> levels_;
  std::vector<double> r_, p_, ap_;  // CG vectors
  std::vector<double> diag_;         // setup scratch
  int threads_ = 1;
};

}  // namespace internal
}  // namespace completion
}  // namespace fiv
