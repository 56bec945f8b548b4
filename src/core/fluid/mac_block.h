// MAC-grid velocities at a block of particle positions, private to src/core/fluid: the same
// values, bit for bit, as detail::macVelocity(g, u, v, w, detail::macSample(g, p)) per position,
// with the per-axis work and the interpolation done across the block (structure of arrays), so
// that the compiler vectorises them (per particle it is scalar code).
#pragma once

#include "fluid_in_video/fluid/mac_grid.h"
#include "solver_util.h"

namespace fiv {
namespace fluid {
namespace detail {

constexpr int kMacBlock = 32;  // positions per call

// pos[a][b]: coordinate a (world, m) of position b < n <= kMacBlock; every lane is read, so all are
// initialised (those from n on give 0). fields[f]: nfields velocity fields (u, v, w face arrays of
// the grid g; a null component is not sampled and gives 0).
// out[f][a][b]: component a of field f at position b, 0 where the position is not finite (as macComponent).
void macVelocityBlock(const GridMap& g, const double (*pos)[kMacBlock], int n, const Array3f* const (*fields)[3],
                      int nfields, float (*out)[3][kMacBlock]);

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
