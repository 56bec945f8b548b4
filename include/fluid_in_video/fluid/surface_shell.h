// Closing an open 2.5-D surface seen from a camera (the stereo stage's background mesh) into a
// solid: every triangle is extruded away from the camera along its viewing rays by `thickness`,
// and the boundary edges are stitched with side walls. Only std, Eigen and fiv types here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/fluid/mac_grid.h"

#include <Eigen/Geometry>

namespace fiv {
namespace fluid {

// `surface` in a frame whose origin is the camera centre (e.g. stereo_left_optical). Returns a
// closed mesh (front, back copy pushed by `thickness` metres along p/|p|, side walls on every
// boundary edge); velocities are copied to the back copy when present. A vertex where triangles
// meet only at the vertex (a bow-tie) is split first, one copy per fan, so the walls stay manifold.
Mesh extrudeAwayFromCamera(const Mesh& surface, double thickness);

// The extrusion of `surface` (frame as above) moved into the world frame of `grid`, built from
// the triangles whose extrusion comes within a margin of the grid only (the stereo background
// reaches far past the domain: most of the triangles, most of the rasterisation's time). The solid
// differs from the whole surface's extrusion only beyond that margin (the new side walls stand on
// the edges of dropped triangles), which exceeds the distances rasterizeSolid keeps at the grid's
// nodes (band_voxels outside, at most half the thickness inside), so its signed distances there
// are the same. Empty when no triangle comes near the grid.
Mesh extrudeNearGrid(const Mesh& surface, double thickness, const Eigen::Isometry3d& world_from_surface,
                     const GridSpec& grid, int band_voxels = 4);

}  // namespace fluid
}  // namespace fiv
