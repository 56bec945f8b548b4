// Helpers shared by the fluid solver's translation units (fluid_solver.cpp, fluid_liquid.cpp,
// fluid_smoke.cpp, fluid_solids.cpp); private to src/core/fluid.
#pragma once

#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/mac_grid.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fiv {
namespace fluid {
namespace detail {

// The particle passes call these per particle: inlined whatever the compiler's estimate.
#define FIV_INLINE inline __attribute__((always_inline))

constexpr float kFar = 1e3f;  // signed distance (m) of "no solid"

// Seconds of [t, t + dt) during which the emitter is on.
inline double emitOverlap(const Emitter& em, double t, double dt) {
  const double end = em.duration < 0 ? std::numeric_limits<double>::infinity() : em.start + em.duration;
  return std::max(0.0, std::min(t + dt, end) - std::max(t, em.start));
}

// Face sample offsets in index space: component a sits at integer index along a, half elsewhere.
inline Eigen::Vector3d faceOffset(int a) {
  Eigen::Vector3d o(0.5, 0.5, 0.5);
  o[a] = 0.0;
  return o;
}

// floor of a double as an int (|x| < 2^31). std::floor is a libm call on the baseline x86-64 target
// (no SSE4.1 round): ~15 of them per particle and step were a third of the advection pass.
FIV_INLINE int floorInt(double x) {
  const int i = int(x);
  return i - (x < double(i));
}

// The grid as the per-particle helpers below need it, with the inverse cell size at hand (a local
// copy in each pass: no division per particle, no aliasing with what the pass writes).
struct GridMap {
  Eigen::Vector3d origin, lo, hi;  // lo / hi: the box shrunk by a thousandth of a cell
  double dx, inv;
  Eigen::Vector3i n;
  explicit GridMap(const GridSpec& g)
      : origin(g.origin), lo(g.origin.array() + 1e-3 * g.dx), hi(g.maxCorner().array() - 1e-3 * g.dx), dx(g.dx),
        inv(1.0 / g.dx), n(g.n) {}
};

// Trilinear interpolation at index coordinates exactly as Array3::lerp computes it (clamped to the
// array, the same formula), split into finding the corner and weighing, so that several arrays of
// one shape share the first part and the whole is inlined into the particle passes.
struct Trilinear {
  std::size_t q = 0, sx = 0, sy = 0, sz = 0;  // corner (i, j, k) and the offsets of its +x/+y/+z neighbours (0 at the top)
  double x = 0, y = 0, z = 0;
};
template <typename T>
FIV_INLINE Trilinear trilinearAt(const Array3<T>& a, double fi, double fj, double fk) {
  Trilinear t;
  if (!(std::isfinite(fi) && std::isfinite(fj) && std::isfinite(fk))) {  // lerp returns 0: no weight anywhere
    t.x = t.y = t.z = std::numeric_limits<double>::quiet_NaN();
    return t;
  }
  fi = std::clamp(fi, 0.0, double(a.nx - 1));
  fj = std::clamp(fj, 0.0, double(a.ny - 1));
  fk = std::clamp(fk, 0.0, double(a.nz - 1));
  const int i = std::min(int(fi), a.nx - 2 < 0 ? 0 : a.nx - 2), j = std::min(int(fj), a.ny - 2 < 0 ? 0 : a.ny - 2),
            k = std::min(int(fk), a.nz - 2 < 0 ? 0 : a.nz - 2);
  t.q = a.idx(i, j, k);
  t.sx = std::size_t(std::min(i + 1, a.nx - 1) - i);
  t.sy = std::size_t(std::min(j + 1, a.ny - 1) - j) * std::size_t(a.nx);
  t.sz = std::size_t(std::min(k + 1, a.nz - 1) - k) * std::size_t(a.nx) * std::size_t(a.ny);
  t.x = fi - i;
  t.y = fj - j;
  t.z = fk - k;
  return t;
}
template <typename T>
FIV_INLINE T trilinear(const Array3<T>& a, const Trilinear& t) {
  if (std::isnan(t.x)) return T(0);
  const T* s = a.a.data() + t.q;
  const double x = t.x, y = t.y, z = t.z;
  const double c00 = s[0] * (1 - x) + s[t.sx] * x, c10 = s[t.sy] * (1 - x) + s[t.sy + t.sx] * x;
  const double c01 = s[t.sz] * (1 - x) + s[t.sz + t.sx] * x, c11 = s[t.sz + t.sy] * (1 - x) + s[t.sz + t.sy + t.sx] * x;
  return T((c00 * (1 - y) + c10 * y) * (1 - z) + (c01 * (1 - y) + c11 * y) * z);
}

// Face velocity at world position p (each component at its face offset), as FluidSolver::sampleVel.
FIV_INLINE Eigen::Vector3d sampleFaces(const GridMap& g, const Array3f& u, const Array3f& v, const Array3f& w,
                                   const Eigen::Vector3d& p) {
  const Eigen::Vector3d f = (p - g.origin) * g.inv;
  return {trilinear(u, trilinearAt(u, f.x(), f.y() - 0.5, f.z() - 0.5)),
          trilinear(v, trilinearAt(v, f.x() - 0.5, f.y(), f.z() - 0.5)),
          trilinear(w, trilinearAt(w, f.x() - 0.5, f.y() - 0.5, f.z()))};
}

// Solid signed distance at world position p from the node array (FluidSolver::solidPhiAt).
FIV_INLINE double solidPhi(const GridMap& g, const Array3f& node_phi, const Eigen::Vector3d& p) {
  const Eigen::Vector3d f = (p - g.origin) * g.inv;
  return trilinear(node_phi, trilinearAt(node_phi, f.x(), f.y(), f.z()));
}

// Linear index of the cell holding p (clamped to the grid): its 8 corners are the nodes that
// solidPhi(p) interpolates, so a bound on them bounds the interpolated distance.
FIV_INLINE std::size_t cellIndexOf(const GridMap& g, const Eigen::Vector3d& p) {
  const int i = std::clamp(floorInt((p.x() - g.origin.x()) * g.inv), 0, g.n.x() - 1),
            j = std::clamp(floorInt((p.y() - g.origin.y()) * g.inv), 0, g.n.y() - 1),
            k = std::clamp(floorInt((p.z() - g.origin.z()) * g.inv), 0, g.n.z() - 1);
  return std::size_t(i) + std::size_t(g.n.x()) * (std::size_t(j) + std::size_t(g.n.y()) * k);
}

// Domain box shrunk by a thousandth of a cell (FluidSolver::clampToDomain).
FIV_INLINE Eigen::Vector3d clampToBox(const GridMap& g, const Eigen::Vector3d& p) { return p.cwiseMax(g.lo).cwiseMin(g.hi); }

// Interpolation of the MAC grid at one position, as trilinearAt/trilinear per component but with
// the per-axis work done once: along each axis a component samples either its faces (offset 0,
// n + 1 entries) or the cells (offset 1/2, n entries). Same clamping and formula as Array3::lerp.
struct AxisSample {
  int i = 0, next = 0;  // corner and the step to its upper neighbour (0 when clamped at the top)
  float f = 0;          // fraction (float: the values are float, so is the interpolation)
};
FIV_INLINE AxisSample axisSample(double g, int n) {
  g = std::clamp(g, 0.0, double(n - 1));
  AxisSample a;
  a.i = std::min(int(g), n - 2 < 0 ? 0 : n - 2);
  a.next = std::min(a.i + 1, n - 1) - a.i;
  a.f = float(g - a.i);
  return a;
}
struct MacSample {
  AxisSample face[3], cell[3];
  bool finite = true;
};
FIV_INLINE MacSample macSample(const GridMap& g, const Eigen::Vector3d& p) {
  MacSample m;
  const Eigen::Vector3d f = (p - g.origin) * g.inv;
  m.finite = f.allFinite();
  for (int a = 0; a < 3; ++a) {
    m.face[a] = axisSample(f[a], g.n[a] + 1);
    m.cell[a] = axisSample(f[a] - 0.5, g.n[a]);
  }
  return m;
}
// Component `axis` of a face array (dims: n + 1 along axis, n elsewhere) at the sample.
FIV_INLINE double macComponent(const Array3f& a, const MacSample& m, int axis) {
  if (!m.finite) return 0.0;
  const AxisSample& x = axis == 0 ? m.face[0] : m.cell[0];
  const AxisSample& y = axis == 1 ? m.face[1] : m.cell[1];
  const AxisSample& z = axis == 2 ? m.face[2] : m.cell[2];
  const std::size_t sy = std::size_t(a.nx), sz = std::size_t(a.nx) * a.ny;
  const float* s = a.a.data() + std::size_t(x.i) + sy * std::size_t(y.i) + sz * std::size_t(z.i);
  const std::size_t dx = std::size_t(x.next), dy = sy * std::size_t(y.next), dz = sz * std::size_t(z.next);
  const float c00 = s[0] * (1 - x.f) + s[dx] * x.f, c10 = s[dy] * (1 - x.f) + s[dy + dx] * x.f;
  const float c01 = s[dz] * (1 - x.f) + s[dz + dx] * x.f, c11 = s[dz + dy] * (1 - x.f) + s[dz + dy + dx] * x.f;
  return (c00 * (1 - y.f) + c10 * y.f) * (1 - z.f) + (c01 * (1 - y.f) + c11 * y.f) * z.f;
}
FIV_INLINE Eigen::Vector3d macVelocity(const Array3f& u, const Array3f& v, const Array3f& w, const MacSample& m) {
  return {macComponent(u, m, 0), macComponent(v, m, 1), macComponent(w, m, 2)};
}

// Index-space position g split into floor and fraction, for samples at offset 0 and at 0.5.
struct Split {
  int i0[3], ih[3];
  double f0[3], fh[3];
};
FIV_INLINE Split split(const Eigen::Vector3d& g) {
  Split s;
  for (int a = 0; a < 3; ++a) {
    s.i0[a] = detail::floorInt(g[a]);
    s.f0[a] = g[a] - s.i0[a];
    s.ih[a] = detail::floorInt(g[a] - 0.5);
    s.fh[a] = g[a] - 0.5 - s.ih[a];
  }
  return s;
}

// Adds value * weight to the 8 cells around base (i, j, k) with fractions (fx, fy, fz); weight
// beyond a domain wall is folded back onto the wall cell (the walls are solid: weight beyond one
// is mirrored into the cell next to it).
FIV_INLINE void scatter(Array3f& a, int i, int j, int k, double fx, double fy, double fz, float value) {
  const float wx[2] = {float(1 - fx), float(fx)}, wy[2] = {float(1 - fy), float(fy)}, wz[2] = {float(1 - fz), float(fz)};
  const std::size_t sy = std::size_t(a.nx), sz = sy * std::size_t(a.ny);
  if (i >= 0 && j >= 0 && k >= 0 && i + 1 < a.nx && j + 1 < a.ny && k + 1 < a.nz) {
    // The whole block inside (most particles): the same sums in the same order, no folding.
    float* d = a.a.data() + std::size_t(i) + sy * std::size_t(j) + sz * std::size_t(k);
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj) {
        const float wzy = wz[dk] * wy[dj];
        float* row = d + sy * std::size_t(dj) + sz * std::size_t(dk);
        row[0] += wzy * wx[0] * value;
        row[1] += wzy * wx[1] * value;
      }
    return;
  }
  int x[2] = {i, i + 1}, y[2] = {j, j + 1}, z[2] = {k, k + 1};
  for (int t = 0; t < 2; ++t) {
    x[t] = std::clamp(x[t], 0, a.nx - 1);
    y[t] = std::clamp(y[t], 0, a.ny - 1);
    z[t] = std::clamp(z[t], 0, a.nz - 1);
  }
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj) {
      const float wzy = wz[dk] * wy[dj];
      const std::size_t row = sy * std::size_t(y[dj]) + sz * std::size_t(z[dk]);
      for (int di = 0; di < 2; ++di) a.a[row + std::size_t(x[di])] += wzy * wx[di] * value;
    }
}

