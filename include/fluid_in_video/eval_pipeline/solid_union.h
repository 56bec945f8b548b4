// The solid a mesh of closed components bounds when the components may overlap (signedVolume
// would count an overlap twice, and the parity of surface crossings is wrong inside it).
// Inside = inside any component, each component's inside from its own level set
// (render::meshToLevelSet).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <string>
#include <vector>

namespace fiv {
namespace eval_pipeline {

class SolidUnion {
 public:
  // voxel_size: metres of the components' level sets and of the volume lattice.
  SolidUnion(const Mesh& mesh, float voxel_size);

  const std::string& error() const { return error_; }  // empty when every component is closed
  // Components as vertexComponents numbers them (an isolated vertex is one that bounds nothing).
  int components() const { return static_cast<int>(sets_.size()); }
  const std::vector<int>& vertexComponent() const { return vertex_component_; }
  // Each component as a mesh of its own (positions and triangles), in that order.
  const std::vector<Mesh>& parts() const { return parts_; }

  // The first component whose trilinear level set is < 0 at p, skipping `except`; -1 if none.
  int componentAt(const Eigen::Vector3f& p, int except = -1) const;
  bool inside(const Eigen::Vector3f& p, int except = -1) const { return componentAt(p, except) >= 0; }
  // Volume of the union (m^3): lattice points of voxel_size over the bounds that are inside.
  double volume() const;
  // The inside points of a lattice of `spacing` (m) over the bounds (cell centres).
  std::vector<Eigen::Vector3f> insidePoints(float spacing) const;

 private:
  std::string error_;
  float voxel_size_;
  std::vector<VoxelGrid> sets_;
  std::vector<Eigen::Vector3f> lo_, hi_;            // each level set's sampled bounds
  std::vector<int> vertex_component_;
  std::vector<Mesh> parts_;
};

}  // namespace eval_pipeline
}  // namespace fiv
