// Implicit input (paper §2): an indicator or signed-distance field on a grid
// (fluid_in_video/VoxelGrid, fiv::VoxelGrid) -> closed mesh by the same iso-surface extractor as
// the Poisson path (marching tetrahedra, border outside: always closed, two-manifold,
// outward) -> object mesh with velocities. Velocities come from the previous frame's mesh:
// per connected component, a rigid ICP (point-to-point nearest correspondences, Umeyama fit)
// maps this frame's vertices onto the previous mesh; v = (x - T x) / dt. First frame, no match,
// or a jump back in time: zero velocities, and the result says so.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <string>

namespace fiv {
namespace completion {

struct ImplicitParams {
  std::string convention = "auto";     // "auto" (from VoxelGrid::quantity), "sdf" (negative inside), "indicator" (inside above iso)
  double iso = 0.5;                    // indicator level (the sdf level is 0)
  std::size_t min_component_vertices = 30;  // smaller connected components are dropped
  int icp_iterations = 20;             // rigid ICP iterations per component
  double max_match_distance = 0.1;     // m: correspondences farther than this are ignored
  double max_frame_gap = 2.0;          // s: a larger gap (or a jump back) restarts without velocities
  std::string validate() const;
};

// "sdf" for quantity level_set / sdf / signed_distance, "indicator" for indicator / occupancy /
// density / "" (auto); an explicit convention wins.
std::string implicitConvention(const VoxelGrid& grid, const ImplicitParams& params);

struct ImplicitResult {
  Mesh mesh;                           // closed, outward, normals, velocities (visible all 0)
  bool velocities_from_previous = false;
  std::size_t matched_components = 0, components = 0;
  double volume = 0.0;                 // m^3
  double icp_rms = 0.0;                // m: RMS correspondence distance after ICP (matched components)
  std::string note;                    // for the log
  std::string error;                   // non-empty: nothing usable, state kept
};

class ImplicitCompleter {
 public:
  explicit ImplicitCompleter(const ImplicitParams& params = ImplicitParams()) : params_(params) {}
  void setParams(const ImplicitParams& params) { params_ = params; }
  ImplicitResult process(const VoxelGrid& grid, double stamp);
  void reset() { has_previous_ = false; previous_ = Mesh(); }

 private:
  ImplicitParams params_;
  bool has_previous_ = false;
  Mesh previous_;
  double previous_stamp_ = 0.0;
};

}  // namespace completion
}  // namespace fiv
