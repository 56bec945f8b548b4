#include "splat_block.h"

#include <algorithm>

namespace fiv {
namespace fluid {
namespace detail {

// Also built for AVX2 (chosen at run time); no FMA in either clone, so both give the scalar sums.
__attribute__((target_clones("avx2", "default")))
void splatBlock(const GridMap& g, const double (*pos)[kMacBlock], const double (*vel)[kMacBlock], float density_value,
                SplatBlock* out) {
  // Per axis: the face sample (offset 0) and the cell sample (offset 1/2): corner and the weights
  // of its two neighbours, as split() and float(1 - f), float(f).
  int i0[3][kMacBlock], ih[3][kMacBlock];
  float lo0[3][kMacBlock], hi0[3][kMacBlock], loh[3][kMacBlock], hih[3][kMacBlock];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < kMacBlock; ++b) {
      const double x = (pos[a][b] - g.origin[a]) * g.inv, xh = x - 0.5;
      const int t = int(x), th = int(xh);
      const int i = t - (x < double(t)), j = th - (xh < double(th));  // floorInt
      const double f = x - i, fh = xh - j;
      i0[a][b] = i;
      ih[a][b] = j;
      lo0[a][b] = float(1 - f);
      hi0[a][b] = float(f);
      loh[a][b] = float(1 - fh);
      hih[a][b] = float(fh);
    }
  const int nx = g.n.x(), ny = g.n.y(), nz = g.n.z();
  for (int b = 0; b < kMacBlock; ++b) {
    const bool cells = (ih[0][b] >= 0) & (ih[1][b] >= 0) & (ih[2][b] >= 0) & (ih[0][b] + 1 < nx) & (ih[1][b] + 1 < ny) &
                       (ih[2][b] + 1 < nz);  // (then i0 >= 0 too)
    out->inside[b] = cells & (i0[0][b] < nx) & (i0[1][b] < ny) & (i0[2][b] < nz);
    out->base[0][b] = i0[0][b] + (nx + 1) * (ih[1][b] + ny * ih[2][b]);
    out->base[1][b] = ih[0][b] + nx * (i0[1][b] + (ny + 1) * ih[2][b]);
    out->base[2][b] = ih[0][b] + nx * (ih[1][b] + ny * i0[2][b]);
    out->base[3][b] = ih[0][b] + nx * (ih[1][b] + ny * ih[2][b]);
    out->cell[b] = std::clamp(i0[0][b], 0, nx - 1) + nx * (std::clamp(i0[1][b], 0, ny - 1) + ny * std::clamp(i0[2][b], 0, nz - 1));
  }
  for (int c = 0; c < 3; ++c) {
    const float* wx[2] = {c == 0 ? lo0[0] : loh[0], c == 0 ? hi0[0] : hih[0]};
    const float* wy[2] = {c == 1 ? lo0[1] : loh[1], c == 1 ? hi0[1] : hih[1]};
    const float* wz[2] = {c == 2 ? lo0[2] : loh[2], c == 2 ? hi0[2] : hih[2]};
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj) {
        float(*o)[4] = out->pair[c][2 * dk + dj];
        for (int b = 0; b < kMacBlock; ++b) {
          const float v = float(vel[c][b]);
          const float wzy = wz[dk][b] * wy[dj][b], w0 = wzy * wx[0][b], w1 = wzy * wx[1][b];
          o[b][0] = w0 * v;
          o[b][1] = w0;
          o[b][2] = w1 * v;
          o[b][3] = w1;
        }
      }
  }
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj) {
      float(*o)[kMacBlock] = out->density[2 * dk + dj];
      const float *wz = dk ? hih[2] : loh[2], *wy = dj ? hih[1] : loh[1];
      for (int b = 0; b < kMacBlock; ++b) {
        const float wzy = wz[b] * wy[b];
        o[0][b] = wzy * loh[0][b] * density_value;
        o[1][b] = wzy * hih[0][b] * density_value;
      }
    }
}

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
