// The export stage's only contact with OpenVDB.
#include "fluid_in_video/export/vdb_export.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace fiv {
namespace exporting {

namespace {

void initVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr transformOf(const VoxelGrid& g) {
  openvdb::math::Transform::Ptr t = openvdb::math::Transform::createLinearTransform(g.voxel_size);
  t->postTranslate(openvdb::Vec3d(g.origin.x(), g.origin.y(), g.origin.z()));
  return t;
}

}  // namespace

std::string writeVoxelGridVdb(const std::string& path, const VoxelGrid& grid, const std::string& name,
                              float half_width, float fog_threshold) {
  const std::string bad = grid.validate();
  if (!bad.empty()) return "grid: " + bad;
  if (!(half_width > 0)) return "half_width must be > 0 voxels";
  initVdb();
  const bool level_set = grid.quantity == "level_set";
  const float band = half_width * grid.voxel_size;
  openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(level_set ? band : 0.f);
  g->setTransform(transformOf(grid));
  g->setName(name);
  g->setGridClass(level_set ? openvdb::GRID_LEVEL_SET : openvdb::GRID_FOG_VOLUME);
  openvdb::FloatGrid::Accessor acc = g->getAccessor();
  for (int z = 0; z < grid.dims.z(); ++z)
    for (int y = 0; y < grid.dims.y(); ++y)
      for (int x = 0; x < grid.dims.x(); ++x) {
        const float v = grid.at(x, y, z);
        if (!std::isfinite(v)) continue;
        if (level_set) {
          if (std::fabs(v) < band) acc.setValue(openvdb::Coord(x, y, z), v);
        } else if (v > fog_threshold) {
          acc.setValue(openvdb::Coord(x, y, z), v);
        }
      }
  if (level_set) openvdb::tools::signedFloodFill(g->tree());
  openvdb::tools::prune(g->tree());
  try {
    openvdb::io::File file(path);
    file.write({g});
    file.close();
  } catch (const std::exception& e) {
    return "cannot write " + path + ": " + e.what();
  }
  return "";
}

namespace {

std::string readFloatGrid(const std::string& path, const std::string& name, openvdb::FloatGrid::Ptr* grid) {
  initVdb();
  try {
    openvdb::io::File file(path);
    file.open();
    if (!file.hasGrid(name)) return path + " has no grid named " + name;
    *grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(name));
    file.close();
  } catch (const std::exception& e) {
    return "cannot read " + path + ": " + e.what();
  }
  return *grid ? "" : path + ": grid " + name + " is not a float grid";
}

void describe(const openvdb::FloatGrid& g, VdbGridInfo* info) {
  info->name = g.getName();
  info->grid_class = openvdb::GridBase::gridClassToString(g.getGridClass());
  info->voxel_size = g.voxelSize()[0];
  info->active_voxels = static_cast<long>(g.activeVoxelCount());
  bool first = true;
  for (auto it = g.cbeginValueOn(); it; ++it) {
    const float v = *it;
    info->min_active = first ? v : std::min(info->min_active, v);
    info->max_active = first ? v : std::max(info->max_active, v);
    first = false;
  }
}

}  // namespace

std::string inspectVdb(const std::string& path, const std::string& name, VdbGridInfo* info) {
  openvdb::FloatGrid::Ptr g;
  const std::string err = readFloatGrid(path, name, &g);
  if (err.empty()) describe(*g, info);
  return err;
}

std::string readVdbGrid(const std::string& path, const std::string& name, const VoxelGrid& like, VoxelGrid* out,
                        VdbGridInfo* info) {
  openvdb::FloatGrid::Ptr g;
  const std::string err = readFloatGrid(path, name, &g);
  if (!err.empty()) return err;
  const double dx = g->voxelSize()[0];
  if (std::fabs(dx - like.voxel_size) > 1e-6 * std::max(1.0, double(like.voxel_size)))
    return path + ": voxel size " + std::to_string(dx) + " m, expected " + std::to_string(like.voxel_size);
  VoxelGrid r;
  r.origin = like.origin;
  r.voxel_size = like.voxel_size;
  r.quantity = like.quantity;
  r.background = g->background();
  r.resize(like.dims, g->background());
  const openvdb::Vec3d o = g->transform().indexToWorld(openvdb::Vec3d(0, 0, 0));
  const openvdb::Coord shift(static_cast<int>(std::lround((o[0] - like.origin.x()) / dx)),
                             static_cast<int>(std::lround((o[1] - like.origin.y()) / dx)),
                             static_cast<int>(std::lround((o[2] - like.origin.z()) / dx)));
  openvdb::FloatGrid::ConstAccessor acc = g->getConstAccessor();
  for (int z = 0; z < r.dims.z(); ++z)
    for (int y = 0; y < r.dims.y(); ++y)
      for (int x = 0; x < r.dims.x(); ++x) r.at(x, y, z) = acc.getValue(openvdb::Coord(x, y, z) - shift);
  if (info) describe(*g, info);
  *out = std::move(r);
  return "";
}

}  // namespace exporting
}  // namespace fiv
