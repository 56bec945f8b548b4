// The fluid stage's only contact with OpenVDB (all of it in src/core/fluid/vdb_bridge.cpp, to keep
// the heavy headers in one translation unit): mesh -> solid SDF + extended velocity, level set ->
// surface mesh, .vdb export. Only std, Eigen and fiv types here.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/fluid/mac_grid.h"

#include <string>

namespace fiv {
namespace fluid {

// Rasterizes a closed, outward-oriented mesh (world frame, same frame as the grid) onto `grid`:
// signed distance at the nodes by OpenVDB meshToVolume (interior filled, exterior band of
// `band_voxels`; farther nodes get +band), and the mesh's vertex velocities (zero when absent)
// extended off the surface by OpenVDB FastSweeping sdfToSdfAndExt, sampled at the faces.
// The closest-triangle velocity (barycentric) is the extension's boundary value.
// Returns an empty string on success, else the reason (empty/open mesh, NaN, outside the grid);
// *out is left untouched on failure.
std::string rasterizeSolid(const Mesh& mesh, const GridSpec& grid, SolidField* out, int band_voxels = 4);

// Inside test of a closed mesh at the cell centres: *inside(i,j,k) = 1 where the centre's signed
// distance is negative (used to seed initial volumes given as meshes).
std::string meshInsideCells(const Mesh& mesh, const GridSpec& grid, Array3<unsigned char>* inside);

// Zero iso-surface of a cell-centred level set (negative inside) by OpenVDB volumeToMesh
// (quads split into triangles), outward oriented, with vertex normals, in the grid's frame.
// The domain walls are solid: the level set is extended one cell beyond them and the mesh is
// clamped to the domain box, so liquid against a wall is closed on the wall plane.
Mesh levelSetToMesh(const Array3f& phi_cells, const GridSpec& grid);

// Re-initializes a cell-centred level set (negative inside) to a signed distance (m) by OpenVDB
// FastSweeping sdfToSdf, clamped to +-band_voxels*dx. No zero crossing: left as it is.
void redistance(const GridSpec& grid, Array3f* phi_cells, int band_voxels = 4);

// Writes the named cell-centred scalar fields (index space offset by half a cell, voxel size dx)
// into one .vdb file; a field named "level_set" is written as a level set grid class, others as
// fog volumes. Returns an empty string on success, else the reason.
std::string writeVdb(const std::string& path, const GridSpec& grid,
                     const std::vector<std::pair<std::string, const Array3f*>>& fields);

}  // namespace fluid
}  // namespace fiv
