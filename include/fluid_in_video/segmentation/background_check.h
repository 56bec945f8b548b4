// Checks that the background frames show the empty, static scene that §3.1 learns the background
// from. An object that is there from the first frame moves during them; a model learned from them
// would take it for background. The check finds the pixels that change between those frames
// beyond noise and exposure flicker.
//
//   BackgroundCheck c = checkBackgroundFrames(left_background_frames, BackgroundCheckParams());
//   if (!c.empty_scene) warn(c.line);
//
// Only std and OpenCV here.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace segmentation {

struct BackgroundCheckParams {
  double change_threshold = 30.0;    // grey levels (0-255): a pixel farther than this from the frames'
                                     // per-pixel median in some frame, after a 5x5 blur, has changed
  double max_changed_fraction = 0.003;  // of the image: more changed pixels = the scene is not empty
  std::string validate() const;
};

struct BackgroundCheck {
  bool empty_scene = true;
  double changed_fraction = 0.0;  // of the image
  cv::Rect changed_box;           // bounding box of the changed pixels (empty when none)
  int frames = 0;
  std::string line;               // what was found, for the log (empty when the scene is empty)
};

// frames: the background frames of one camera (CV_8UC3 or CV_8UC1, one size). Fewer than two
// frames cannot show motion: empty_scene stays true. Each frame's mean brightness is matched to
// the median frame's first (exposure flicker is not motion).
BackgroundCheck checkBackgroundFrames(const std::vector<cv::Mat>& frames, const BackgroundCheckParams& params);

}  // namespace segmentation
}  // namespace fiv
