// fiv_stereo_foreground_bench: the graph cut as the pipeline's stereo stage runs it (the object's
// mask only, the background disparity minus background_margin as lower bound) against OpenCV's
// SGBM on the whole pair, as stereo:=sgbm runs it, on the same frames and label range, in one run
// (issue 17's "foreground-only use"; figures in docs/stereo.md).
//
//   fiv_stereo_foreground_bench [--scenes walker two_objects ...] [--frames 12] [--repeat 3] [--out DIR]
//
// Frames: the synthetic scenes' object frames (fiv::synthetic::SceneRenderer, 320x240), with the
// ground-truth left masks standing in for the segmentation's (said in every line). The
// background: the mean of the empty pairs matched once on the whole image, as the stage does.
// Time: process CPU time of each call, the best of `repeat` per frame, summed over the frames.
// Accuracy: bad-1.0 % over the mask's pixels against the ground-truth disparity (graph cut final
// disparity; SGBM's invalid pixels count as bad, as in fiv_eval_stereo). --out DIR writes each
// frame's graph-cut disparity as DIR/<scene>_<frame>.pfm (to compare two builds byte for byte).
#include "tools/common/cli.h"
#include "tools/common/cpu_clock.h"
#include "fluid_in_video/stereo/evaluation.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/stereo_stage.h"
#include "fluid_in_video/synthetic/scene.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace {

// Best CPU time of `repeat` calls of f.
double bestCpu(int repeat, const std::function<void()>& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < repeat; ++k) {
    const double t0 = fiv::cli::processCpuSeconds();
    f();
    best = std::min(best, fiv::cli::processCpuSeconds() - t0);
  }
  return best;
}

// Bad-1.0 over the mask's pixels; *n gets their count.
long badPixels(const cv::Mat1f& d, const cv::Mat& truth, const cv::Mat& mask, long* n) {
  long bad = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      if (!mask.at<std::uint8_t>(y, x)) continue;
      ++*n;
      bad += !(std::abs(d(y, x) - truth.at<float>(y, x)) <= 1.0f);  // NaN: bad
    }
  return bad;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes = fiv::synthetic::sceneNames();
  int frames = 12, repeat = 3;
  std::string out_dir;
  namespace po = fiv::cli::po;
  fiv::cli::Parser cli("fiv_stereo_foreground_bench",
                       "usage: fiv_stereo_foreground_bench [--scenes a b ...] [--frames 12] [--repeat 3] [--out DIR]");
  cli.add()("scenes", po::value(&scenes)->multitoken(), "synthetic scenes (default: all)")
           ("frames", po::value(&frames)->default_value(12), "object frames per scene")
           ("repeat", po::value(&repeat)->default_value(3), "calls per frame and method (the best CPU time counts)")
           ("out", po::value(&out_dir), "folder for the graph cut's disparities (PFM)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (frames < 1 || repeat < 1) return cli.usageError("--frames and --repeat must be >= 1");
  cv::setNumThreads(1);  // MODE_SGBM is single-threaded; the graph cut's default is one thread

  fiv::stereo::GraphCutStereoParams gc;  // the stage's defaults (config/stereo.yaml gives the same values)
  const float background_margin = static_cast<float>(fiv::stereo::StereoStageParams().background_margin);
  const fiv::stereo::OpenCvSgbmParams sip = fiv::stereo::stereoImageProcSgbmParams(gc.max_disparity - gc.min_disparity + 1);
  fiv::stereo::OpenCvSgbmParams block3 = fiv::stereo::strongSgbmParams(gc.max_disparity - gc.min_disparity + 1);
  block3.full_dp = false;  // MODE_SGBM, as fiv_eval_stereo's "sgbm" row
  std::printf("| scene | frames | foreground | graph cut, mask only | SGBM block 5 (stereo_image_proc), whole pair | ratio | "
              "SGBM block 3, whole pair | ratio | bad-1.0 on the mask: graph cut / block 5 / block 3 |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& name : scenes) {
    fiv::synthetic::SceneParams sp;
    sp.scene = name;
    sp.frames = frames;
    if (const std::string err = sp.validate(); !err.empty()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), err.c_str());
      return 1;
    }
    fiv::synthetic::SceneRenderer scene(sp);
    cv::Mat sum[2], mean[2];  // the empty pairs' mean, left and right
    for (int i = 0; i < sp.background_frames; ++i) {
      const auto f = scene.render(i);
      const cv::Mat* views[2] = {&f.left_rgb, &f.right_rgb};
      for (int v = 0; v < 2; ++v) {
        if (sum[v].empty()) sum[v] = cv::Mat::zeros(f.left_rgb.size(), CV_32FC3);
        cv::accumulate(*views[v], sum[v]);
      }
    }
    for (int v = 0; v < 2; ++v) sum[v].convertTo(mean[v], CV_8UC3, 1.0 / sp.background_frames);
    const auto bg = fiv::stereo::computeDisparity(mean[0], mean[1], cv::Mat(), gc);
    if (!bg.ok) {
      std::fprintf(stderr, "%s: background: %s\n", name.c_str(), bg.error.c_str());
      return 1;
    }
    const cv::Mat1f lower = bg.disparity - background_margin;
    double t_gc = 0, t_sip = 0, t_b3 = 0, fg = 0;
    long n = 0, bad_gc = 0, bad_sip = 0, bad_b3 = 0;
    for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
      const auto f = scene.render(i);
      fiv::stereo::StereoResult r;
      t_gc += bestCpu(repeat, [&] { r = fiv::stereo::computeDisparity(f.left_rgb, f.right_rgb, f.left_mask, gc, lower); });
      if (!r.ok) {
        std::fprintf(stderr, "%s frame %d: %s\n", name.c_str(), i, r.error.c_str());
        return 1;
      }
      if (!out_dir.empty() && !fiv::stereo::writePfm(out_dir + "/" + name + "_" + std::to_string(i) + ".pfm", r.disparity)) {
        std::fprintf(stderr, "cannot write to %s\n", out_dir.c_str());
        return 1;
      }
      cv::Mat1f s_sip, s_b3;
      t_sip += bestCpu(repeat, [&] { s_sip = fiv::stereo::computeSgbm(f.left_rgb, f.right_rgb, sip); });
      t_b3 += bestCpu(repeat, [&] { s_b3 = fiv::stereo::computeSgbm(f.left_rgb, f.right_rgb, block3); });
      fg += static_cast<double>(cv::countNonZero(f.left_mask)) / f.left_mask.total();
      long m = 0;
      bad_gc += badPixels(r.disparity, f.left_disparity, f.left_mask, &m);
      n += m;
      m = 0;
      bad_sip += badPixels(s_sip, f.left_disparity, f.left_mask, &m);
      m = 0;
      bad_b3 += badPixels(s_b3, f.left_disparity, f.left_mask, &m);
    }
    const int k = scene.numFrames() - sp.background_frames;
    const double pct = 100.0 / std::max(1L, n);
    std::printf("| %s (ground-truth masks) | %d | %.1f %% | %.1f ms | %.1f ms | %.2fx | %.1f ms | %.2fx | %.2f / %.2f / %.2f %% |\n",
                name.c_str(), k, 100.0 * fg / k, 1e3 * t_gc / k, 1e3 * t_sip / k, t_gc / t_sip, 1e3 * t_b3 / k, t_gc / t_b3,
                bad_gc * pct, bad_sip * pct, bad_b3 * pct);
    std::fflush(stdout);
  }
  return 0;
}
