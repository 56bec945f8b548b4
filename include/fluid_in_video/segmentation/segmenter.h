// Foreground extraction of paper §3.2, per camera (ROS-free). Two back ends behind one
// interface, fed the empty frames first and then segmenting every frame:
//  - BackgroundCut (Sun, Zhang, Tang, Shum, ECCV 2006): binary graph cut (libmaxflow) with a
//    data term mixing the global background GMM and the per-pixel model (foreground: a GMM
//    learned from the previous frame's confident foreground, mixed with a uniform density),
//    and a contrast term attenuated by background edges.
//    Lighting changes (shadows, flicker): each frame's exposure is first scaled to the
//    background's, and the background likelihood mixes in a shadow model (Horprasert, Harwood,
//    Davis 1999: the background colour scaled by a brightness factor, with a small chromaticity
//    distortion). Optional geometric evidence (background_geometry.h: does the stereo pair still
//    match at the background's disparity?) moves each pixel's data term towards background or
//    foreground; StereoSegmenter (stereo_segmenter.h) computes it for a pair.
//  - Mog2Segmenter: OpenCV's BackgroundSubtractorMOG2, the baseline.
// Degenerate input: a wrong type or size gives ok = false and the reason; a frame before
// finishBackground() is an error as well. An empty result (no foreground) is a valid mask of 0.
#pragma once

#include "fluid_in_video/segmentation/background_model.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace fiv {
namespace segmentation {

struct SegmentationResult {
  bool ok = false;
  std::string error;
  cv::Mat1b mask;  // 255 = foreground
};

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  virtual bool addBackgroundFrame(const cv::Mat& image, std::string* error = nullptr) = 0;
  virtual bool finishBackground(std::string* error = nullptr) = 0;
  virtual bool ready() const = 0;
  virtual SegmentationResult segment(const cv::Mat& image) = 0;  // CV_8UC3
};

struct BackgroundCutParams {
  BackgroundModelParams background;
  double mix_alpha = 0.1;          // weight of the global background GMM in the background likelihood (Sun: 0.5; 0.1 measured better)
  int fg_components = 5;           // components of the foreground GMM
  int fg_min_pixels = 200;         // fewer confident foreground pixels: uniform foreground density
  double fg_uniform_weight = 0.2;  // weight of the uniform density in the foreground likelihood
  double lambda = 8.0;             // contrast term weight (units of -log likelihood)
  double attenuation_k = 5.0;      // Sun et al.'s K: background-edge attenuation strength
  double attenuation_sigma_z = 10.0;  // grey levels: Sun et al.'s sigma_z (hysteresis of the attenuation)
  int min_blob_area = 30;          // pixels: smaller foreground components are removed (0 = keep)
  // Lighting changes. Shadow model: colour = a * background colour, a in [shadow_min_brightness,
  // shadow_max_brightness] (uniform), chromaticity distortion Gaussian with a spread of
  // sqrt(1 + (shadow_chroma * a * |E/sigma|)^2) per-pixel sigmas (a tint of the light).
  // shadow_weight = change_weight = geometry_weight = 0 and compensate_exposure = false is the
  // model before shadows were handled; without geometric evidence it is the default.
  double shadow_weight = 0.4;          // with geometric evidence: prior share of background pixels under changed
                                       // light (0 = no shadow model)
  double shadow_weight_appearance_only = 0.0;  // the same without geometric evidence (a shadow model from colour
                                               // alone also takes dark object parts for shadow: docs/segmentation.md)
  double shadow_min_brightness = 0.3;  // darkest shadow, fraction of the background brightness
  double shadow_max_brightness = 1.25; // brightest lighting change
  double shadow_chroma = 0.06;         // chromaticity tolerance, fraction of the brightness
  double change_weight = 0.05;         // with geometric evidence: share of background pixels whose colour changed
                                       // in any way (uniform colour density)
  double geometry_weight = 5.0;        // -log likelihood units: evidence s in [-1, 1] lowers the background
                                       // term by geometry_weight * s
  double fg_seed_evidence = 0.0;       // with geometric evidence, when the foreground GMM is seeded (no model yet):
                                       // pixels with evidence below -this (their region eroded by 2 px) teach it
                                       // too (0 = only the first cut's mask does)
  bool compensate_exposure = true;     // scale each frame (and each background frame) to the first background
                                       // frame's exposure (median brightness ratio) before the model sees it
  std::string validate() const;
};

class BackgroundCut : public Segmenter {
 public:
  explicit BackgroundCut(const BackgroundCutParams& params = BackgroundCutParams());
  bool addBackgroundFrame(const cv::Mat& image, std::string* error = nullptr) override;
  bool finishBackground(std::string* error = nullptr) override;
  bool ready() const override { return model_.ready(); }
  SegmentationResult segment(const cv::Mat& image) override;
  // The same with geometric evidence (CV_32FC1 in [-1, 1] of the image size, +1 = background
  // geometry confirmed; empty = none): backgroundGeometryEvidence() of this view.
  SegmentationResult segment(const cv::Mat& image, const cv::Mat1f& geometry_evidence);
  const BackgroundModel& model() const { return model_; }
  double lastExposure() const { return last_exposure_; }  // gain applied to the last frame's exposure (1 = none)

 private:
  cv::Mat1b cut(const cv::Mat& image, const cv::Mat1f& evidence) const;
  void updateForegroundModel(const cv::Mat& image, const cv::Mat1b& mask, const cv::Mat1f& evidence, bool seeding);
  cv::Mat normalizeExposure(const cv::Mat& image, double* gain) const;
  BackgroundCutParams params_;
  BackgroundModel model_;
  ColorGmm fg_gmm_;
  cv::Mat mean8_;
  cv::Mat1f exposure_reference_;  // channel sum of the first background frame
  double last_exposure_ = 1.0;
};

struct Mog2Params {
  int history = 500;            // frames
  double var_threshold = 16.0;  // squared Mahalanobis distance
  double learning_rate = 0.0;   // after the background frames (0 = frozen model, -1 = automatic)
  int open_size = 3;            // pixels, morphological opening of the mask (0 = off)
  int min_blob_area = 30;       // pixels (0 = keep every component)
  std::string validate() const;
};

class Mog2Segmenter : public Segmenter {
 public:
  explicit Mog2Segmenter(const Mog2Params& params = Mog2Params());
  ~Mog2Segmenter() override;
  bool addBackgroundFrame(const cv::Mat& image, std::string* error = nullptr) override;
  bool finishBackground(std::string* error = nullptr) override;
  bool ready() const override { return ready_; }
  SegmentationResult segment(const cv::Mat& image) override;

 private:
  struct Impl;
  Mog2Params params_;
  std::unique_ptr<Impl> impl_;
  bool ready_ = false;
  cv::Size size_;
};

// "background_cut" or "mog2"; nullptr for an unknown name.
std::unique_ptr<Segmenter> makeSegmenter(const std::string& backend, const BackgroundCutParams& bc,
                                         const Mog2Params& mog2);

// Removes 8-connected foreground components smaller than min_area pixels (in place).
void removeSmallBlobs(cv::Mat1b* mask, int min_area);

// Scores of a mask against ground truth (both 255 = foreground).
struct MaskScore {
  double iou = 0;          // |A and B| / |A or B| (1 when both are empty)
  double error_rate = 0;   // fraction of pixels labelled differently
  double boundary_f = 0;   // boundary F-measure with a tolerance of `tolerance` pixels
};
MaskScore scoreMask(const cv::Mat1b& mask, const cv::Mat1b& truth, int tolerance = 2);

}  // namespace segmentation
}  // namespace fiv
