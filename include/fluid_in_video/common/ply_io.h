// PLY files of fiv::Mesh (positions, normals, velocities as vx vy vz, visibility, faces).
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <string>

namespace fiv {

// Binary little-endian unless ascii. Returns false (and fills *error) when the file cannot be written.
bool writePly(const std::string& path, const Mesh& mesh, bool ascii = false, std::string* error = nullptr);

// Reads what writePly writes, and ASCII or binary PLY from other tools (float/double x y z,
// optional nx ny nz, vx vy vz, visible; faces as lists of 3 vertex indices; polygons fanned).
bool readPly(const std::string& path, Mesh* mesh, std::string* error = nullptr);

}  // namespace fiv
