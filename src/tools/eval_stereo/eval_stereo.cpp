// fiv_eval_stereo: Middlebury scorer and timing benchmark of the graph-cut stereo vs OpenCV SGBM.
//
//   fiv_eval_stereo <scene_dir> [<scene_dir> ...] [key=value ...]
//
// For each scene: our graph-cut stereo on the whole image (no segmentation) and three StereoSGBM
// configurations on the same pair and label range (sgbm_hh: the strongest, MODE_HH; sgbm: its
// parameters in MODE_SGBM; sgbm_sip: stereo_image_proc's of launch/stereo.launch), bad-1.0 %
// over nonocc / all / disc and the time of each, one table row per method (graphcut: the final
// published disparity, gc_raw: its integer labels); the time ratio is against the faster
// MODE_SGBM row. With out=<dir> the disparities are written as <dir>/<scene>_<method>.pfm and .png.
// fg_bench=1 also times the graph cut on a centred elliptic mask covering 10 %, 30 % and 100 %
// of the image (the foreground-only use of §3.3). Keys: every GraphCutStereoParams field
// (data_term=bt|census|bt_census, smoothness_lambda=..., grid_maxflow=0|1, ...; the label range
// is the scene's, 0 .. its max_disparity, unless given), threshold=1.0, repeat=1,
// threads=N (OpenCV's pool), gc_threads=N (strips), sgbm_3way=1 (the sgbm row in MODE_SGBM_3WAY),
// sgbm_block=N (its block size). A directory
// without info.txt is read as a Middlebury 2006 pair (<name>L/R + <name>GT.png, e.g. aloe).
#include "fluid_in_video/stereo/evaluation.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "tools/common/cli.h"
#include "tools/common/cpu_clock.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void writeOutputs(const std::string& out, const std::string& name, const cv::Mat1f& d, int max_disp) {
  if (out.empty()) return;
  fiv::stereo::writePfm(out + "/" + name + ".pfm", d);

  cv::Mat1b png(d.size(), 0);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      if (std::isfinite(d(y, x))) png(y, x) = cv::saturate_cast<uchar>(d(y, x) * 255.0 / std::max(1, max_disp));
  cv::imwrite(out + "/" + name + ".png", png);
}

// The GraphCutStereoParams fields given as keys over the defaults; false (said on stderr) for an
// unknown data_term.
bool graphCutParams(std::map<std::string, std::string>& kv, fiv::stereo::GraphCutStereoParams* out) {
  fiv::stereo::GraphCutStereoParams& base = *out;
  auto geti = [&](const char* k, int* v) { if (kv.count(k)) *v = std::atoi(kv[k].c_str()); };
  geti("min_disparity", &base.min_disparity);
  geti("max_disparity", &base.max_disparity);
  geti("data_truncation", &base.data_truncation);
  geti("census_window", &base.census_window);
  geti("census_weight", &base.census_weight);
  geti("smoothness_lambda", &base.smoothness_lambda);
  geti("smoothness_truncation", &base.smoothness_truncation);
  geti("contrast_threshold", &base.contrast_threshold);
  geti("contrast_factor", &base.contrast_factor);
  geti("max_cycles", &base.max_cycles);
  geti("refined_max_cycles", &base.refined_max_cycles);
  geti("coarse_radius", &base.coarse_radius);
  geti("coarse_min_labels", &base.coarse_min_labels);
  geti("coarse_level_min_labels", &base.coarse_level_min_labels);
  geti("revisit_radius", &base.revisit_radius);
  geti("candidate_labels", &base.candidate_labels);
  geti("candidate_window", &base.candidate_window);
  geti("gc_threads", &base.threads);
  if (kv.count("candidate_margin")) base.candidate_margin = std::atof(kv["candidate_margin"].c_str());
  if (kv.count("convergence_ratio")) base.convergence_ratio = std::atof(kv["convergence_ratio"].c_str());
  int grid_mf = base.grid_maxflow;
  geti("grid_maxflow", &grid_mf);
  base.grid_maxflow = grid_mf != 0;
  int c2f = base.coarse_to_fine;
  geti("coarse_to_fine", &c2f);
  base.coarse_to_fine = c2f != 0;
  geti("filter_iterations", &base.filter_iterations);
  geti("subpixel_prefilter_cap", &base.subpixel_prefilter_cap);
  int subpixel = base.subpixel;
  geti("subpixel", &subpixel);
  base.subpixel = subpixel != 0;
  if (kv.count("filter_max_diff")) base.filter_max_diff = std::atof(kv["filter_max_diff"].c_str());
  if (kv.count("data_term")) {
    bool ok = false;
    base.data_term = fiv::stereo::dataTermFromString(kv["data_term"], &ok);
    if (!ok) {
      std::fprintf(stderr, "unknown data_term %s\n", kv["data_term"].c_str());
      return false;
    }
  }
  return true;
}

