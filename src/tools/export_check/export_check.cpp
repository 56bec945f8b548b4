// fiv_export_check: reads every file of an export folder (launch export_dir:=, fiv_batch --export)
// back and says what it holds; exit 1 when a file does not read back or a requirement fails.
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/export/camera_json.h"
#include "fluid_in_video/export/vdb_export.h"
#include "tools/common/cli.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace {

const char* kSynopsis = R"(usage: fiv_export_check --dir DIR [--frames N] [--min_objects N] [--min_liquid N] [--min_smoke N]
                        [--require camera,image]
  Reads DIR/scene.json and every file it lists back: object and liquid PLY (readPly; object meshes
  closed, with a velocity per vertex), liquid / smoke .vdb (OpenVDB: a level set "surface" / a fog
  volume "density", values finite), camera JSON (K, size, orthonormal pose), image PNG (the camera's
  size). Exit status 0 when all of it reads back and the counts are met, 1 otherwise, 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  namespace fs = std::filesystem;
  std::string dir, require;
  int frames = -1, min_objects = 0, min_liquid = 0, min_smoke = 0;
  fiv::cli::Parser cli("fiv_export_check", kSynopsis);
  cli.add()("dir", po::value(&dir)->required(), "export folder")(
      "frames", po::value(&frames), "exactly this many frames in scene.json")(
      "min_objects", po::value(&min_objects), "at least this many non-empty object meshes")(
      "min_liquid", po::value(&min_liquid), "at least this many liquid level sets with liquid inside")(
      "min_smoke", po::value(&min_smoke), "at least this many smoke grids with density")(
      "require", po::value(&require), "kinds every frame must have (comma separated: camera, image)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;

  std::vector<std::string> failures;
  auto fail = [&](const std::string& s) {
    failures.push_back(s);
    std::fprintf(stderr, "fiv_export_check: %s\n", s.c_str());
  };
  cv::FileStorage manifest;
  try {
    manifest.open((fs::path(dir) / "scene.json").string(), cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
  } catch (const cv::Exception& e) {
    fail(std::string("scene.json: ") + e.what());
  }
  if (!manifest.isOpened()) {
    std::fprintf(stderr, "fiv_export_check: no readable %s/scene.json\n", dir.c_str());
    return 1;
  }
  const cv::FileNode list = manifest["frames"];
  std::map<std::string, int> count;  // kind -> files read back
  int objects_nonempty = 0, objects_closed = 0, objects_velocity = 0, liquid_inside = 0, smoke_dense = 0;
  std::map<int, std::pair<int, int>> camera_size;
  for (size_t i = 0; i < list.size(); ++i) {
    const int frame = static_cast<int>(list[i]["frame"]);
    const cv::FileNode files = list[i]["files"];
    std::vector<std::string> kinds;
    for (size_t k = 0; k < files.size(); ++k) {
      const std::string name = static_cast<std::string>(files[k]);
      const std::string path = (fs::path(dir) / name).string();
      const std::string kind = name.substr(0, name.find('_')) + fs::path(name).extension().string();
      kinds.push_back(name.substr(0, name.find('_')));
      std::string err;
      if (kind == "objects.ply" || kind == "liquid.ply") {
        fiv::Mesh m;
        if (!fiv::readPly(path, &m, &err)) { fail(name + ": " + err); continue; }
        if (kind == "objects.ply" && !m.empty()) {
          ++objects_nonempty;
          objects_closed += fiv::analyzeTopology(m).closed();
          objects_velocity += m.hasVelocities();
          if (!m.hasVelocities()) fail(name + ": object mesh without per-vertex velocities");
        }
      } else if (kind == "liquid.vdb" || kind == "smoke.vdb") {
        const bool liquid = kind == "liquid.vdb";
        fiv::exporting::VdbGridInfo info;
        err = fiv::exporting::inspectVdb(path, liquid ? "surface" : "density", &info);
        if (!err.empty()) { fail(name + ": " + err); continue; }
        if (info.grid_class != (liquid ? "level set" : "fog volume"))
          fail(name + ": grid class " + info.grid_class);
        if (!std::isfinite(info.min_active) || !std::isfinite(info.max_active) || !(info.voxel_size > 0))
          fail(name + ": values or voxel size not finite");
        if (liquid && info.min_active < 0) ++liquid_inside;
        if (!liquid && info.max_active > 0) ++smoke_dense;
      } else if (kind == "camera.json") {
        fiv::exporting::CameraExport c;
        if (!fiv::exporting::readCameraJson(path, &c, &err)) { fail(name + ": " + err); continue; }
        if (c.frame != frame) fail(name + ": frame " + std::to_string(c.frame) + " in a file of frame " + std::to_string(frame));
        camera_size[frame] = {c.width, c.height};
      } else if (kind == "image.png") {
        const cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
        if (img.empty()) { fail(name + ": does not decode"); continue; }
        auto cs = camera_size.find(frame);
        if (cs != camera_size.end() && (img.cols != cs->second.first || img.rows != cs->second.second))
          fail(name + ": image size differs from the camera's");
      } else {
        fail(name + ": unknown file kind");
        continue;
      }
      ++count[kind];
    }
    for (std::string r = require + ","; r.find(',') != std::string::npos; r.erase(0, r.find(',') + 1)) {
      const std::string want = r.substr(0, r.find(','));
      if (!want.empty() && std::find(kinds.begin(), kinds.end(), want) == kinds.end())
        fail("frame " + std::to_string(frame) + " has no " + want + " file");
    }
  }
  if (frames >= 0 && static_cast<int>(list.size()) != frames)
    fail("scene.json lists " + std::to_string(list.size()) + " frames, expected " + std::to_string(frames));
  if (objects_nonempty < min_objects) fail("only " + std::to_string(objects_nonempty) + " non-empty object meshes");
  if (objects_closed < objects_nonempty) fail(std::to_string(objects_nonempty - objects_closed) + " object meshes not closed");
  if (liquid_inside < min_liquid) fail("only " + std::to_string(liquid_inside) + " liquid level sets with liquid inside");
  if (smoke_dense < min_smoke) fail("only " + std::to_string(smoke_dense) + " smoke grids with density");
  std::printf("fiv_export_check: %s: %zu frames; camera.json %d, image.png %d, objects.ply %d (%d non-empty, %d closed, "
              "%d with velocities), liquid.vdb %d (%d with liquid), liquid.ply %d, smoke.vdb %d (%d with density); %s\n",
              dir.c_str(), list.size(), count["camera.json"], count["image.png"], count["objects.ply"], objects_nonempty,
              objects_closed, objects_velocity, count["liquid.vdb"], liquid_inside, count["liquid.ply"],
              count["smoke.vdb"], smoke_dense, failures.empty() ? "every file read back" : "FAILED");
  return failures.empty() ? 0 : 1;
}
