// Turns real footage (video files or image folders) and a calibration into a bag that follows
// the input contract of shared/DESIGN.md. Used by fiv_make_bag, fiv_make_multicam_bag and the
// unit tests (rosbag needs no master).
#pragma once

#include "fluid_in_video/video/calibration.h"
#include "fluid_in_video/video/uncalibrated_rectify.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace bagtools {

// Options shared by both makers.
struct BagOutputOptions {
  std::string output;                 // bag file to write (replaced)
  double fps = 0.0;                   // frames/s of the stamps; 0 = the video's own rate, else 15
  double start_time = 1.0;            // s, stamp of the first frame (ROS time 0 means "unset")
  int max_frames = 0;                 // 0 = all; else at most this many non-background frames
  std::string image_compression = "none";  // none | png | jpeg: sensor_msgs/CompressedImage on <topic>/compressed
  int jpeg_quality = 90;              // 1..100
  std::string bag_compression = "none";    // none | lz4 | bz2 (rosbag chunk compression)
  std::string validate() const;
};

struct StereoBagOptions {
  BagOutputOptions out;
  std::string left, right;                        // video files or image folders
  std::string left_background, right_background;  // optional empty-scene clips, prepended
  std::string left_info, right_info;              // ROS camera_info YAML per camera, or ...
  std::string stereo_calibration;                 // ... an OpenCV stereoCalibrate YAML/XML
  video::StereoRectifyParams rectify;             // for stereo_calibration
  double camera_height = 1.5;                     // m, fiv_world origin below the left camera
  double camera_pitch_deg = 0.0;                  // deg, camera tilted down from horizontal
  // No calibration at all (uncalibrated_rectify.h): rectified from the background frames (the
  // background clips, else the first uncalibrated_frames pairs), focal from uncal.hfov_deg, scale
  // from uncal.baseline; the bag holds the rectified images. Depth is approximate.
  bool uncalibrated = false;
  video::UncalibratedParams uncal;
  int uncalibrated_frames = 5;
  std::string validate() const;
};

struct MulticamInput {
  std::string video;       // video file or image folder
  std::string config;      // config.xml (K, distortion, Rodrigues rotation, translation)
  std::string background;  // optional empty-scene clip
  std::string name;        // topic / frame prefix (camN), defaults to cam<index+1>
};

struct MulticamBagOptions {
  BagOutputOptions out;
  std::vector<MulticamInput> cameras;
  double translation_scale = 0.001;   // config Translation units to metres (the dataset is in mm)
  std::string world_up = "auto";      // +z | -z | auto: the world axis that points up (auto: the
                                      // sign that puts the mean camera centre above z = 0)
  bool truncate = false;              // different frame counts: cut to the shortest instead of failing
  std::string validate() const;
};

struct BagSummary {
  int frames = 0;             // frames (pairs / camera sets) written, background included
  int background_frames = 0;
  cv::Size size;
  double fps = 0.0;
  double baseline = 0.0;      // m (stereo)
  std::vector<cv::Vec3d> camera_centres;  // m, fiv_world (multicam)
  video::UncalibratedRectification uncalibrated;  // stereo --uncalibrated: what was estimated
  std::vector<std::string> warnings;
};

// False, with the reason in *error (and no bag left behind), for a missing file, mismatched
// frame counts or sizes, a calibration that does not parse or does not match the images.
bool makeStereoBag(const StereoBagOptions& options, BagSummary* summary, std::string* error);
bool makeMulticamBag(const MulticamBagOptions& options, BagSummary* summary, std::string* error);

}  // namespace bagtools
}  // namespace fiv
