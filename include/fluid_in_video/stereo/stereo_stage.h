// Stereo stage (paper §3.3): the foreground disparity of each pair, its depth and 2.5-D mesh
// (triangulate.h), and once the static scene's geometry from the empty frames (§3.1).
//
//   StereoStage stage(params);
//   StereoOutput out = stage.process(in);   // in: stamp, rectified rgb pair, left mask, camera
//
// Methods (params.method):
//   "graphcut": our alpha-expansion graph cut (graph_cut_stereo.h) on the mask's pixels, with
//               the background disparity - background_margin as lower bound; the background is
//               the graph cut of the mean of the background pairs on the whole image.
//   "sgbm":     OpenCV's StereoSGBM on grey images with stereo_image_proc's parameters and
//               conversion (SgbmParams, the keys of its Disparity.cfg), masked; the background
//               is the per-pixel median of the SGBM disparities of the background pairs.
//   "external": the same as sgbm, the disparity given in the input (stereo_image_proc's own
//               nodelet in ROS, in.disparity).
// Policies over time (owned here, the same for every front end):
//  - Background period by stamps (background_period.h); background pairs give an all-invalid
//    disparity and an empty mesh (status kBackground). The geometry is made when all
//    `background_frames` arrived or at the first later pair (a warning when fewer), and is
//    never made from foreground pairs: a failed background stereo leaves the stage without a
//    background bound (foreground stereo goes on), and a stage whose first pair is past the
//    period has none either (unless restored).
//  - Restore: with setBackgroundStore(prefix, record) the background disparity is saved under
//    prefix (output.record_written); a stage whose first pair is past record.end, with the
//    record's calibration and view (its signature), restores it; another input learns its own.
// Degenerate input: wrong types or sizes are dropped with the reason; an empty mask gives an
// all-invalid disparity and an empty mesh.
#pragma once

#include "fluid_in_video/common/background_geometry.h"
#include "fluid_in_video/common/background_period.h"
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/common/stage.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace fiv {
namespace stereo {

// stereo_image_proc/disparity's StereoSGBM settings (its dynamic_reconfigure names; the ROS
// launch gives the same values to that nodelet, config/stereo.yaml `sgbm:`).
struct SgbmParams {
  int stereo_algorithm = 1;          // 1 = StereoSGBM (the only one here)
  int prefilter_cap = 31;            // bound on the normalised pixel values
  int correlation_window_size = 5;   // px, odd: SAD window (block size)
  int min_disparity = 0;             // px
  int disparity_range = 64;          // px, multiple of 16: disparities searched
  double uniqueness_ratio = 10.0;    // %: the best cost must beat the second best by this
  int speckle_size = 100;            // px: smaller disparity regions are removed
  int speckle_range = 2;             // px: disparity variation within a speckle region
  bool fullDP = false;               // full two-pass dynamic programming (MODE_HH)
  double P1 = 200.0;                 // smoothness penalty for a disparity change of 1
  double P2 = 800.0;                 // smoothness penalty for larger changes
  int disp12MaxDiff = 1;             // px: left-right check tolerance
  std::string validate() const;
};

// StereoSGBM of a rectified pair (CV_8UC3 RGB or CV_8UC1), as stereo_image_proc computes it:
// grey images, d = d_fp / 16 - (cx - cx_right); pixels without a match get NaN here (stereo_image_proc
// marks them below min_disparity).
cv::Mat1f computeSgbmDisparity(const cv::Mat& left, const cv::Mat& right, const StereoCamera& camera,
                               const SgbmParams& params);

struct StereoStageParams {
  std::string method = "graphcut";   // graphcut | sgbm | external
  BackgroundPeriodParams background;
  bool restore_background = true;    // a stage started past its record's background restores it
  double background_margin = 1.5;    // px: foreground disparity >= background disparity - margin (graph cut)
  GraphCutStereoParams gc;
  TriangulationParams tri;
  SgbmParams sgbm;
  std::string validate() const;
};

// Keys: method, background_*, restore_background, background_margin, the graph cut's
// (min_disparity ... filter_max_diff), triangulation (max_disparity_jump, min_depth, max_depth,
// boundary_erosion), sgbm/<stereo_image_proc name>.
void describe(StereoStageParams* p, ParamList* list);

struct StereoInput {
  double stamp = 0.0;       // s
  cv::Mat left, right;      // CV_8UC3 RGB, rectified (right unused by "external")
  cv::Mat mask;             // CV_8UC1 left foreground mask, != 0 = foreground
  StereoCamera camera;
  cv::Mat1f disparity;      // "external": the disparity of the whole pair, NaN = invalid
  int min_disparity = 0, max_disparity = 0;  // "external": its search range
};

struct StereoOutput : StageReport {
  cv::Mat1f disparity;                  // left reference, NaN = invalid (all NaN on background pairs)
  cv::Mat1f depth;                      // m, NaN = invalid
  Mesh mesh;                            // visible 2.5-D mesh with normals, visible = 1
  std::vector<cv::Point> vertex_pixels; // pixel of each mesh vertex
  int min_disparity = 0, max_disparity = 0;  // the search range of `disparity`
  int active_pixels = 0;                // pixels the stereo ran on
  double seconds = 0.0;                 // stereo wall time of this pair
  BackgroundGeometryPtr background;     // the static scene once known (the same pointer from then on)
  bool background_built = false;        // made (or restored) at this pair
  bool record_written = false;
  BackgroundRecord record;
};

class StereoStage {
 public:
  explicit StereoStage(const StereoStageParams& params = StereoStageParams());
  const StereoStageParams& params() const { return params_; }

  StereoOutput process(const StereoInput& in);
  void observeStamp(double stamp) { stamps_.push(stamp); }  // thread-safe
  // Empty, or why refused. The method and the background period are fixed; the background
  // geometry is not recomputed (background_margin applies from the next pair).
  std::string updateParams(const StereoStageParams& params);
  void reset();
  void setBackgroundStore(const std::string& prefix, const BackgroundRecord& saved);
  const BackgroundGeometryPtr& background() const { return background_; }

 private:
  bool externalDisparity() const { return params_.method != "graphcut"; }
  void finishBackground(const StereoInput& in, StereoOutput* out);
  void setBackground(const cv::Mat1f& disparity, const StereoInput& in, double stamp, int dmin, int dmax);
  void restore(const StereoInput& in, StereoOutput* out);
  void fillOutputs(const cv::Mat1f& disparity, const StereoCamera& camera, StereoOutput* out) const;

  StereoStageParams params_;
  BackgroundPeriod period_;
  CameraStampInbox stamps_;
  double last_background_stamp_ = 0.0;
  cv::Mat3f acc_l_, acc_r_;              // graph cut: sum of the background pairs
  std::vector<cv::Mat1f> history_;       // sgbm / external: disparities of the background pairs
  int history_dmin_ = 0, history_dmax_ = 0;
  BackgroundGeometryPtr background_;
  cv::Mat1f lower_;                      // graph cut lower bound: background - margin
  std::string store_prefix_;
  BackgroundRecord saved_;
  InputSignature signature_;             // of the first background pair (calibration and view)
};

// Background disparity file: rows, cols as int32, then rows*cols float32 (NaN kept).
bool writeDisparityFile(const std::string& path, const cv::Mat1f& disparity);
cv::Mat1f readDisparityFile(const std::string& path);  // empty when unreadable

}  // namespace stereo
}  // namespace fiv