// Moves a particle found inside a solid out along the distance gradient to margin (up to 4
// Newton steps, each clamped to the box). cell_min: per cell, the minimum of its 8 node distances
// (a cell with none negative cannot hold a particle inside). Returns whether it was inside.
FIV_INLINE bool pushOut(const GridMap& g, const Array3f& node_phi, const Array3f& cell_min, Eigen::Vector3d* p) {
  if (cell_min.a[cellIndexOf(g, *p)] >= 0.f) return false;
  double phi = solidPhi(g, node_phi, *p);
  if (phi >= 0) return false;
  const double h = 0.25 * g.dx, margin = 0.05 * g.dx;
  for (int it = 0; it < 4 && phi < margin; ++it) {
    const Eigen::Vector3d& x = *p;
    Eigen::Vector3d d(solidPhi(g, node_phi, x + Eigen::Vector3d(h, 0, 0)) - solidPhi(g, node_phi, x - Eigen::Vector3d(h, 0, 0)),
                      solidPhi(g, node_phi, x + Eigen::Vector3d(0, h, 0)) - solidPhi(g, node_phi, x - Eigen::Vector3d(0, h, 0)),
                      solidPhi(g, node_phi, x + Eigen::Vector3d(0, 0, h)) - solidPhi(g, node_phi, x - Eigen::Vector3d(0, 0, h)));
    const double dn = d.norm();
    if (dn < 1e-12) break;
    *p = clampToBox(g, x + (margin - phi) * d / dn);
    phi = solidPhi(g, node_phi, *p);
  }
  return true;
}

}  // namespace detail
}  // namespace fluid
}  // namespace fiv

#undef FIV_INLINE
