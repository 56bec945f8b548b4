// A liquid surface given as a mesh (/fiv/fluid/surface) turned into the level set the
// compositor ray traces: dense, cell-centred, in the mesh's frame.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <string>

namespace fiv {
namespace render {

// Signed distance (m, negative inside, quantity "level_set") of a closed triangle mesh on a
// grid of voxel_size covering the mesh's bounds plus band_voxels + 1 voxels. Inside/outside by
// the parity of surface crossings along each x row of cell centres (a closed mesh needed, its
// orientation does not matter); magnitude = exact distance to the nearest triangle within
// band_voxels of the surface, band_voxels * voxel_size beyond (also the background).
// Returns an empty string on success, else the reason (empty mesh, bad indices, non-finite
// positions, open mesh, more than max_voxels voxels); *grid is untouched on failure.
std::string meshToLevelSet(const Mesh& mesh, float voxel_size, int band_voxels, VoxelGrid* grid,
                           std::size_t max_voxels = 16u << 20);

}  // namespace render
}  // namespace fiv
