// fiv_make_multicam_bag: N calibrated cameras (video + config.xml each) -> /camN/* bag.
#include "bag_maker.h"
#include "tools/common/cli.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace {

const char* kSynopsis = R"(usage: fiv_make_multicam_bag --output out.bag
         (--camera VIDEO,CONFIG[,BACKGROUND] ... | --root DIR [--video video.avi] [--background background.avi])
         [options]
  VIDEO/BACKGROUND: video files or image folders.
  CONFIG: OpenCV FileStorage with CameraMatrix, DistortionCoeffs, Rotation (Rodrigues, world->camera),
      Translation (times --translation_scale to metres; default 0.001, i.e. mm).
Writes /camN/image_raw, /camN/camera_info and /tf_static (fiv_world -> camN_optical, latched).
Exit status 0 on success, 1 on bad input (reason on stderr), 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace po = fiv::cli::po;
  fiv::bagtools::MulticamBagOptions o;
  std::vector<std::string> camera_specs;
  std::string root, video = "video.avi", bg = "background.avi";
  fiv::cli::Parser cli("fiv_make_multicam_bag", kSynopsis);
  cli.add()
      ("output", po::value(&o.out.output)->required(), "bag to write (replaced)")
      ("camera", po::value(&camera_specs), "VIDEO,CONFIG[,BACKGROUND] of one camera; repeat, in order (cam1, cam2, ...)")
      ("root", po::value(&root), "every DIR/cam*/ folder holding config.xml, with --video and, when present, --background")
      ("video", po::value(&video)->default_value(video), "with --root: the video file name in each camera folder")
      ("background", po::value(&bg)->default_value(bg), "with --root: the empty-scene clip's name (none: skip)")
      ("translation_scale", po::value(&o.translation_scale)->default_value(o.translation_scale),
       "config Translation units to metres")
      ("world_up", po::value(&o.world_up)->default_value(o.world_up),
       "auto | +z | -z: which calibration axis is up (auto: the sign that puts the cameras above z = 0)")
      ("truncate", po::bool_switch(&o.truncate), "cut to the shortest camera instead of failing on different frame counts")
      ("fps", po::value(&o.out.fps)->default_value(o.out.fps), "stamps' frame rate (0: the video's, else 15)")
      ("start_time", po::value(&o.out.start_time)->default_value(o.out.start_time), "first stamp (s)")
      ("max_frames", po::value(&o.out.max_frames)->default_value(o.out.max_frames),
       "at most this many non-background frames (0: all)")
      ("image_compression", po::value(&o.out.image_compression)->default_value(o.out.image_compression),
       "none | png | jpeg")
      ("jpeg_quality", po::value(&o.out.jpeg_quality)->default_value(o.out.jpeg_quality), "1..100")
      ("bag_compression", po::value(&o.out.bag_compression)->default_value(o.out.bag_compression),
       "none | lz4 | bz2");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (camera_specs.empty() && root.empty()) return cli.usageError("give --camera ... or --root DIR");
  std::string error;
  for (const std::string& spec : camera_specs) {
    std::stringstream ss(spec);
    std::string part;
    std::vector<std::string> parts;
    while (std::getline(ss, part, ',')) parts.push_back(part);
    if (parts.size() < 2 || parts.size() > 3)
      return cli.usageError("--camera needs VIDEO,CONFIG[,BACKGROUND], got '" + spec + "'");
    fiv::bagtools::MulticamInput in;
    in.video = parts[0];
    in.config = parts[1];
    if (parts.size() == 3) in.background = parts[2];
    o.cameras.push_back(in);
  }
  if (!root.empty()) {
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
    for (const auto& d : dirs) {
      fiv::bagtools::MulticamInput in;
      in.name = d.filename().string();
      in.video = (d / video).string();
      in.config = (d / "config.xml").string();
      if (bg != "none" && fs::exists(d / bg)) in.background = (d / bg).string();
      o.cameras.push_back(in);
    }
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
