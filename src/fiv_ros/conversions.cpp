#include "fiv_ros/conversions.h"

#include <algorithm>
#include <sstream>

namespace fiv {

namespace {
void flatten(const std::vector<Eigen::Vector3f>& in, std::vector<float>* out) {
  out->resize(in.size() * 3);
  for (std::size_t i = 0; i < in.size(); ++i) {
    (*out)[3 * i] = in[i].x();
    (*out)[3 * i + 1] = in[i].y();
    (*out)[3 * i + 2] = in[i].z();
  }
}
void unflatten(const std::vector<float>& in, std::vector<Eigen::Vector3f>* out) {
  out->resize(in.size() / 3);
  for (std::size_t i = 0; i < out->size(); ++i) (*out)[i] = Eigen::Vector3f(in[3 * i], in[3 * i + 1], in[3 * i + 2]);
}
}  // namespace

void meshToMsg(const Mesh& mesh, fluid_in_video::Mesh* msg) {
  flatten(mesh.positions, &msg->positions);
  flatten(mesh.normals, &msg->normals);
  flatten(mesh.velocities, &msg->velocities);
  msg->visible = mesh.visible;
  msg->triangles.resize(mesh.triangles.size() * 3);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) msg->triangles[3 * t + k] = static_cast<std::uint32_t>(mesh.triangles[t][k]);
  }
}

bool msgToMesh(const fluid_in_video::Mesh& msg, Mesh* mesh, std::string* error) {
  std::ostringstream err;
  const std::size_t n = msg.positions.size() / 3;
  if (msg.positions.size() % 3) err << "positions has " << msg.positions.size() << " floats, not a multiple of 3";
  else if (!msg.normals.empty() && msg.normals.size() != 3 * n) err << "normals has " << msg.normals.size() << " floats for " << n << " vertices";
  else if (!msg.velocities.empty() && msg.velocities.size() != 3 * n) err << "velocities has " << msg.velocities.size() << " floats for " << n << " vertices";
  else if (!msg.visible.empty() && msg.visible.size() != n) err << "visible has " << msg.visible.size() << " entries for " << n << " vertices";
  else if (msg.triangles.size() % 3) err << "triangles has " << msg.triangles.size() << " indices, not a multiple of 3";
  if (!err.str().empty()) { if (error) *error = err.str(); return false; }
  *mesh = Mesh();
  unflatten(msg.positions, &mesh->positions);
  unflatten(msg.normals, &mesh->normals);
  unflatten(msg.velocities, &mesh->velocities);
  mesh->visible = msg.visible;
  mesh->triangles.resize(msg.triangles.size() / 3);
  for (std::size_t t = 0; t < mesh->triangles.size(); ++t) {
    mesh->triangles[t] = Eigen::Vector3i(int(msg.triangles[3 * t]), int(msg.triangles[3 * t + 1]), int(msg.triangles[3 * t + 2]));
  }
  const std::string problem = mesh->validate();
  if (!problem.empty()) { if (error) *error = problem; return false; }
  return true;
}

void voxelGridToMsg(const VoxelGrid& grid, fluid_in_video::VoxelGrid* msg) {
  msg->origin.x = grid.origin.x();
  msg->origin.y = grid.origin.y();
  msg->origin.z = grid.origin.z();
  msg->voxel_size = grid.voxel_size;
  for (int k = 0; k < 3; ++k) msg->dimensions[k] = static_cast<std::uint32_t>(grid.dims[k]);
  msg->quantity = grid.quantity;
  msg->background = grid.background;
  msg->data = grid.data;
}

bool msgToVoxelGrid(const fluid_in_video::VoxelGrid& msg, VoxelGrid* grid, std::string* error) {
  VoxelGrid g;
  g.origin = Eigen::Vector3f(float(msg.origin.x), float(msg.origin.y), float(msg.origin.z));
  g.voxel_size = msg.voxel_size;
  g.dims = Eigen::Vector3i(int(msg.dimensions[0]), int(msg.dimensions[1]), int(msg.dimensions[2]));
  g.quantity = msg.quantity;
  g.background = msg.background;
  g.data = msg.data;
  const std::string problem = g.validate();
  if (!problem.empty()) { if (error) *error = problem; return false; }
  *grid = std::move(g);
  return true;
}

