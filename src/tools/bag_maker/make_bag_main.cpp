// fiv_make_bag: left/right video files or image folders + calibration -> contract bag.
#include "bag_maker.h"
#include "tools/common/cli.h"

#include <cstdio>

namespace {

const char* kSynopsis = R"(usage: fiv_make_bag --left L --right R --output out.bag
         (--left_info left.yaml --right_info right.yaml | --stereo_calibration stereo.yml |
          --uncalibrated --hfov_deg H --baseline B) [options]
  L, R (and the backgrounds): video files (anything OpenCV decodes) or folders of images (sorted by name).
Writes /stereo/{left,right}/image_raw (rgb8, or <topic>/compressed), /stereo/{left,right}/camera_info,
/tf_static (latched). Exit status 0 on success, 1 on bad input (reason on stderr), 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  fiv::bagtools::StereoBagOptions o;
  fiv::cli::Parser cli("fiv_make_bag", kSynopsis);
  cli.add()
      ("left", po::value(&o.left)->required(), "left video file or image folder")
      ("right", po::value(&o.right)->required(), "right video file or image folder")
      ("output", po::value(&o.out.output)->required(), "bag to write (replaced)")
      ("left_info", po::value(&o.left_info), "left ROS camera_info YAML (camera_calibration_parsers format), rectified")
      ("right_info", po::value(&o.right_info), "right camera_info YAML, rectified (P[3] = -fx*baseline)")
      ("stereo_calibration", po::value(&o.stereo_calibration),
       "OpenCV stereoCalibrate YAML/XML (K1 D1 K2 D2 R T, image size), rectified here with cv::stereoRectify")
      ("left_background", po::value(&o.left_background), "empty-scene clip of the left camera, played first")
      ("right_background", po::value(&o.right_background), "empty-scene clip of the right camera")
      ("fps", po::value(&o.out.fps)->default_value(o.out.fps), "stamps' frame rate (0: the video's, else 15)")
      ("start_time", po::value(&o.out.start_time)->default_value(o.out.start_time), "first stamp (s)")
      ("max_frames", po::value(&o.out.max_frames)->default_value(o.out.max_frames),
       "at most this many non-background pairs (0: all)")
      ("image_compression", po::value(&o.out.image_compression)->default_value(o.out.image_compression),
       "none | png | jpeg (sensor_msgs/CompressedImage on <topic>/compressed)")
      ("jpeg_quality", po::value(&o.out.jpeg_quality)->default_value(o.out.jpeg_quality), "1..100")
      ("bag_compression", po::value(&o.out.bag_compression)->default_value(o.out.bag_compression),
       "none | lz4 | bz2")
      ("alpha", po::value(&o.rectify.alpha)->default_value(o.rectify.alpha), "cv::stereoRectify alpha")
      ("translation_scale", po::value(&o.rectify.translation_scale)->default_value(o.rectify.translation_scale),
       "T of --stereo_calibration times this is metres (0.001 for mm)")
      ("camera_height", po::value(&o.camera_height)->default_value(o.camera_height),
       "m, fiv_world origin below the left camera")
      ("camera_pitch_deg", po::value(&o.camera_pitch_deg)->default_value(o.camera_pitch_deg),
       "deg, camera tilted down from horizontal")
      ("uncalibrated", po::bool_switch(&o.uncalibrated),
       "no calibration: rectify from feature matches on the background frames (approximate depth)")
      ("hfov_deg", po::value(&o.uncal.hfov_deg)->default_value(o.uncal.hfov_deg),
       "--uncalibrated: horizontal field of view of both cameras (deg)")
      ("baseline", po::value(&o.uncal.baseline), "--uncalibrated: distance between the cameras (m)")
      ("uncalibrated_frames", po::value(&o.uncalibrated_frames)->default_value(o.uncalibrated_frames),
       "--uncalibrated without background clips: the first this many pairs show the empty scene");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  fiv::bagtools::BagSummary s;
  std::string error;
  if (!fiv::bagtools::makeStereoBag(o, &s, &error)) {
    std::fprintf(stderr, "fiv_make_bag: error: %s\n", error.c_str());
    return 1;
  }
  for (const auto& w : s.warnings) std::fprintf(stderr, "fiv_make_bag: warning: %s\n", w.c_str());
  std::printf("fiv_make_bag: wrote %s: %d pairs (%d background) %dx%d at %.3g fps, baseline %.4f m\n",
              o.out.output.c_str(), s.frames, s.background_frames, s.size.width, s.size.height, s.fps, s.baseline);
  return 0;
}
