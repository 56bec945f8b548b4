// Trilinear P2G weights of a block of particles, private to src/core/fluid: for each particle the
// 8 (weighted velocity, weight) pairs of its u, v and w faces and the 8 weights of its cell
// density, computed across the block (structure of arrays) so that the compiler vectorises them;
// the values are those of the per-particle splat (fluid_liquid.cpp: split, scatterPair, scatter)
// bit for bit, the adds into the grid stay in particle order with the caller.
#pragma once

#include "mac_block.h"

namespace fiv {
namespace fluid {
namespace detail {

struct SplatBlock {
  // Per particle: 1 when all four 2x2x2 blocks (u, v, w faces and the density's cells) are inside
  // their arrays (else the caller splats it the per-particle way, with the walls' folding).
  int inside[kMacBlock];
  // Index of the block's first entry in the u, v, w face arrays (nx+1 x ny x nz, ...) and the cells.
  int base[4][kMacBlock];
  // pair[c][r][b]: component c, row r = 2 dk + dj of the block, the entries (w0 v, w0, w1 v, w1)
  // for the faces at x and x + 1 of that row, as they lie in the pair array (one 4-float add).
  float pair[3][4][kMacBlock][4];
  // density[r][t][b]: row r, the weight x value of the cells at x and x + 1 (t = 0, 1).
  float density[4][2][kMacBlock];
  int cell[kMacBlock];  // the particle's cell (clamped to the grid), as cellIndexOf
};

// pos[a][b], vel[a][b]: particle b's position (world, m) and velocity; every lane is read (those
// from n on are initialised, their results unused). density_value: what one particle adds.
void splatBlock(const GridMap& g, const double (*pos)[kMacBlock], const double (*vel)[kMacBlock], float density_value,
                SplatBlock* out);

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