void meshToMarker(const Mesh& mesh, MeshColoring coloring, float r, float g, float b, float a,
                  float max_speed, visualization_msgs::Marker* marker) {
  marker->type = visualization_msgs::Marker::TRIANGLE_LIST;
  marker->action = visualization_msgs::Marker::ADD;
  marker->pose.orientation.w = 1.0;
  marker->scale.x = marker->scale.y = marker->scale.z = 1.0;
  marker->color.r = r; marker->color.g = g; marker->color.b = b; marker->color.a = a;
  marker->points.clear();
  marker->colors.clear();
  const bool per_vertex = (coloring == MeshColoring::kVisibility && mesh.hasVisibility()) ||
                          (coloring == MeshColoring::kSpeed && mesh.hasVelocities());
  marker->points.reserve(mesh.triangles.size() * 3);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = mesh.positions[t[k]];
      geometry_msgs::Point pt;
      pt.x = p.x(); pt.y = p.y(); pt.z = p.z();
      marker->points.push_back(pt);
      if (!per_vertex) continue;
      std_msgs::ColorRGBA c;
      c.a = a;
      if (coloring == MeshColoring::kVisibility) {
        const bool measured = mesh.visible[t[k]] != 0;
        c.r = measured ? 0.2f : 1.0f; c.g = measured ? 0.8f : 0.55f; c.b = measured ? 0.2f : 0.1f;
      } else {
        const float s = std::min(1.0f, mesh.velocities[t[k]].norm() / std::max(max_speed, 1e-6f));
        c.r = s; c.g = 0.2f; c.b = 1.0f - s;
      }
      marker->colors.push_back(c);
    }
  }
}

void velocitiesToMarker(const Mesh& mesh, int stride, float scale, visualization_msgs::Marker* marker) {
  marker->type = visualization_msgs::Marker::LINE_LIST;
  marker->action = visualization_msgs::Marker::ADD;
  marker->pose.orientation.w = 1.0;
  marker->scale.x = 0.002;
  marker->color.r = 1.0; marker->color.g = 0.9; marker->color.b = 0.1; marker->color.a = 1.0;
  marker->points.clear();
  if (!mesh.hasVelocities()) return;
  for (std::size_t i = 0; i < mesh.positions.size(); i += std::max(1, stride)) {
    const Eigen::Vector3f& p = mesh.positions[i];
    const Eigen::Vector3f q = p + scale * mesh.velocities[i];
    geometry_msgs::Point a, b;
    a.x = p.x(); a.y = p.y(); a.z = p.z();
    b.x = q.x(); b.y = q.y(); b.z = q.z();
    marker->points.push_back(a);
    marker->points.push_back(b);
  }
}

void densityToMarker(const VoxelGrid& grid, float threshold, visualization_msgs::Marker* marker) {
  marker->type = visualization_msgs::Marker::CUBE_LIST;
  marker->action = visualization_msgs::Marker::ADD;
  marker->pose.orientation.w = 1.0;
  marker->scale.x = marker->scale.y = marker->scale.z = grid.voxel_size;
  marker->color.r = marker->color.g = marker->color.b = 0.8f;
  marker->color.a = 0.3f;
  marker->points.clear();
  marker->colors.clear();
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i) {
        const float d = grid.at(i, j, k);
        if (d < threshold) continue;
        const Eigen::Vector3f c = grid.centre(i, j, k);
        geometry_msgs::Point p;
        p.x = c.x();
        p.y = c.y();
        p.z = c.z();
        marker->points.push_back(p);
        std_msgs::ColorRGBA col;
        col.r = col.g = col.b = 0.85f;
        col.a = std::min(0.8f, 0.2f * d);
        marker->colors.push_back(col);
      }
}

visualization_msgs::MarkerArray objectMarkers(const Mesh& mesh, const std_msgs::Header& header,
                                              const std::string& mesh_ns, int stride, float scale) {
  visualization_msgs::MarkerArray arr;
  arr.markers.resize(2);
  meshToMarker(mesh, MeshColoring::kVisibility, 1, 1, 1, 0.9f, 1.0f, &arr.markers[0]);
  velocitiesToMarker(mesh, stride, scale, &arr.markers[1]);
  const std::string ns[] = {mesh_ns, "object_velocity"};
  for (int i = 0; i < 2; ++i) {
    arr.markers[i].header = header;
    arr.markers[i].ns = ns[i];
    arr.markers[i].id = i;
  }
  return arr;
}

}  // namespace fiv
