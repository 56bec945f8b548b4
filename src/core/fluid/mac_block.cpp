#include "mac_block.h"

#include <algorithm>

namespace fiv {
namespace fluid {
namespace detail {

namespace {

// Per-axis samples of the block (axisSample's corner, step and fraction).
struct AxisBlock {
  int i[kMacBlock], next[kMacBlock];
  float f[kMacBlock];
};

}  // namespace

// Also built for AVX2 (chosen at run time): 8 floats a vector and hardware gathers. No FMA in
// either clone, so both give the scalar code's sums.
__attribute__((target_clones("avx2", "default")))
void macVelocityBlock(const GridMap& g, const double (*pos)[kMacBlock], int n, const Array3f* const (*fields)[3],
                      int nfields, float (*out)[3][kMacBlock]) {
  double f[3][kMacBlock];
  int ok[kMacBlock];
  // Every lane of the block is computed (fixed trip counts vectorise); lanes from n on give 0.
  for (int b = 0; b < kMacBlock; ++b) {
    const double x = (pos[0][b] - g.origin.x()) * g.inv, y = (pos[1][b] - g.origin.y()) * g.inv,
                 z = (pos[2][b] - g.origin.z()) * g.inv;
    const bool finite = (b < n) & (x - x == 0) & (y - y == 0) & (z - z == 0);
    ok[b] = finite;
    f[0][b] = finite ? x : 0.0;  // a non-finite position samples 0 (the corner index stays in range)
    f[1][b] = finite ? y : 0.0;
    f[2][b] = finite ? z : 0.0;
  }
  AxisBlock face[3], cell[3];
  const auto axis = [](const double* in, double offset, int m, AxisBlock* s) {
    const double hi = double(m - 1);
    const int top = m - 2 < 0 ? 0 : m - 2;
    for (int b = 0; b < kMacBlock; ++b) {
      const double v = std::clamp(in[b] - offset, 0.0, hi);
      const int i = std::min(int(v), top);
      s->i[b] = i;
      s->next[b] = std::min(i + 1, m - 1) - i;
      s->f[b] = float(v - i);
    }
  };
  for (int a = 0; a < 3; ++a) {
    axis(f[a], 0.0, g.n[a] + 1, &face[a]);
    axis(f[a], 0.5, g.n[a], &cell[a]);
  }
  for (int c = 0; c < 3; ++c) {
    const AxisBlock& X = c == 0 ? face[0] : cell[0];
    const AxisBlock& Y = c == 1 ? face[1] : cell[1];
    const AxisBlock& Z = c == 2 ? face[2] : cell[2];
    const int sy = g.n.x() + (c == 0), sz = sy * (g.n.y() + (c == 1));  // the face array's strides
    int q[kMacBlock], dx[kMacBlock], dy[kMacBlock], dz[kMacBlock];
    for (int b = 0; b < kMacBlock; ++b) {
      q[b] = X.i[b] + sy * Y.i[b] + sz * Z.i[b];
      dx[b] = X.next[b];
      dy[b] = sy * Y.next[b];
      dz[b] = sz * Z.next[b];
    }
    const float *xs = X.f, *ys = Y.f, *zs = Z.f;
    for (int k = 0; k < nfields; ++k) {
      float* o = out[k][c];
      if (!fields[k][c]) {
        std::fill(o, o + kMacBlock, 0.f);
        continue;
      }
      const float* __restrict s = fields[k][c]->a.data();
      float v[kMacBlock];
      for (int b = 0; b < kMacBlock; ++b) {
        const float xf = xs[b], yf = ys[b], zf = zs[b];
        const int i = q[b], x1 = dx[b], y1 = dy[b], z1 = dz[b];
        const float c00 = s[i] * (1 - xf) + s[i + x1] * xf, c10 = s[i + y1] * (1 - xf) + s[i + y1 + x1] * xf;
        const float c01 = s[i + z1] * (1 - xf) + s[i + z1 + x1] * xf,
                    c11 = s[i + z1 + y1] * (1 - xf) + s[i + z1 + y1 + x1] * xf;
        v[b] = (c00 * (1 - yf) + c10 * yf) * (1 - zf) + (c01 * (1 - yf) + c11 * yf) * zf;
      }
      for (int b = 0; b < kMacBlock; ++b) o[b] = ok[b] ? v[b] : 0.f;
    }
  }
}

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
