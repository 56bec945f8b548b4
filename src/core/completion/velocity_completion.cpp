#include "fluid_in_video/completion/velocity_completion.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <sstream>

namespace fiv {
namespace completion {

std::string VelocityCompletionParams::validate() const {
  std::ostringstream err;
  if (!(laplacian_weight >= 0.0)) err << "laplacian_weight must be >= 0 (got " << laplacian_weight << ")";
  else if (!(tolerance > 0.0 && tolerance < 1.0)) err << "tolerance must be in (0, 1) (got " << tolerance << ")";
  else if (max_iterations < 1) err << "max_iterations must be >= 1 (got " << max_iterations << ")";
  return err.str();
}

VelocityCompletionResult completeVelocities(const Mesh& mesh, const std::vector<std::uint8_t>& measured,
                                            const std::vector<Eigen::Vector3f>& measured_velocities,
                                            const std::vector<Eigen::Vector3f>& fallback,
                                            const VelocityCompletionParams& params) {
  VelocityCompletionResult res;
  const std::size_t n = mesh.positions.size();
  res.velocities.assign(n, Eigen::Vector3f::Zero());
  std::ostringstream err;
  const std::string perr = params.validate();
  const std::string merr = mesh.validate();
  if (!perr.empty()) err << "bad parameters: " << perr;
  else if (!merr.empty()) err << "bad mesh: " << merr;
  else if (measured.size() != n) err << "measured mask has " << measured.size() << " entries for " << n << " vertices";
  else if (measured_velocities.size() != n) err << "measured_velocities has " << measured_velocities.size() << " entries for " << n << " vertices";
  else if (!fallback.empty() && fallback.size() != n) err << "fallback has " << fallback.size() << " entries for " << n << " vertices";
  if (err.str().empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      if (measured[i] && !measured_velocities[i].allFinite()) { err << "measured velocity of vertex " << i << " is not finite"; break; }
      if (!fallback.empty() && !fallback[i].allFinite()) { err << "fallback velocity of vertex " << i << " is not finite"; break; }
    }
  }
  if (!err.str().empty()) { res.error = err.str(); res.converged = false; return res; }
  if (n == 0) return res;

  std::vector<int> comp;
  res.components = vertexComponents(mesh, &comp);
  std::vector<char> comp_measured(res.components, 0);
  for (std::size_t i = 0; i < n; ++i) if (measured[i]) comp_measured[comp[i]] = 1;
  for (int c = 0; c < res.components; ++c) if (!comp_measured[c]) ++res.components_without_measurement;
  res.used_fallback = res.components_without_measurement > 0 && !fallback.empty();

  // Unknowns: free vertices of components that have at least one measured vertex.
  std::vector<int> unknown(n, -1);
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (measured[i]) res.velocities[i] = measured_velocities[i];
    else if (comp_measured[comp[i]]) unknown[i] = m++;
    else if (!fallback.empty()) res.velocities[i] = fallback[i];
  }
  if (m == 0) return res;