// fg_bench=1: the graph cut on a centred elliptic mask of 10 %, 30 % and 100 % of the image,
// against SGBM's whole-image time ts (wall) / tsc (CPU).
void foregroundBench(const fiv::stereo::MiddleburyScene& sc, const fiv::stereo::GraphCutStereoParams& p, int repeat,
                     double ts, double tsc) {
  for (double frac : {0.1, 0.3, 1.0}) {
    cv::Mat1b mask(sc.left.size(), 0);
    if (frac >= 1.0) {
      mask.setTo(255);
    } else {
      // Ellipse with the image's aspect ratio: area = pi a b = frac * w * h.
      const double k = std::sqrt(frac * sc.left.cols * sc.left.rows / (M_PI * sc.left.cols * sc.left.rows / 4.0));
      cv::ellipse(mask, cv::Point(sc.left.cols / 2, sc.left.rows / 2),
                  cv::Size(static_cast<int>(k * sc.left.cols / 2), static_cast<int>(k * sc.left.rows / 2)), 0, 0,
                  360, 255, cv::FILLED);
    }
    double tf = 1e30, tfc = 1e30;
    fiv::stereo::StereoResult rf;
    for (int k = 0; k < repeat; ++k) {
      const double t0 = now(), c0 = fiv::cli::processCpuSeconds();
      rf = fiv::stereo::computeDisparity(sc.left, sc.right, mask, p);
      tf = std::min(tf, now() - t0);
      tfc = std::min(tfc, fiv::cli::processCpuSeconds() - c0);
    }
    std::printf("%-8s fg %5.1f%% (%d px): graphcut %.3f s (%.1fx sgbm whole image), cpu %.3f s (%.1fx)\n",
                sc.name.c_str(), 100.0 * cv::countNonZero(mask) / mask.total(), rf.active_pixels, tf, tf / ts, tfc,
                tfc / tsc);
  }
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::vector<std::string> scenes;
  std::map<std::string, std::string> kv;
  // key=value (or --key value): every GraphCutStereoParams field below, and the tool's own keys.
  const char* kKeys[] = {"data_term", "data_truncation", "census_window", "census_weight", "smoothness_lambda",
                         "smoothness_truncation", "contrast_threshold", "contrast_factor", "max_cycles",
                         "refined_max_cycles", "coarse_radius", "coarse_min_labels", "coarse_level_min_labels",
                         "revisit_radius", "candidate_labels", "candidate_window", "candidate_margin",
                         "convergence_ratio", "grid_maxflow", "coarse_to_fine", "filter_iterations", "filter_max_diff",
                         "subpixel", "min_disparity", "max_disparity", "gc_threads", "threads", "fg_bench", "repeat",
                         "sgbm_block", "sgbm_3way", "threshold", "out", "trace"};
  fiv::cli::Parser cli("fiv_eval_stereo",
                       "usage: fiv_eval_stereo <middlebury_scene_dir>... [key=value ...]\n"
                       "  Graph-cut stereo vs OpenCV SGBM on Middlebury scenes: bad-1.0 % and times (see the file's top).\n"
                       "  Keys: GraphCutStereoParams fields (label range: the scene's unless min/max_disparity given),\n"
                       "  threads (OpenCV's pool), gc_threads, fg_bench=1, repeat, sgbm_block, sgbm_3way=1, threshold,\n"
                       "  out=<dir> (disparities as .pfm / .png), trace=1 (one more graph-cut run after the timed ones:\n"
                       "  CPU per phase, each cycle's graph nodes and energy change, max-flow CPU per level, on stderr).\n");
  cli.add()("scene", po::value(&scenes), "Middlebury scene folder (repeat)");
  for (const char* k : kKeys) cli.add()(k, po::value<std::string>(), "(key=value)");
  cli.positional("scene");
  cli.allowKeyValue();
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  for (const char* k : kKeys)
    if (cli.given(k)) kv[k] = cli.values()[k].as<std::string>();
  if (scenes.empty()) return cli.usageError("no scene folder given");
  fiv::stereo::GraphCutStereoParams base;
  if (!graphCutParams(kv, &base)) return 2;
  auto geti = [&](const char* k, int* v) { if (kv.count(k)) *v = std::atoi(kv[k].c_str()); };
  int fg_bench = 0, repeat = 1, sgbm_block = 0, threads = 0;
  geti("threads", &threads);
  if (threads > 0) cv::setNumThreads(threads);  // OpenCV's pool (SGBM and ours)
  geti("fg_bench", &fg_bench);
  geti("repeat", &repeat);
  geti("sgbm_block", &sgbm_block);
  int sgbm_3way = 0;  // 1: MODE_SGBM_3WAY (parallel) instead of MODE_SGBM
  geti("sgbm_3way", &sgbm_3way);
  int trace = 0;
  geti("trace", &trace);
  const double threshold = kv.count("threshold") ? std::atof(kv["threshold"].c_str()) : 1.0;
  const std::string out = kv.count("out") ? kv["out"] : "";

  std::printf("%-8s %-9s %8s %8s %8s %9s  %s\n", "scene", "method", "nonocc", "all", "disc", "time_s", "notes");
  for (const std::string& dir : scenes) {
    fiv::stereo::MiddleburyScene sc;
    std::string err;
    if (!fiv::stereo::loadMiddleburyScene(dir, &sc, &err)) {
      std::fprintf(stderr, "%s\n", err.c_str());
      return 1;
    }
    fiv::stereo::GraphCutStereoParams p = base;
    // The scene's range unless given (e.g. max_disparity=63: teddy with SGBM's 64 labels).
    if (!kv.count("min_disparity")) p.min_disparity = 0;
    if (!kv.count("max_disparity")) p.max_disparity = sc.max_disparity;
    fiv::stereo::StereoResult r;
    double t = 1e30, tc = 1e30;
    for (int k = 0; k < repeat; ++k) {
      const double t0 = now(), c0 = fiv::cli::processCpuSeconds();
      r = fiv::stereo::computeDisparity(sc.left, sc.right, cv::Mat(), p);
      t = std::min(t, now() - t0);
      tc = std::min(tc, fiv::cli::processCpuSeconds() - c0);
    }
    if (!r.ok) {
      std::fprintf(stderr, "graph cut failed: %s\n", r.error.c_str());
      return 1;
    }
    if (trace) {  // not timed: tracing times every max-flow call
      fiv::stereo::GraphCutTrace tr;
      fiv::stereo::computeDisparity(sc.left, sc.right, cv::Mat(), p, cv::Mat(), &tr);
      std::fprintf(stderr, "%s", tr.format().c_str());
    }
    const auto s = fiv::stereo::scoreMiddlebury(r.disparity, sc, threshold);
    const auto sr = fiv::stereo::scoreMiddlebury(r.raw_disparity, sc, threshold);
    const auto sw = fiv::stereo::scoreMiddlebury(r.wta_disparity, sc, threshold);
    std::printf("%-8s %-9s %8.2f %8.2f %8.2f %9.3f  cost %.2fs expansion %.2fs (%d cycles, E %lld -> %lld) refine %.2fs\n",
                sc.name.c_str(), "graphcut", s.nonocc, s.all, s.disc, t, r.seconds_cost, r.seconds_expansion, r.cycles,
                r.energy_initial, r.energy_final, r.seconds_refine);
    std::printf("%-8s %-9s %8.2f %8.2f %8.2f %9s  integer labels, no sub-pixel, no filter\n", sc.name.c_str(), "gc_raw",
                sr.nonocc, sr.all, sr.disc, "-");
    std::printf("%-8s %-9s %8.2f %8.2f %8.2f %9s  winner-take-all of the data term\n", sc.name.c_str(), "wta", sw.nonocc,
                sw.all, sw.disc, "-");
    // Baselines on the same pair and label range (SGBM rounds it up to a multiple of 16):
    // sgbm_hh, the strongest OpenCV configuration (accuracy); sgbm, the same parameters in
    // MODE_SGBM (5 paths; MODE_SGBM_3WAY with sgbm_3way=1); sgbm_sip, stereo_image_proc's
    // configuration of launch/stereo.launch. The time ratio is against the faster MODE_SGBM run.
    struct Baseline {
      Baseline(const char* n, const fiv::stereo::OpenCvSgbmParams& sp) : name(n), params(sp) {}
      const char* name;
      fiv::stereo::OpenCvSgbmParams params;
      cv::Mat1f disparity;
      double wall = 1e30, cpu = 1e30;
    };
    std::vector<Baseline> baselines = {
        {"sgbm_hh", fiv::stereo::strongSgbmParams(p.max_disparity + 1)},
        {"sgbm", fiv::stereo::strongSgbmParams(p.max_disparity + 1)},
        {"sgbm_sip", fiv::stereo::stereoImageProcSgbmParams(p.max_disparity + 1)}};
    baselines[1].params.full_dp = false;
    baselines[1].params.three_way = sgbm_3way != 0;
    if (sgbm_block > 0) baselines[1].params.block_size = sgbm_block;
    for (int k = 0; k < repeat; ++k)
      for (Baseline& b : baselines) {
        const double t0 = now(), c0 = fiv::cli::processCpuSeconds();
        b.disparity = fiv::stereo::computeSgbm(sc.left, sc.right, b.params);
        b.wall = std::min(b.wall, now() - t0);
        b.cpu = std::min(b.cpu, fiv::cli::processCpuSeconds() - c0);
      }
    double ts = 1e30, tsc = 1e30;
    for (const Baseline& b : baselines) {
      const auto ss = fiv::stereo::scoreMiddlebury(b.disparity, sc, threshold);
      const auto& bp = b.params;
      std::printf("%-8s %-9s %8.2f %8.2f %8.2f %9.3f  OpenCV StereoSGBM %s, block %d, %d disparities, %s, cpu %.3f s\n",
                  sc.name.c_str(), b.name, ss.nonocc, ss.all, ss.disc, b.wall, bp.grey ? "grey" : "colour",
                  bp.block_size, ((bp.num_disparities + 15) / 16) * 16,
                  bp.full_dp ? "MODE_HH" : (bp.three_way ? "MODE_SGBM_3WAY" : "MODE_SGBM"), b.cpu);
      if (!bp.full_dp && b.cpu < tsc) {
        ts = b.wall;
        tsc = b.cpu;
      }
      writeOutputs(out, sc.name + "_" + b.name, b.disparity, sc.max_disparity);
    }
    std::printf("%-8s graphcut/sgbm time ratio %.1f (wall %.3f / %.3f s), cpu ratio %.1f (cpu %.3f / %.3f s), opencv threads %d\n",
                sc.name.c_str(), t / ts, t, ts, tc / tsc, tc, tsc, cv::getNumThreads());
    writeOutputs(out, sc.name + "_graphcut", r.disparity, sc.max_disparity);
    if (fg_bench) foregroundBench(sc, p, repeat, ts, tsc);
  }
  return 0;
}
