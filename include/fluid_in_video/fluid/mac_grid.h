// Staggered (MAC) grid storage of the fluid solver: cell-centred scalars, face-centred velocity
// components, node-sampled solid signed distance. Only std and Eigen here.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace fiv {
namespace fluid {

// Geometry of the grid: n cells per axis, cubic cells of edge dx, origin = min corner (m).
// Cell (i,j,k) spans origin + dx*[i,i+1] x ...; its centre is origin + dx*(i+0.5, ...).
// u faces sit at origin + dx*(i, j+0.5, k+0.5), i = 0..nx; nodes at origin + dx*(i, j, k).
struct GridSpec {
  Eigen::Vector3i n = Eigen::Vector3i::Zero();
  double dx = 0.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d maxCorner() const { return origin + dx * n.cast<double>(); }
  std::size_t numCells() const { return std::size_t(n.x()) * n.y() * n.z(); }
};

// Dense 3-D array, x fastest.
template <typename T>
struct Array3 {
  int nx = 0, ny = 0, nz = 0;
  std::vector<T> a;
  Array3() = default;
  Array3(int x, int y, int z, T v = T()) { resize(x, y, z, v); }
  void resize(int x, int y, int z, T v = T()) {
    nx = x; ny = y; nz = z;
    a.assign(std::size_t(x) * y * z, v);
  }
  void fill(T v) { std::fill(a.begin(), a.end(), v); }
  std::size_t idx(int i, int j, int k) const { return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k); }
  T& operator()(int i, int j, int k) { return a[idx(i, j, k)]; }
  const T& operator()(int i, int j, int k) const { return a[idx(i, j, k)]; }
  bool inside(int i, int j, int k) const { return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz; }
  // Clamped trilinear interpolation at fractional index coordinates.
  T lerp(double fi, double fj, double fk) const {
    if (!(std::isfinite(fi) && std::isfinite(fj) && std::isfinite(fk))) return T(0);
    fi = std::clamp(fi, 0.0, double(nx - 1)); fj = std::clamp(fj, 0.0, double(ny - 1)); fk = std::clamp(fk, 0.0, double(nz - 1));
    const int i = std::min(int(fi), nx - 2 < 0 ? 0 : nx - 2), j = std::min(int(fj), ny - 2 < 0 ? 0 : ny - 2),
              k = std::min(int(fk), nz - 2 < 0 ? 0 : nz - 2);
    const int i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1), k1 = std::min(k + 1, nz - 1);
    const double x = fi - i, y = fj - j, z = fk - k;
    const auto& s = *this;
    const double c00 = s(i, j, k) * (1 - x) + s(i1, j, k) * x, c10 = s(i, j1, k) * (1 - x) + s(i1, j1, k) * x;
    const double c01 = s(i, j, k1) * (1 - x) + s(i1, j, k1) * x, c11 = s(i, j1, k1) * (1 - x) + s(i1, j1, k1) * x;
    return T((c00 * (1 - y) + c10 * y) * (1 - z) + (c01 * (1 - y) + c11 * y) * z);
  }
};
using Array3f = Array3<float>;

// A solid rasterized onto the grid: signed distance at the nodes (m, negative inside) and the
// solid velocity (m/s) at the faces, extended off the surface.
struct SolidField {
  Array3f phi;            // (nx+1) x (ny+1) x (nz+1) nodes
  Array3f u, v, w;        // face velocity components of the solid
  bool empty() const { return phi.a.empty(); }
  void clear(const GridSpec& g, float far);  // no solid: phi = far everywhere, zero velocity
};

inline void SolidField::clear(const GridSpec& g, float far) {
  phi.resize(g.n.x() + 1, g.n.y() + 1, g.n.z() + 1, far);
  u.resize(g.n.x() + 1, g.n.y(), g.n.z(), 0.f);
  v.resize(g.n.x(), g.n.y() + 1, g.n.z(), 0.f);
  w.resize(g.n.x(), g.n.y(), g.n.z() + 1, 0.f);
}

}  // namespace fluid
}  // namespace fiv
