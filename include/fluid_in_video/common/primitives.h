// Closed, outward-oriented meshes of simple solids: test fixtures and authoring shapes.
#pragma once

#include "fluid_in_video/common/mesh.h"

namespace fiv {

// Axis-aligned box from min to max corner, 12 triangles, with normals.
Mesh makeBox(const Eigen::Vector3f& min_corner, const Eigen::Vector3f& max_corner);

// Ellipsoid (sphere when radii are equal) by latitude/longitude, closed at the poles.
Mesh makeEllipsoid(const Eigen::Vector3f& centre, const Eigen::Vector3f& radii, int stacks = 24, int slices = 48);

}  // namespace fiv