  // Per component, the least-squares rigid motion g(r) = w x (r - c) + t of its measured
  // vertices: the regulariser smooths the deviation from it, so rigid fields cost nothing.
  std::vector<Eigen::Matrix<double, 6, 6>> normal(res.components, Eigen::Matrix<double, 6, 6>::Zero());
  std::vector<Eigen::Matrix<double, 6, 1>> normal_rhs(res.components, Eigen::Matrix<double, 6, 1>::Zero());
  std::vector<Eigen::Vector3d> centroid(res.components, Eigen::Vector3d::Zero());
  std::vector<int> count(res.components, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!measured[i]) continue;
    centroid[comp[i]] += mesh.positions[i].cast<double>();
    ++count[comp[i]];
  }
  for (int c = 0; c < res.components; ++c) if (count[c] > 0) centroid[c] /= count[c];
  for (std::size_t i = 0; i < n; ++i) {
    if (!measured[i]) continue;
    const int c = comp[i];
    const Eigen::Vector3d r = mesh.positions[i].cast<double>() - centroid[c];
    Eigen::Matrix<double, 3, 6> J;  // v = -[r]x w + t
    J << 0, r.z(), -r.y(), 1, 0, 0,
        -r.z(), 0, r.x(), 0, 1, 0,
         r.y(), -r.x(), 0, 0, 0, 1;
    normal[c] += J.transpose() * J;
    normal_rhs[c] += J.transpose() * measured_velocities[i].cast<double>();
  }
  std::vector<Eigen::Matrix<double, 6, 1>> motion(res.components, Eigen::Matrix<double, 6, 1>::Zero());
  for (int c = 0; c < res.components; ++c) {
    if (count[c] == 0) continue;
    // Tiny damping on the rotation: one or collinear measured vertices leave w undetermined.
    Eigen::Matrix<double, 6, 6> A = normal[c];
    const double scale = std::max(A.topLeftCorner<3, 3>().trace(), 1e-12);
    A.topLeftCorner<3, 3>() += 1e-9 * scale * Eigen::Matrix3d::Identity();
    motion[c] = A.ldlt().solve(normal_rhs[c]);
  }
  auto rigid = [&](int i) -> Eigen::Vector3d {
    const int c = comp[i];
    const Eigen::Vector3d r = mesh.positions[i].cast<double>() - centroid[c];
    return motion[c].head<3>().cross(r) + motion[c].tail<3>();
  };

  const double lambda = params.laplacian_weight;
  std::vector<Eigen::Triplet<double>> trip;
  const std::vector<std::array<int, 2>> edges = uniqueEdges(mesh);
  trip.reserve(edges.size() * 36);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(3 * m);
  std::vector<char> has_edge(m, 0);
  auto addBlock = [&trip](int r, int c, const Eigen::Matrix3d& blk) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (blk(i, j) != 0.0) trip.emplace_back(3 * r + i, 3 * c + j, blk(i, j));
  };
  for (const auto& e : edges) {
    const int a = e[0], b = e[1];
    const int ua = unknown[a], ub = unknown[b];
    if (ua < 0 && ub < 0) continue;
    Eigen::Vector3d d = (mesh.positions[b] - mesh.positions[a]).cast<double>();
    const double len = d.norm();
    Eigen::Matrix3d blk = lambda * Eigen::Matrix3d::Identity();
    if (len > 0.0) { d /= len; blk += d * d.transpose(); }
    // Regulariser target: lambda * |(v_b - v_a) - (g_b - g_a)|^2.
    const Eigen::Vector3d dg = lambda * (rigid(b) - rigid(a));
    if (ua >= 0) rhs.segment<3>(3 * ua) -= dg;
    if (ub >= 0) rhs.segment<3>(3 * ub) += dg;
    if (ua >= 0) { addBlock(ua, ua, blk); has_edge[ua] = 1; }
    if (ub >= 0) { addBlock(ub, ub, blk); has_edge[ub] = 1; }
    if (ua >= 0 && ub >= 0) { addBlock(ua, ub, -blk); addBlock(ub, ua, -blk); }
    else if (ua >= 0) rhs.segment<3>(3 * ua) += blk * res.velocities[b].cast<double>();
    else rhs.segment<3>(3 * ub) += blk * res.velocities[a].cast<double>();
  }
  // A free vertex with only zero-length edges (cannot happen with lambda > 0) keeps a unit
  // diagonal so that the system stays positive definite.
  for (int u = 0; u < m; ++u) if (!has_edge[u]) addBlock(u, u, Eigen::Matrix3d::Identity());

  Eigen::SparseMatrix<double> H(3 * m, 3 * m);
  H.setFromTriplets(trip.begin(), trip.end());
  // Start from the fallback (previous frame) when given, else from the rigid fit, which is the
  // answer for rigid motion and close to it for most others.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(3 * m);
  for (std::size_t i = 0; i < n; ++i) {
    if (unknown[i] < 0) continue;
    x0.segment<3>(3 * unknown[i]) = fallback.empty() ? rigid(static_cast<int>(i)) : fallback[i].cast<double>();
  }
  Eigen::VectorXd x;
  if (params.incomplete_cholesky) {
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Eigen::IncompleteCholesky<double>> cg;
    cg.setTolerance(params.tolerance);
    cg.setMaxIterations(params.max_iterations);
    cg.compute(H);
    if (cg.info() != Eigen::Success) {
      res.error = "incomplete Cholesky factorisation failed";
      res.converged = false;
      return res;
    }
    x = cg.solveWithGuess(rhs, x0);
    res.iterations = static_cast<int>(cg.iterations());
    res.residual = cg.error();
    res.converged = cg.info() == Eigen::Success;
  } else {
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setTolerance(params.tolerance);
    cg.setMaxIterations(params.max_iterations);
    cg.compute(H);
    x = cg.solveWithGuess(rhs, x0);
    res.iterations = static_cast<int>(cg.iterations());
    res.residual = cg.error();
    res.converged = cg.info() == Eigen::Success;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (unknown[i] >= 0) res.velocities[i] = x.segment<3>(3 * unknown[i]).cast<float>();
  }
  return res;
}

}  // namespace completion
}  // namespace fiv
