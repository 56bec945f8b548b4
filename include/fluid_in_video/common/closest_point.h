// Closest point of a triangle to a point (Ericson, Real-Time Collision Detection, 5.1.5), in
// float or double; the one copy behind the completion's mesh distances, the synthetic
// self-check, the mesh level set of the renderer and the fluid's velocity extension.
//
//   Eigen::Vector3d bary;
//   const Eigen::Vector3d q = fiv::closestPointOnTriangle(p, a, b, c, &bary);  // q = bary . (a, b, c)
//
// Degenerate triangles (collinear or coincident vertices) can give non-finite barycentric
// weights in the interior branch; callers that need them finite check.
#pragma once

#include <Eigen/Core>

namespace fiv {

template <class S>
Eigen::Matrix<S, 3, 1> closestPointOnTriangle(const Eigen::Matrix<S, 3, 1>& p, const Eigen::Matrix<S, 3, 1>& a,
                                              const Eigen::Matrix<S, 3, 1>& b, const Eigen::Matrix<S, 3, 1>& c,
                                              Eigen::Matrix<S, 3, 1>* barycentric = nullptr) {
  using V = Eigen::Matrix<S, 3, 1>;
  const auto bary = [barycentric](S u, S v, S w) {
    if (barycentric) *barycentric = V(u, v, w);
  };
  const V ab = b - a, ac = c - a, ap = p - a;
  const S d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {  // vertex a
    bary(1, 0, 0);
    return a;
  }
  const V bp = p - b;
  const S d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {  // vertex b
    bary(0, 1, 0);
    return b;
  }
  const S vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {  // edge ab
    const S v = d1 / (d1 - d3);
    bary(1 - v, v, 0);
    return a + v * ab;
  }
  const V cp = p - c;
  const S d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {  // vertex c
    bary(0, 0, 1);
    return c;
  }
  const S vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {  // edge ac
    const S w = d2 / (d2 - d6);
    bary(1 - w, 0, w);
    return a + w * ac;
  }
  const S va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {  // edge bc
    const S w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary(0, 1 - w, w);
    return b + w * (c - b);
  }
  const S denom = S(1) / (va + vb + vc);  // inside
  const S v = vb * denom, w = vc * denom;
  bary(1 - v - w, v, w);
  return a + ab * v + ac * w;
}

}  // namespace fiv
