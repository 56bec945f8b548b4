// Multigrid-preconditioned conjugate gradients (MGPCG) for the pressure Poisson system of the
// MAC grid, after McAdams, Sifakis and Teran, "A parallel multigrid Poisson solver for fluids
// simulation on large grids" (SCA 2010). Only std and Eigen here.
//
// The fine level is the assembled variational operator itself (Batty 2007 face fractions,
// ghost-fluid free surface, compatibility shift), read as a 7-point stencil on the cell grid.
// Coarse levels are re-discretised on grids of half the resolution: a coarse cell is air
// (Dirichlet) when any of its 8 children is air, else fluid when any child is fluid, else
// solid; a coarse face's open fraction is the mean of the 4 fine faces it covers (restricted
// Batty weights). Transfers are trilinear prolongation P and full-weighting restriction
// R = P^T / 8; smoothing is red-black Gauss-Seidel, red then black before the coarse
// correction and black then red after it, and the coarsest level gets a palindromic sequence
// of sweeps, so that the V-cycle is a symmetric positive definite preconditioner for CG.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

namespace fiv {
namespace fluid {

// Cell labels of a level.
enum : unsigned char { kMgSolid = 0, kMgFluid = 1, kMgAir = 2 };

struct MultigridParams {
  int pre_smooth = 3;          // red-black sweeps before the coarse correction (the same after it); 3: 9 / 15
                               // iterations at 128^3 (bench, 2 steps) against 12 / 22 with 2, ~20 % less CG time
  int boundary_sweeps = 2;     // extra red-black sweeps on the fluid cells near air (after the interior ones before
                               // the correction, before them after it: McAdams et al.'s boundary smoothing)
  int boundary_width = 2;      // cells: fluid within this many steps of an air cell
  double air_coupling = 2.0;   // coarse fluid-air face coefficient / face weight (2: p = 0 on the face, 1: at the air centre)
  int coarsest_sweeps = 30;    // red-black sweep pairs on the coarsest level (mirrored: 2x this many sweeps)
  int min_coarse_cells = 2;    // stop coarsening when an axis would fall below this many cells
  int max_levels = 12;
};

class MultigridPreconditioner {
 public:
  // n: cells per axis (each >= 2). cell_of[r]: linear cell index (x fastest) of unknown r of A.
  // label: per cell (kMgSolid/kMgFluid/kMgAir); face weights wu (nx+1)*ny*nz, wv, ww: open
  // fraction of every face (x fastest). open_top: the +z boundary face is Dirichlet (p = 0).
  // A: the fine operator (symmetric, both triangles stored), in the ordering of cell_of.
  void build(const Eigen::Vector3i& n, const std::vector<int>& cell_of, const std::vector<unsigned char>& label,
             const std::vector<float>& wu, const std::vector<float>& wv, const std::vector<float>& ww, bool open_top,
             const Eigen::SparseMatrix<double>& A, const MultigridParams& params = MultigridParams());
  // z = M^-1 r (one V-cycle from a zero guess).
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd* z);
  int levels() const { return int(lv_.size()); }

 private:
  struct Level {
    int nx = 0, ny = 0, nz = 0;
    std::vector<double> diag;              // 0: not an unknown
    std::vector<double> ox, oy, oz;        // coupling (>= 0) of a cell with its +x/+y/+z neighbour
    std::vector<unsigned char> label;
    std::vector<float> wu, wv, ww;         // face open fractions (for building the next level)
    std::vector<double> x, b, r;
    std::vector<std::size_t> band[2];      // fluid cells near air, by colour (boundary smoothing)
    std::size_t idx(int i, int j, int k) const { return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k); }
  };
  void coarsen(const Level& f, Level* c, bool open_top, double scale) const;
  void sweep(Level& L, int colour) const;
  void bandSweep(Level& L, int colour) const;
  void findBand(Level* L) const;
  void residual(Level& L) const;
  int stencil(const Level& c, int i, int j, int k, std::size_t* q, double* w) const;
  void restrictTo(const Level& f, Level* c) const;
  void prolongAdd(const Level& c, Level* f) const;
  void vcycle(int l);

  std::vector<Level> lv_;
  std::vector<int> cell_of_;
  MultigridParams p_;
};

struct MgpcgResult {
  int iterations = 0;
  double relative_residual = 0.0;  // |b - A x|_2 / |b|_2 (recurrence)
  bool converged = false;
};
// Preconditioned CG on A x = b with M = one V-cycle; x starts at 0. Stops at
// |r|_2 <= tolerance |b|_2 (Eigen's criterion) or after max_iterations.
MgpcgResult solveMgpcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, MultigridPreconditioner& M,
                       double tolerance, int max_iterations, Eigen::VectorXd* x);

}  // namespace fluid
}  // namespace fiv
