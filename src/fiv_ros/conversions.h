// Conversions between the core's plain types and ROS messages (the only place that knows both).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>

namespace fiv {

void meshToMsg(const Mesh& mesh, fluid_in_video::Mesh* msg);
// False (with the reason in *error) when array sizes disagree or an index is out of range.
bool msgToMesh(const fluid_in_video::Mesh& msg, Mesh* mesh, std::string* error = nullptr);

void voxelGridToMsg(const VoxelGrid& grid, fluid_in_video::VoxelGrid* msg);
bool msgToVoxelGrid(const fluid_in_video::VoxelGrid& msg, VoxelGrid* grid, std::string* error = nullptr);

// How meshToMarker colours the triangles.
enum class MeshColoring {
  kUniform,     // the given colour
  kVisibility,  // measured vertices green, completed ones orange
  kSpeed,       // blue (still) to red (>= max_speed)
};

// TRIANGLE_LIST marker for rviz; header copied from the mesh message's header by the caller.
void meshToMarker(const Mesh& mesh, MeshColoring coloring, float r, float g, float b, float a,
                  float max_speed, visualization_msgs::Marker* marker);

// LINE_LIST marker with one arrow shaft per vertex (every stride-th), length = velocity * scale.
void velocitiesToMarker(const Mesh& mesh, int stride, float scale, visualization_msgs::Marker* marker);

// CUBE_LIST marker of the cells of a density grid above `threshold` (grey, alpha from the density).
void densityToMarker(const VoxelGrid& grid, float threshold, visualization_msgs::Marker* marker);

// An object mesh for rviz (completion, visual hull): the mesh coloured by visibility (ns
// `mesh_ns`, id 0) and its velocity arrows (ns object_velocity, id 1), both stamped `header`.
visualization_msgs::MarkerArray objectMarkers(const Mesh& mesh, const std_msgs::Header& header,
                                              const std::string& mesh_ns, int stride, float scale);

}  // namespace fiv
