// Per-frame export of a run for Blender and Houdini (scripts/blender_import_fiv.py reads it).
// Into one folder, all in the world frame (fiv_world: z up, metres; velocities m/s):
//   objects_<frame>.ply   the closed object meshes, per-vertex velocity as vx vy vz, normals
//   liquid_<frame>.vdb    the liquid's level set (grid "surface", GRID_LEVEL_SET)
//   liquid_<frame>.ply    the liquid's surface mesh
//   smoke_<frame>.vdb     the smoke density (grid "density", GRID_FOG_VOLUME)
//   camera_<frame>.json   K, image size and world pose of the composited camera (camera_json.h)
//   image_<frame>.png     the camera's (rectified) input image, as a backplate
//   scene.json            the frames (index, stamp, files), rewritten after each frame
// <frame> is six digits (000000, 000001, ...): frames are numbered in the order their stamps are
// first seen, which in offline (lockstep) runs is stamp order. Used by the exporter nodelet
// (src/nodes/export_nodelet.cpp) and the batch runner.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/voxel_grid.h"
#include "fluid_in_video/export/camera_json.h"

#include <opencv2/core.hpp>

#include <map>
#include <set>
#include <string>

namespace fiv {
namespace exporting {

struct ExportParams {
  std::string dir;                  // output folder (created)
  std::string world_frame = "fiv_world";  // the frame everything is written in (recorded in scene.json)
  float vdb_half_width = 3.f;       // voxels of the level set's narrow band
  std::string validate() const;
};

class FrameExporter {
 public:
  // Creates params.dir; check ok() / error() before use.
  explicit FrameExporter(const ExportParams& params);
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  // The frame index of a stamp (s); a stamp not seen before gets the next index.
  int frameIndex(double stamp);
  // The file of one kind ("objects", "liquid", "smoke", "camera", "image") of a frame.
  std::string path(const std::string& kind, int frame, const std::string& extension) const;

  // Each writes one file of the frame of `stamp` and records it in scene.json. Empty string on
  // success, else the reason (nothing recorded). An empty mesh is written as a PLY with no faces.
  std::string writeObjects(double stamp, const Mesh& world_mesh);
  // The fluid grid: a "level_set" goes to liquid_<frame>.vdb, a "density" to smoke_<frame>.vdb.
  std::string writeFluidGrid(double stamp, const VoxelGrid& world_grid);
  std::string writeLiquidSurface(double stamp, const Mesh& world_mesh);
  std::string writeCamera(double stamp, CameraExport camera);  // camera.frame is set here
  std::string writeImage(double stamp, const cv::Mat& rgb);     // CV_8UC3 RGB (or mono)

  // scene.json: {"world_frame", "frames": [{"frame", "stamp", "files": [...]}, ...]}.
  std::string writeManifest() const;
  size_t frames() const { return index_.size(); }

 private:
  std::string record(int frame, const std::string& file);

  ExportParams p_;
  std::string error_;
  std::map<double, int> index_;                  // stamp -> frame
  std::map<int, std::set<std::string>> files_;   // frame -> file names
  std::map<int, double> stamp_of_;
};

}  // namespace exporting
}  // namespace fiv
