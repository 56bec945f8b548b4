// The solid a ground-truth mesh bounds when it is a union of closed components that may
// overlap (the synthetic walker's parts interpenetrate at the joints, so signedVolume counts
// the overlaps twice and the parity of surface crossings is wrong inside them). Inside = inside
// any component, each component's inside from its own level set (render::meshToLevelSet).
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
  int components() const { return static_cast<int>(sets_.size()); }
  // Component of each vertex (vertexComponents of the mesh).
  const std::vector<int>& vertexComponent() const { return vertex_component_; }

  // Inside the union (a component's trilinear level set < 0), skipping component `except`.
  bool inside(const Eigen::Vector3f& p, int except = -1) const;
  // Volume of the union (m^3): lattice points of voxel_size over the bounds that are inside.
  double volume() const;
  // The inside points of a lattice of `spacing` (m) over the bounds (cell centres).
  std::vector<Eigen::Vector3f> insidePoints(float spacing) const;

 private:
  std::string error_;
  float voxel_size_;
  std::vector<VoxelGrid> sets_;
  std::vector<Eigen::Vector3f> lo_, hi_;  // each level set's sampled bounds
  std::vector<int> vertex_component_;
};

}  // namespace eval_pipeline
}  // namespace fiv
