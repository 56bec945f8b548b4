// The stereo pairs of a contract bag (shared/DESIGN.md) as pipeline frames, in stamp order,
// without a ROS master: left/right images paired by identical stamp (an image without partner
// is reported, as the exact-time synchronisers drop it), camera_info -> StereoCamera, images
// rectified as image_proc/rectify does when camera_info has distortion or a rotation, rgb8.
// Also the static transform world <- stereo_left_optical from /tf_static.
#pragma once

#include "fluid_in_video/pipeline/offline_pipeline.h"

#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <string>

namespace fiv {
namespace batch {

class BagFrames {
 public:
  // False with *error when the bag cannot be opened.
  bool open(const std::string& path, std::string* error);
  BagFrames();
  ~BagFrames();
  int pairs() const;  // left images in the bag
  // The transform from /tf_static; false (identity) when the bag has none, the reason in *why.
  bool worldFromCamera(const std::string& world_frame, Eigen::Isometry3d* T, std::string* why) const;
  // Calls `frame` for each pair in stamp order (at most max_frames when > 0), and `problem` for
  // each image without a partner or camera trouble.
  void read(int max_frames, const std::function<void(pipeline::PipelineFrame&&)>& frame,
            const std::function<void(const std::string& key, const std::string& what)>& problem);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace batch
}  // namespace fiv
