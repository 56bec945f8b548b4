// Closing an open 2.5-D surface seen from a camera (the stereo stage's background mesh) into a
// solid: every triangle is extruded away from the camera along its viewing rays by `thickness`,
// and the boundary edges are stitched with side walls. Only std, Eigen and fiv types here.
#pragma once

#include "fluid_in_video/common/mesh.h"

namespace fiv {
namespace fluid {

// `surface` in a frame whose origin is the camera centre (e.g. stereo_left_optical). Returns a
// closed mesh (front, back copy pushed by `thickness` metres along p/|p|, side walls on every
// boundary edge); velocities are copied to the back copy when present. A vertex where triangles
// meet only at the vertex (a bow-tie) is split first, one copy per fan, so the walls stay manifold.
Mesh extrudeAwayFromCamera(const Mesh& surface, double thickness);

}  // namespace fluid
}  // namespace fiv
