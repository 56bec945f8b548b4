// fiv_make_bag: left/right video files or image folders + calibration -> contract bag.
#include "bag_maker.h"

#include <cstdio>

namespace {

const char* kUsage = R"(usage: fiv_make_bag --left L --right R --output out.bag
         (--left_info left.yaml --right_info right.yaml | --stereo_calibration stereo.yml)
         [--left_background LB --right_background RB] [--fps F] [--start_time S] [--max_frames N]
         [--image_compression none|png|jpeg] [--jpeg_quality Q] [--bag_compression none|lz4|bz2]
         [--alpha A] [--translation_scale K] [--camera_height H] [--camera_pitch_deg P]
  L, R, LB, RB: video files (anything OpenCV decodes) or folders of images (sorted by name).
  --left_info/--right_info: ROS camera_info YAML (camera_calibration_parsers format), rectified
      (right P[3] = -fx*baseline).
  --stereo_calibration: OpenCV stereoCalibrate YAML/XML (K1 D1 K2 D2 R T, image size);
      rectified here with cv::stereoRectify (--alpha, default 0; --translation_scale, default 1
      = T in metres, 0.001 for mm).
  --fps: stamps' frame rate (default: the video's, else 15). --start_time: first stamp (s, 1).
  --camera_height (m, 1.5) / --camera_pitch_deg (deg down, 0): fiv_world -> stereo_left_optical.
Writes /stereo/{left,right}/image_raw (rgb8, or <topic>/compressed), /stereo/{left,right}/camera_info,
/tf_static (latched). Exit status 0 on success, 1 on bad input (reason on stderr), 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  fiv::bagtools::Args args;
  std::string error;
  if (!args.parse(argc, argv, &error) || argc == 1 || args.has("help")) {
    if (!error.empty()) std::fprintf(stderr, "fiv_make_bag: %s\n", error.c_str());
    std::fprintf(stderr, "%s", kUsage);
    return args.has("help") && error.empty() ? 0 : 2;
  }
  fiv::bagtools::StereoBagOptions o;
  o.left = args.get("left");
  o.right = args.get("right");
  o.left_background = args.get("left_background");
  o.right_background = args.get("right_background");
  o.left_info = args.get("left_info");
  o.right_info = args.get("right_info");
  o.stereo_calibration = args.get("stereo_calibration");
  o.out.output = args.get("output");
  o.out.image_compression = args.get("image_compression", "none");
  o.out.bag_compression = args.get("bag_compression", "none");
  if (!args.getDouble("fps", &o.out.fps, &error) || !args.getDouble("start_time", &o.out.start_time, &error) ||
      !args.getInt("max_frames", &o.out.max_frames, &error) ||
      !args.getInt("jpeg_quality", &o.out.jpeg_quality, &error) || !args.getDouble("alpha", &o.rectify.alpha, &error) ||
      !args.getDouble("translation_scale", &o.rectify.translation_scale, &error) ||
      !args.getDouble("camera_height", &o.camera_height, &error) ||
      !args.getDouble("camera_pitch_deg", &o.camera_pitch_deg, &error)) {
    std::fprintf(stderr, "fiv_make_bag: %s\n", error.c_str());
    return 2;
  }
  fiv::bagtools::BagSummary s;
  if (!fiv::bagtools::makeStereoBag(o, &s, &error)) {
    std::fprintf(stderr, "fiv_make_bag: error: %s\n", error.c_str());
    return 1;
  }
  for (const auto& w : s.warnings) std::fprintf(stderr, "fiv_make_bag: warning: %s\n", w.c_str());
  std::printf("fiv_make_bag: wrote %s: %d pairs (%d background) %dx%d at %.3g fps, baseline %.4f m\n",
              o.out.output.c_str(), s.frames, s.background_frames, s.size.width, s.size.height, s.fps, s.baseline);
  return 0;
}
