// fiv_make_multicam_bag: N calibrated cameras (video + config.xml each) -> /camN/* bag.
#include "bag_maker.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace {

const char* kUsage = R"(usage: fiv_make_multicam_bag --output out.bag
         (--camera VIDEO,CONFIG[,BACKGROUND] ... | --root DIR [--video video.avi] [--background background.avi])
         [--translation_scale K] [--world_up auto|+z|-z] [--truncate] [--fps F] [--start_time S]
         [--max_frames N] [--image_compression none|png|jpeg] [--jpeg_quality Q] [--bag_compression none|lz4|bz2]
  --camera: one per camera, in order (cam1, cam2, ...); VIDEO/BACKGROUND: video files or image folders.
  --root: every DIR/cam*/ folder holding config.xml, with VIDEO (default video.avi) and, when present,
      BACKGROUND (default background.avi; --background none to skip).
  CONFIG: OpenCV FileStorage with CameraMatrix, DistortionCoeffs, Rotation (Rodrigues, world->camera),
      Translation (times --translation_scale to metres; default 0.001, i.e. mm).
  --world_up: which calibration axis is up (auto: the sign that puts the cameras above z = 0).
  --truncate: cut to the shortest camera instead of failing on different frame counts.
Writes /camN/image_raw, /camN/camera_info and /tf_static (fiv_world -> camN_optical, latched).
Exit status 0 on success, 1 on bad input (reason on stderr), 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  fiv::bagtools::Args args;
  std::string error;
  if (!args.parse(argc, argv, &error) || argc == 1 || args.has("help")) {
    if (!error.empty()) std::fprintf(stderr, "fiv_make_multicam_bag: %s\n", error.c_str());
    std::fprintf(stderr, "%s", kUsage);
    return args.has("help") && error.empty() ? 0 : 2;
  }
  fiv::bagtools::MulticamBagOptions o;
  for (const std::string& spec : args.all("camera")) {
    std::stringstream ss(spec);
    std::string part;
    std::vector<std::string> parts;
    while (std::getline(ss, part, ',')) parts.push_back(part);
    if (parts.size() < 2 || parts.size() > 3) {
      std::fprintf(stderr, "fiv_make_multicam_bag: --camera needs VIDEO,CONFIG[,BACKGROUND], got '%s'\n", spec.c_str());
      return 2;
    }
    fiv::bagtools::MulticamInput in;
    in.video = parts[0];
    in.config = parts[1];
    if (parts.size() == 3) in.background = parts[2];
    o.cameras.push_back(in);
  }
  if (args.has("root")) {
    const fs::path root = args.get("root");
    std::error_code ec;
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(root, ec))
      if (e.is_directory() && e.path().filename().string().rfind("cam", 0) == 0 && fs::exists(e.path() / "config.xml"))
        dirs.push_back(e.path());
    if (ec || dirs.empty()) {
      std::fprintf(stderr, "fiv_make_multicam_bag: error: no cam*/config.xml under %s\n", root.c_str());
      return 1;
    }
    std::sort(dirs.begin(), dirs.end());
    const std::string video = args.get("video", "video.avi"), bg = args.get("background", "background.avi");
    for (const auto& d : dirs) {
      fiv::bagtools::MulticamInput in;
      in.name = d.filename().string();
      in.video = (d / video).string();
      in.config = (d / "config.xml").string();
      if (bg != "none" && fs::exists(d / bg)) in.background = (d / bg).string();
      o.cameras.push_back(in);
    }
  }
  o.out.output = args.get("output");
  o.out.image_compression = args.get("image_compression", "none");
  o.out.bag_compression = args.get("bag_compression", "none");
  o.world_up = args.get("world_up", "auto");
  o.truncate = args.has("truncate");
  if (!args.getDouble("fps", &o.out.fps, &error) || !args.getDouble("start_time", &o.out.start_time, &error) ||
      !args.getInt("max_frames", &o.out.max_frames, &error) ||
      !args.getInt("jpeg_quality", &o.out.jpeg_quality, &error) ||
      !args.getDouble("translation_scale", &o.translation_scale, &error)) {
    std::fprintf(stderr, "fiv_make_multicam_bag: %s\n", error.c_str());
    return 2;
  }
  fiv::bagtools::BagSummary s;
  if (!fiv::bagtools::makeMulticamBag(o, &s, &error)) {
    std::fprintf(stderr, "fiv_make_multicam_bag: error: %s\n", error.c_str());
    return 1;
  }
  for (const auto& w : s.warnings) std::fprintf(stderr, "fiv_make_multicam_bag: warning: %s\n", w.c_str());
  std::printf("fiv_make_multicam_bag: wrote %s: %zu cameras, %d frames (%d background) %dx%d at %.3g fps\n",
              o.out.output.c_str(), o.cameras.size(), s.frames, s.background_frames, s.size.width, s.size.height,
              s.fps);
  for (size_t i = 0; i < s.camera_centres.size(); ++i)
    std::printf("  %s centre in fiv_world: %.3f %.3f %.3f m\n",
                o.cameras[i].name.empty() ? ("cam" + std::to_string(i + 1)).c_str() : o.cameras[i].name.c_str(),
                s.camera_centres[i][0], s.camera_centres[i][1], s.camera_centres[i][2]);
  return 0;
}
