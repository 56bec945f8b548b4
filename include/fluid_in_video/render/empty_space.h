// Empty-space distances for sphere tracing a liquid level set: per brick of brick^3 voxels, a
// distance (m) within which the grid's trilinear field has no zero, for any point whose grid
// coordinate, clamped to the bricks' box, lies in that brick. The field's sphere-tracing step (a
// fraction of the band-clamped distance, at most the band) crosses empty space in band-sized
// steps; this bound crosses it in brick-sized ones.
//
// Across a continued face (CompositorParams::extend_faces) the field is the face's edge layer
// continued: the bricks go on `pad` bricks past the face, holding the edge layer's liquid.
//
// Why it holds: the trilinear field can be <= 0 only within sqrt(3) voxels of a (continued) voxel
// centre whose value is <= 0 (every sample is a convex mix of its cell's corners, outside the
// grid the background among them); a point in a brick at Chebyshev distance k (in bricks) from
// every brick holding such a centre is more than (k - 1) bricks from each of them; clamping a
// point into the bricks' box moves it no farther from any of them (inside the grid's centres on
// a face that is not continued; past the padding the liquid beyond a continued face is the same
// along the face's normal).
#pragma once

#include "fluid_in_video/common/voxel_grid.h"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace fiv {
namespace render {

struct EmptySpace {
  int brick = 4;                                   // voxels per brick edge
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // bricks per axis, padding included
  Eigen::Vector3f lo = Eigen::Vector3f::Zero();    // grid coordinate (voxel units, voxel centre (0,0,0) at 0) of
  Eigen::Vector3f hi = Eigen::Vector3f::Zero();    // the bricks' box: points are clamped to [lo, hi]; brick 0 starts at lo
  std::vector<float> distance;                     // m, x fastest; 0 where a zero may be near
};

// g: a level set (negative inside). extend: x-, x+, y-, y+, z-, z+ as in CompositorParams. With a
// liquid background (<= 0) every distance is 0.
EmptySpace emptySpace(const VoxelGrid& g, const std::array<bool, 6>& extend, int brick = 4, int pad = 8);

// The bound at a grid-frame point p (what the compositor's shader reads).
float emptySpaceDistance(const EmptySpace& e, const VoxelGrid& g, const Eigen::Vector3f& p);

}  // namespace render
}  // namespace fiv
