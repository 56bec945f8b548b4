#include "fluid_in_video/export/frame_exporter.h"

#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/export/vdb_export.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace fiv {
namespace exporting {

std::string ExportParams::validate() const {
  if (dir.empty()) return "export dir is empty";
  if (!(vdb_half_width > 0)) return "vdb_half_width must be > 0 voxels";
  return "";
}

FrameExporter::FrameExporter(const ExportParams& params) : p_(params) {
  error_ = p_.validate();
  if (!error_.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(p_.dir, ec);
  if (ec || !std::filesystem::is_directory(p_.dir)) error_ = "cannot create " + p_.dir + ": " + ec.message();
}

int FrameExporter::frameIndex(double stamp) {
  auto it = index_.find(stamp);
  if (it != index_.end()) return it->second;
  const int frame = static_cast<int>(index_.size());
  index_.emplace(stamp, frame);
  stamp_of_[frame] = stamp;
  return frame;
}

std::string FrameExporter::path(const std::string& kind, int frame, const std::string& extension) const {
  char name[64];
  std::snprintf(name, sizeof(name), "%s_%06d.%s", kind.c_str(), frame, extension.c_str());
  return (std::filesystem::path(p_.dir) / name).string();
}

std::string FrameExporter::record(int frame, const std::string& file) {
  files_[frame].insert(std::filesystem::path(file).filename().string());
  return writeManifest();
}

std::string FrameExporter::writeObjects(double stamp, const Mesh& world_mesh) {
  if (!ok()) return error_;
  const int frame = frameIndex(stamp);
  const std::string file = path("objects", frame, "ply");
  std::string err;
  if (!writePly(file, world_mesh, false, &err)) return err;
  return record(frame, file);
}

std::string FrameExporter::writeFluidGrid(double stamp, const VoxelGrid& world_grid) {
  if (!ok()) return error_;
  const bool liquid = world_grid.quantity == "level_set";
  if (!liquid && world_grid.quantity != "density")
    return "fluid grid quantity '" + world_grid.quantity + "' is neither level_set nor density";
  const int frame = frameIndex(stamp);
  const std::string file = path(liquid ? "liquid" : "smoke", frame, "vdb");
  const std::string err = writeVoxelGridVdb(file, world_grid, liquid ? "surface" : "density", p_.vdb_half_width);
  if (!err.empty()) return err;
  return record(frame, file);
}

std::string FrameExporter::writeLiquidSurface(double stamp, const Mesh& world_mesh) {
  if (!ok()) return error_;
  const int frame = frameIndex(stamp);
  const std::string file = path("liquid", frame, "ply");
  std::string err;
  if (!writePly(file, world_mesh, false, &err)) return err;
  return record(frame, file);
}

std::string FrameExporter::writeCamera(double stamp, CameraExport camera) {
  if (!ok()) return error_;
  const int frame = frameIndex(stamp);
  camera.frame = frame;
  camera.stamp = stamp;
  camera.world_frame = p_.world_frame;
  const std::string file = path("camera", frame, "json");
  std::string err;
  if (!writeCameraJson(file, camera, &err)) return err;
  return record(frame, file);
}

std::string FrameExporter::writeImage(double stamp, const cv::Mat& rgb) {
  if (!ok()) return error_;
  if (rgb.empty() || rgb.depth() != CV_8U || (rgb.channels() != 3 && rgb.channels() != 1))
    return "image must be a non-empty 8-bit RGB or mono image";
  const int frame = frameIndex(stamp);
  const std::string file = path("image", frame, "png");
  cv::Mat bgr;
  if (rgb.channels() == 3) cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  else bgr = rgb;
  if (!cv::imwrite(file, bgr)) return "cannot write " + file;
  return record(frame, file);
}

std::string FrameExporter::writeManifest() const {
  std::ostringstream o;
  o << std::setprecision(17) << "{\n  \"format\": \"fluid_in_video export 1\",\n  \"world_frame\": \"" << p_.world_frame
    << "\",\n  \"units\": \"metres, m/s\",\n  \"frames\": [";
  bool first = true;
  for (const auto& kv : stamp_of_) {
    o << (first ? "\n" : ",\n") << "    {\"frame\": " << kv.first << ", \"stamp\": " << kv.second << ", \"files\": [";
    first = false;
    auto f = files_.find(kv.first);
    if (f != files_.end()) {
      bool first_file = true;
      for (const auto& name : f->second) o << (first_file ? "" : ", ") << '"' << name << '"', first_file = false;
    }
    o << "]}";
  }
  o << "\n  ]\n}\n";
  const std::string file = (std::filesystem::path(p_.dir) / "scene.json").string();
  const std::string tmp = file + ".tmp";
  {
    std::ofstream f(tmp);
    if (!(f << o.str()) || !f.flush()) return "cannot write " + tmp;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);  // never a half-written manifest
  return ec ? "cannot write " + file + ": " + ec.message() : "";
}

}  // namespace exporting
}  // namespace fiv
