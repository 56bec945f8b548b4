// OpenVDB pieces shared by the fluid core's level-set code (vdb_bridge.cpp, particle_surface.cpp);
// private to src/core/fluid, so that the OpenVDB headers stay out of the public ones.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <openvdb/openvdb.h>

namespace fiv {
namespace fluid {
namespace detail {

// openvdb::initialize(), once per process.
void initVdb();

// The zero level set of `grid` (negative inside, in metres) as a closed triangle mesh facing out
// (positive volume) with vertex normals: OpenVDB's volumeToMesh, each quad split in two. With
// `lo` and `hi`, every vertex is first moved into that box (liquid against a domain wall ends on it).
Mesh meshZeroLevelSet(const openvdb::FloatGrid& grid, const Eigen::Vector3f* lo = nullptr,
                      const Eigen::Vector3f* hi = nullptr);

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
