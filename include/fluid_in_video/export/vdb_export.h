// Dense fiv::VoxelGrid <-> sparse OpenVDB .vdb files (all of OpenVDB in src/core/export/vdb_export.cpp).
#pragma once

#include "fluid_in_video/common/voxel_grid.h"

#include <string>

namespace fiv {
namespace exporting {

// Writes `grid` as one float grid named `name` into a new .vdb file. Index (0,0,0) is the voxel
// centred at grid.origin; the grid's transform maps index space to the grid's frame (metres).
//   quantity "level_set" (signed distance, negative inside): a level set (GRID_LEVEL_SET), the
//     narrow band of `half_width` voxels active, values clamped to +-half_width*voxel_size, the
//     background that distance (inside negative after a signed flood fill);
//   anything else (smoke "density", ...): a fog volume (GRID_FOG_VOLUME), active where the value
//     exceeds `fog_threshold`, background 0.
// Returns an empty string on success, else the reason (invalid grid, write error).
std::string writeVoxelGridVdb(const std::string& path, const VoxelGrid& grid, const std::string& name,
                              float half_width = 3.f, float fog_threshold = 0.f);

// What readVdbGrid finds in a file.
struct VdbGridInfo {
  std::string name;
  std::string grid_class;   // "level set", "fog volume", "unknown"
  double voxel_size = 0.0;  // metres
  long active_voxels = 0;
  float min_active = 0.f, max_active = 0.f;  // value range over the active voxels
};

// The float grid `name` of a .vdb file: its class, voxel size and active voxel count, and the
// range of its values over the active voxels. Empty string on success, else the reason.
std::string inspectVdb(const std::string& path, const std::string& name, VdbGridInfo* info);

// Reads the float grid `name` of a .vdb file back into a dense grid over the index box
// [0, dims) of `like` (same origin and voxel size expected; background outside the active
// voxels). Empty string on success, else the reason (no such file or grid, other voxel size).
std::string readVdbGrid(const std::string& path, const std::string& name, const VoxelGrid& like, VoxelGrid* out,
                        VdbGridInfo* info = nullptr);

}  // namespace exporting
}  // namespace fiv
