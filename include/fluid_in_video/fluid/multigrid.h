// Multigrid-preconditioned conjugate gradients (MGPCG) for the pressure Poisson system of the
// MAC grid, after McAdams, Sifakis and Teran, "A parallel multigrid Poisson solver for fluids
// simulation on large grids" (SCA 2010). Only std and Eigen here.
//
// The system lives on the cell grid as a 7-point stencil (CellStencil: no sparse matrix is
// assembled). The fine level is that operator itself (Batty 2007 face fractions, ghost-fluid free
// surface, compatibility shift). Coarse levels are re-discretised on grids of half the resolution:
// a coarse cell is air (Dirichlet) when any of its 8 children is air, else fluid when any child is
// fluid, else solid; a coarse face's open fraction is the mean of the 4 fine faces it covers
// (restricted Batty weights). Transfers are trilinear prolongation P and full-weighting
// restriction R = P^T / 8; smoothing is red-black Gauss-Seidel, red then black before the coarse
// correction and black then red after it, and the coarsest level gets a palindromic sequence of
// sweeps, so that the V-cycle is a symmetric positive definite preconditioner for CG.
// The V-cycle runs in float (a preconditioner needs no more), CG in double. Grid loops run on
// TBB threads over rows; sums are taken per row and added in row order, so that the result
// does not depend on the number of threads.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstddef>
#include <vector>

namespace fiv {
namespace fluid {

// Cell labels of a level.
enum : unsigned char { kMgSolid = 0, kMgFluid = 1, kMgAir = 2 };

// A run of cells [i0, i1) of the grid row (j, k) that holds every unknown of that row.
struct GridRow {
  std::size_t q0;  // storage index of cell (0, j, k)
  int i0, i1, j, k;
};

// Symmetric 7-point operator on an nx x ny x nz cell grid (x fastest). Storage has a ghost margin
// of `pad` entries before the first and after the last cell (all zero), so that the 6 neighbours
// of every cell are valid memory and the loops need no boundary tests. Couplings across the
// grid's boundary are 0.
struct CellStencil {
  int nx = 0, ny = 0, nz = 0;
  std::size_t pad = 0, sy = 0, sz = 0;
  std::vector<double> diag;       // 0: not an unknown
  std::vector<float> ox, oy, oz;  // coupling (>= 0) with the +x / +y / +z neighbour; the matrix entry is -o
  std::vector<GridRow> rows;      // the rows that hold unknowns (findRows)

  // Sizes the arrays (zeroed) for n cells; keeps their memory when the size does not change.
  void resize(const Eigen::Vector3i& n);
  std::size_t size() const { return diag.size(); }
  std::size_t at(int i, int j, int k) const { return pad + std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k); }
  // Fills rows from diag (> 0 = unknown).
  void findRows();
};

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
  // A: the fine operator (rows filled). label: per cell, unpadded, x fastest (kMgSolid / kMgFluid /
  // kMgAir). wu (nx+1)*ny*nz, wv, ww: open fraction of every face (x fastest); read during build
  // only. The +z boundary face is Dirichlet where its weight is > 0 (an open top). Memory of the
  // levels is kept from one build to the next of the same size.
  void build(const CellStencil& A, const std::vector<unsigned char>& label, const float* wu, const float* wv,
             const float* ww, const MultigridParams& params = MultigridParams());
  // Compact form (tests): cell_of[r] = linear cell index (x fastest) of unknown r of the
  // symmetric matrix A (both triangles stored).
  void build(const Eigen::Vector3i& n, const std::vector<int>& cell_of, const std::vector<unsigned char>& label,
             const std::vector<float>& wu, const std::vector<float>& wv, const std::vector<float>& ww, bool open_top,
             const Eigen::SparseMatrix<double>& A, const MultigridParams& params = MultigridParams());
  // One V-cycle from a zero guess: rhs() (fine storage of A, float) -> solution().
  float* rhs() { return lv_[0].b.data(); }
  const float* solution() const { return lv_[0].x.data(); }
  void vcycle() { vcycle(0); }
  // Compact form of the V-cycle (after the compact build): z = M^-1 r.
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd* z);
  int levels() const { return int(lv_.size()); }
  // Bytes the V-cycle streams per call (every pass over a level's row cells counted once; see
  // multigrid.cpp): the bandwidth model of fiv_fluid_bench.
  double bytesPerVcycle() const;

  // One level's storage (public for the helpers in multigrid.cpp).
  struct Level {
    int nx = 0, ny = 0, nz = 0;
    std::size_t pad = 0, sy = 0, sz = 0;
    const float *ox = nullptr, *oy = nullptr, *oz = nullptr;  // couplings (level 0: the stencil's)
    std::vector<float> own_ox, own_oy, own_oz;
    std::vector<float> diag, inv_diag;     // padded; 0: not an unknown
    std::vector<float> x, b, r;            // padded
    std::vector<float> pnorm;              // padded: 1 / (sum of the prolongation weights of the cell's non-solid
                                           // coarse parents); 0 on cells that are not unknowns or on the coarsest level
    std::vector<unsigned char> label;      // unpadded
    std::vector<float> wu, wv, ww;         // face open fractions (coarse levels; level 0 reads the caller's)
    std::vector<GridRow> rows;
    std::vector<std::size_t> band[2];      // fluid cells near air, by colour (boundary smoothing), padded indices
    std::size_t unknowns = 0;
    std::size_t idx(int i, int j, int k) const { return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k); }
    std::size_t at(int i, int j, int k) const { return pad + std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k); }
  };

 private:
  void coarsen(const Level& f, const float* fwu, const float* fwv, const float* fww, Level* c, double scale) const;
  void finishLevel(Level* L) const;
  void computeProlongationNorms(Level* f, const Level& c) const;
  void sweep(Level& L, int colour) const;
  void bandSweep(Level& L, int colour) const;
  void findBand(Level* L) const;
  void residual(Level& L) const;
  void restrictTo(const Level& f, Level* c) const;
  void prolongAdd(const Level& c, Level* f) const;
  void vcycle(int l);

  std::vector<Level> lv_;
  mutable std::vector<unsigned char> flags_;  // per cell scratch of the build (distances to air, demoted cells)
  CellStencil compact_;        // the compact build's fine operator
  std::vector<int> cell_of_;   // the compact build's unknown -> cell map
  MultigridParams p_;
};

struct MgpcgResult {
  int iterations = 0;
  double relative_residual = 0.0;  // |b - A x|_2 / |b|_2 (recurrence)
  bool converged = false;
};
// Vectors of a grid CG solve (storage of the stencil), kept between solves.
struct MgpcgVectors {
  std::vector<double> r, p, Ap;
};
// Preconditioned CG on A x = b (b, x in the storage of A) with M = one V-cycle. x starts at 0, or
// with guess at *x (which must then be 0 on the cells that are not unknowns). Stops at
// |r|_2 <= tolerance |b|_2 (Eigen's criterion) or after max_iterations.
MgpcgResult solveMgpcg(const CellStencil& A, const std::vector<double>& b, MultigridPreconditioner& M,
                       double tolerance, int max_iterations, MgpcgVectors* work, std::vector<double>* x,
                       bool guess = false);

}  // namespace fluid
}  // namespace fiv
