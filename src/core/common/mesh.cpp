#include "fluid_in_video/common/mesh.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace fiv {

std::string Mesh::validate() const {
  std::ostringstream err;
  const std::size_t n = positions.size();
  if (!normals.empty() && normals.size() != n) err << "normals has " << normals.size() << " entries for " << n << " vertices";
  else if (!velocities.empty() && velocities.size() != n) err << "velocities has " << velocities.size() << " entries for " << n << " vertices";
  else if (!visible.empty() && visible.size() != n) err << "visible has " << visible.size() << " entries for " << n << " vertices";
  else {
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const Eigen::Vector3i& tri = triangles[t];
      for (int k = 0; k < 3; ++k) {
        if (tri[k] < 0 || static_cast<std::size_t>(tri[k]) >= n) {
          err << "triangle " << t << " references vertex " << tri[k] << " of " << n;
          return err.str();
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!positions[i].allFinite()) { err << "vertex " << i << " is not finite"; break; }
    }
  }
  return err.str();
}

void computeVertexNormals(Mesh* mesh) {
  mesh->normals.assign(mesh->positions.size(), Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : mesh->triangles) {
    const Eigen::Vector3f& a = mesh->positions[t[0]];
    const Eigen::Vector3f& b = mesh->positions[t[1]];
    const Eigen::Vector3f& c = mesh->positions[t[2]];
    const Eigen::Vector3f area_normal = (b - a).cross(c - a);  // length = 2 * area
    for (int k = 0; k < 3; ++k) mesh->normals[t[k]] += area_normal;
  }
  for (Eigen::Vector3f& nrm : mesh->normals) {
    const float len = nrm.norm();
    nrm = len > 0.f ? Eigen::Vector3f(nrm / len) : Eigen::Vector3f::Zero();
  }
}

namespace {
inline std::uint64_t edgeKey(int a, int b) {
  const std::uint32_t lo = static_cast<std::uint32_t>(std::min(a, b));
  const std::uint32_t hi = static_cast<std::uint32_t>(std::max(a, b));
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

struct UnionFind {
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) { parent[x] = parent[parent[x]]; x = parent[x]; }
    return x;
  }
  void unite(int a, int b) { a = find(a); b = find(b); if (a != b) parent[b] = a; }
  std::vector<int> parent;
};
}  // namespace

MeshTopology analyzeTopology(const Mesh& mesh) {
  MeshTopology topo;
  // Per undirected edge: how many triangles use it and the net direction count
  // (+1 for a->b with a<b, -1 otherwise). Consistently oriented manifold edges sum to 0.
  struct EdgeUse { int count = 0; int direction = 0; };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) { ++topo.degenerate_triangles; continue; }
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      EdgeUse& use = edges[edgeKey(a, b)];
      ++use.count;
      use.direction += a < b ? 1 : -1;
    }
  }
  for (const auto& kv : edges) {
    if (kv.second.count == 1) ++topo.boundary_edges;
    else if (kv.second.count > 2) ++topo.non_manifold_edges;
    else if (kv.second.direction != 0) ++topo.inconsistent_edges;
  }
  UnionFind uf(mesh.positions.size());
  std::vector<char> used(mesh.positions.size(), 0);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
    used[t[0]] = used[t[1]] = used[t[2]] = 1;
  }
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (used[i] && uf.find(static_cast<int>(i)) == static_cast<int>(i)) ++topo.components;
  }
  return topo;
}

double signedVolume(const Mesh& mesh) {
  double six_v = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[t[2]].cast<double>();
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

int vertexComponents(const Mesh& mesh, std::vector<int>* labels) {
  UnionFind uf(mesh.positions.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  labels->assign(mesh.positions.size(), -1);
  std::unordered_map<int, int> root_to_label;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const int root = uf.find(static_cast<int>(i));
    auto it = root_to_label.emplace(root, static_cast<int>(root_to_label.size())).first;
    (*labels)[i] = it->second;
  }
  return static_cast<int>(root_to_label.size());
}

std::vector<std::array<int, 2>> uniqueEdges(const Mesh& mesh) {
  std::vector<std::uint64_t> keys;
  keys.reserve(mesh.triangles.size() * 3);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] != t[(k + 1) % 3]) keys.push_back(edgeKey(t[k], t[(k + 1) % 3]));
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::array<int, 2>> edges(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    edges[i] = {static_cast<int>(keys[i] >> 32), static_cast<int>(keys[i] & 0xffffffffu)};
  }
  return edges;
}

bool boundingBox(const Mesh& mesh, Eigen::Vector3f* min_corner, Eigen::Vector3f* max_corner) {
  if (mesh.positions.empty()) return false;
  Eigen::Vector3f lo = mesh.positions.front(), hi = lo;
  for (const Eigen::Vector3f& p : mesh.positions) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  *min_corner = lo;
  *max_corner = hi;
  return true;
}

void transformMesh(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, Mesh* mesh) {
  for (Eigen::Vector3f& p : mesh->positions) p = rotation * p + translation;
  for (Eigen::Vector3f& n : mesh->normals) n = rotation * n;
  for (Eigen::Vector3f& v : mesh->velocities) v = rotation * v;
}

void appendMesh(const Mesh& b, Mesh* a) {
  const bool keep_normals = (a->positions.empty() || a->hasNormals()) && b.hasNormals();
  const bool keep_velocities = (a->positions.empty() || a->hasVelocities()) && b.hasVelocities();
  const bool keep_visible = (a->positions.empty() || a->hasVisibility()) && b.hasVisibility();
  const int offset = static_cast<int>(a->positions.size());
  a->positions.insert(a->positions.end(), b.positions.begin(), b.positions.end());
  if (keep_normals) a->normals.insert(a->normals.end(), b.normals.begin(), b.normals.end());
  else a->normals.clear();
  if (keep_velocities) a->velocities.insert(a->velocities.end(), b.velocities.begin(), b.velocities.end());
  else a->velocities.clear();
  if (keep_visible) a->visible.insert(a->visible.end(), b.visible.begin(), b.visible.end());
  else a->visible.clear();
  for (const Eigen::Vector3i& t : b.triangles) a->triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

}  // namespace fiv
