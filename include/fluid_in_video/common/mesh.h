// Triangle mesh with per-vertex attributes: the core's one geometry type, shared by every stage.
// Only std and Eigen here: this header is included everywhere.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fiv {

struct Mesh {
  std::vector<Eigen::Vector3f> positions;   // metres
  std::vector<Eigen::Vector3f> normals;     // unit, one per vertex, or empty
  std::vector<Eigen::Vector3f> velocities;  // metres/second, one per vertex, or empty
  std::vector<std::uint8_t> visible;        // 1 = measured this frame, 0 = completed; or empty
  std::vector<Eigen::Vector3i> triangles;   // vertex indices, counter-clockwise seen from outside

  std::size_t numVertices() const { return positions.size(); }
  std::size_t numTriangles() const { return triangles.size(); }
  bool empty() const { return positions.empty() || triangles.empty(); }
  bool hasNormals() const { return !positions.empty() && normals.size() == positions.size(); }
  bool hasVelocities() const { return !positions.empty() && velocities.size() == positions.size(); }
  bool hasVisibility() const { return !positions.empty() && visible.size() == positions.size(); }

  // Empty string when every attribute array has a valid size and every index is in range,
  // else the first problem found, for the log.
  std::string validate() const;
};

// Area-weighted vertex normals from the triangles (replaces mesh->normals).
void computeVertexNormals(Mesh* mesh);

// Topology report of a triangle mesh, computed from its undirected edges.
struct MeshTopology {
  std::size_t boundary_edges = 0;      // edges used by exactly one triangle
  std::size_t non_manifold_edges = 0;  // edges used by three or more triangles
  std::size_t inconsistent_edges = 0;  // edges whose two triangles traverse it in the same direction
  std::size_t degenerate_triangles = 0;  // repeated vertex index
  std::size_t components = 0;          // connected components of the triangles
  bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0; }
  // Closed, two-manifold along every edge and consistently oriented.
  bool watertight() const { return closed() && inconsistent_edges == 0 && degenerate_triangles == 0; }
};
MeshTopology analyzeTopology(const Mesh& mesh);

// Signed enclosed volume by the divergence theorem (m^3); positive for an outward-oriented
// closed mesh, meaningless for an open one.
double signedVolume(const Mesh& mesh);

// Component label per vertex (vertices connected through triangles share a label, 0..n-1).
// Returns the number of components; isolated vertices get their own label.
int vertexComponents(const Mesh& mesh, std::vector<int>* labels);

// Unique undirected edges (i < j) of the triangles.
std::vector<std::array<int, 2>> uniqueEdges(const Mesh& mesh);

// Axis-aligned bounds of the vertices; false for an empty mesh.
bool boundingBox(const Mesh& mesh, Eigen::Vector3f* min_corner, Eigen::Vector3f* max_corner);

// Rigid transform of positions, normals and velocities (velocities rotate only).
void transformMesh(const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, Mesh* mesh);

// Appends b to a (attributes kept when both have them, dropped otherwise).
void appendMesh(const Mesh& b, Mesh* a);

}  // namespace fiv
