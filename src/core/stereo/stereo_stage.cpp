#include "fluid_in_video/stereo/stereo_stage.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>

namespace fiv {
namespace stereo {

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// Share of the mask's pixels without image gradient (Sobel |gx| + |gy| < 8, i.e. under about one
// grey level per pixel): where stereo has nothing to match.
double texturelessFraction(const cv::Mat& rgb, const cv::Mat& mask) {
  cv::Mat grey, gx, gy;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  cv::Sobel(grey, gx, CV_16S, 1, 0);
  cv::Sobel(grey, gy, CV_16S, 0, 1);
  const cv::Mat magnitude = cv::abs(gx) + cv::abs(gy);
  const cv::Mat flat = (magnitude < 8) & (mask > 0);
  const int n = cv::countNonZero(mask);
  return n > 0 ? static_cast<double>(cv::countNonZero(flat)) / n : 0.0;
}

// Disparities outside [dmin, dmax] (stereo_image_proc's mark for "no match") become NaN.
void invalidateOutside(cv::Mat1f* d, double dmin, double dmax) {
  for (float& v : *d)
    if (!std::isfinite(v) || v < dmin || v > dmax) v = kNaN;
}

}  // namespace

std::string SgbmParams::validate() const {
  if (stereo_algorithm != 1) return "sgbm/stereo_algorithm must be 1 (StereoSGBM)";
  if (correlation_window_size < 1 || correlation_window_size % 2 == 0)
    return "sgbm/correlation_window_size must be odd and >= 1";
  if (disparity_range < 16 || disparity_range % 16 != 0) return "sgbm/disparity_range must be a multiple of 16";
  if (prefilter_cap < 1) return "sgbm/prefilter_cap must be >= 1";
  if (!(P2 > P1) || !(P1 >= 0)) return "sgbm: need 0 <= P1 < P2";
  return std::string();
}

cv::Mat1f computeSgbmDisparity(const cv::Mat& left, const cv::Mat& right, const StereoCamera& camera,
                               const SgbmParams& p) {
  cv::Mat gl = left, gr = right;
  if (left.channels() == 3) cv::cvtColor(left, gl, cv::COLOR_RGB2GRAY);
  if (right.channels() == 3) cv::cvtColor(right, gr, cv::COLOR_RGB2GRAY);
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      p.min_disparity, p.disparity_range, p.correlation_window_size, static_cast<int>(p.P1), static_cast<int>(p.P2),
      p.disp12MaxDiff, p.prefilter_cap, static_cast<int>(p.uniqueness_ratio), p.speckle_size, p.speckle_range,
      p.fullDP ? cv::StereoSGBM::MODE_HH : cv::StereoSGBM::MODE_SGBM);
  cv::Mat d16;
  sgbm->compute(gl, gr, d16);
  cv::Mat1f d;
  d16.convertTo(d, CV_32F, 1.0 / 16.0, -(camera.cx - camera.cx_right));
  invalidateOutside(&d, p.min_disparity, p.min_disparity + p.disparity_range - 1);
  return d;
}

std::string StereoStageParams::validate() const {
  if (method != "graphcut" && method != "sgbm" && method != "external")
    return "method must be graphcut, sgbm or external";
  std::string e = background.validate();
  if (!e.empty()) return e;
  if (!(background_margin >= 0)) return "background_margin must be >= 0";
  e = gc.validate();
  if (!e.empty()) return e;
  e = tri.validate();
  if (!e.empty()) return e;
  return method == "sgbm" ? sgbm.validate() : std::string();
}

void describe(StereoStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  l->add("method", &p->method, {"graphcut", "sgbm", "external"},
         "graph cut, OpenCV SGBM, or an external disparity (stereo_image_proc)");
  describeBackgroundPeriod(&p->background, l);
  l->add("restore_background", &p->restore_background,
         "a stage started past its recorded background period restores the saved disparity");
  l->add("background_margin", &p->background_margin, "px", R{0.0, 1024.0},
         "foreground disparity >= background disparity - margin");
  GraphCutStereoParams& g = p->gc;
  l->add("min_disparity", &g.min_disparity, "px", R{0, 1024}, "smallest disparity label");
  l->add("max_disparity", &g.max_disparity, "px", R{0, 1024}, "largest disparity label (inclusive)");
  l->addEnum<DataTerm>("data_term", &g.data_term,
                       {{"bt", DataTerm::kBirchfieldTomasi}, {"census", DataTerm::kCensus},
                        {"bt_census", DataTerm::kBTCensus}},
                       "data cost");
  l->add("data_truncation", &g.data_truncation, "cost units", R{1, 10000}, "truncation of the data cost");
  l->add("census_window", &g.census_window, "px", R{3, 7}, "census window side (3, 5, 7)");
  l->add("census_weight", &g.census_weight, "cost units", R{0, 1000}, "cost per differing census bit");
  l->add("smoothness_lambda", &g.smoothness_lambda, "cost units", R{0, 10000},
         "smoothness cost per label step and neighbour pair");
  l->add("smoothness_truncation", &g.smoothness_truncation, "labels", R{1, 1024},
         "truncated-linear smoothness (1 = Potts)");
  l->add("contrast_threshold", &g.contrast_threshold, "grey levels", R{0, 255},
         "closer neighbours get lambda * contrast_factor");
  l->add("contrast_factor", &g.contrast_factor, "", R{1, 100}, "smoothness multiplier across low-contrast neighbours");
  l->add("max_cycles", &g.max_cycles, "", R{1, 100}, "expansion cycles at most (stops earlier at convergence)");
  l->add("revisit_radius", &g.revisit_radius, "px", R{-1, 1000},
         "after the first cycle a move revisits only pixels this close to a label change (< 0: exact)");
  l->add("refined_max_cycles", &g.refined_max_cycles, "", R{0, 100},
         "cycles at a level initialised by a coarser one (0 = max_cycles)");
  l->add("grid_maxflow", &g.grid_maxflow, "our grid Boykov-Kolmogorov max-flow (false: libmaxflow, same cuts)");
  l->add("threads", &g.threads, "", R{0, 64}, "strips solved in parallel and per-pixel threads (0 = all cores)");
  l->add("coarse_to_fine", &g.coarse_to_fine, "half-resolution solve first");
  l->add("coarse_radius", &g.coarse_radius, "labels", R{0, 1024}, "labels around the coarse solution");
  l->add("coarse_min_labels", &g.coarse_min_labels, "labels", R{2, 1025}, "fewer labels are searched in full");
  l->add("coarse_level_min_labels", &g.coarse_level_min_labels, "labels", R{2, 1025},
         "a coarse level with this many labels gets a coarser level too");
  l->add("candidate_margin", &g.candidate_margin, "cost units", R{0.0, 10000.0},
         "below the coarsest level drop labels whose window-averaged cost exceeds the best by more (0 = off)");
  l->add("candidate_labels", &g.candidate_labels, "labels", R{0, 1025}, "keep only this many best labels (0 = all)");
  l->add("candidate_window", &g.candidate_window, "px", R{1, 9}, "odd window of that average");
  l->add("subpixel", &g.subpixel, "parabola fit sub-pixel refinement");
  l->add("subpixel_prefilter_cap", &g.subpixel_prefilter_cap, "grey levels", R{0, 127},
         "sub-pixel SAD of the horizontal Sobel clipped to +-cap (0 = of the colours)");
  l->add("filter_iterations", &g.filter_iterations, "", R{0, 100},
         "iterations of the 3x3 discontinuity-preserving filter (0 = off)");
  l->add("filter_max_diff", &g.filter_max_diff, "labels", R{0.0, 100.0}, "neighbours this far apart never mix");
  TriangulationParams& t = p->tri;
  l->add("max_disparity_jump", &t.max_disparity_jump, "px", R{0.0, 1024.0},
         "no triangle across a larger disparity difference");
  l->add("min_depth", &t.min_depth, "m", R{0.0, 1000.0}, "nearer points are invalid");
  l->add("max_depth", &t.max_depth, "m", R{0.0, 100000.0}, "farther points are invalid");
  l->add("boundary_erosion", &t.boundary_erosion, "px", R{0, 100},
         "silhouette pixels this close to an invalid one get no mesh vertex");
  SgbmParams& s = p->sgbm;
  // Ranges: stereo_image_proc's Disparity.cfg.
  l->add("sgbm/stereo_algorithm", &s.stereo_algorithm, "", R{0, 1}, "0 = StereoBM, 1 = StereoSGBM (only 1 here)");
  l->add("sgbm/prefilter_cap", &s.prefilter_cap, "", R{1, 63}, "bound on normalised pixel values");
  l->add("sgbm/correlation_window_size", &s.correlation_window_size, "px", R{5, 255}, "SAD window width");
  l->add("sgbm/min_disparity", &s.min_disparity, "px", R{-2048, 2048}, "disparity to begin the search at");
  l->add("sgbm/disparity_range", &s.disparity_range, "px", R{32, 4096}, "disparities searched");
  l->add("sgbm/uniqueness_ratio", &s.uniqueness_ratio, "%", R{0.0, 100.0},
         "the best match must beat the next-best by this");
  l->add("sgbm/speckle_size", &s.speckle_size, "px", R{0, 1000}, "smaller regions are rejected");
  l->add("sgbm/speckle_range", &s.speckle_range, "px", R{0, 31}, "disparity variation within a region");
  l->add("sgbm/fullDP", &s.fullDP, "full two-pass dynamic programming");
  l->add("sgbm/P1", &s.P1, "", R{0.0, 4000.0}, "penalty of a disparity change of 1");
  l->add("sgbm/P2", &s.P2, "", R{0.0, 4000.0}, "penalty of larger disparity changes");
  l->add("sgbm/disp12MaxDiff", &s.disp12MaxDiff, "px", R{0, 128}, "left-right check tolerance");
}

bool writeDisparityFile(const std::string& path, const cv::Mat1f& d) {
  std::ofstream f(path, std::ios::binary);
  const std::int32_t rc[2] = {d.rows, d.cols};
  f.write(reinterpret_cast<const char*>(rc), sizeof(rc));
  for (int y = 0; y < d.rows; ++y) f.write(reinterpret_cast<const char*>(d.ptr<float>(y)), d.cols * sizeof(float));
  return static_cast<bool>(f);
}

cv::Mat1f readDisparityFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::int32_t rc[2] = {0, 0};
  f.read(reinterpret_cast<char*>(rc), sizeof(rc));
  if (!f || rc[0] <= 0 || rc[1] <= 0 || rc[0] > 100000 || rc[1] > 100000) return cv::Mat1f();
  cv::Mat1f d(rc[0], rc[1]);
  for (int y = 0; y < d.rows; ++y) f.read(reinterpret_cast<char*>(d.ptr<float>(y)), d.cols * sizeof(float));
  return f ? d : cv::Mat1f();
}

StereoStage::StereoStage(const StereoStageParams& params) : params_(params), period_(params.background) {}

void StereoStage::reset() {
  period_ = BackgroundPeriod(params_.background);
  last_background_stamp_ = 0.0;
  acc_l_.release();
  acc_r_.release();
  history_.clear();
  background_.reset();
  lower_.release();
  saved_ = BackgroundRecord();
  signature_ = InputSignature();
}

std::string StereoStage::updateParams(const StereoStageParams& p) {
  StereoStageParams next = p;
  next.method = params_.method;  // fixed at start
  next.background = params_.background;
  const std::string e = next.validate();
  if (!e.empty()) return e;
  if (next.background_margin != params_.background_margin && background_ && !background_->disparity.empty())
    lower_ = background_->disparity - static_cast<float>(next.background_margin);
  params_ = next;
  return std::string();
}

void StereoStage::setBackgroundStore(const std::string& prefix, const BackgroundRecord& saved) {
  store_prefix_ = prefix;
  saved_ = saved;
}

void StereoStage::fillOutputs(const cv::Mat1f& disparity, const StereoCamera& camera, StereoOutput* out) const {
  out->disparity = disparity;
  out->depth = disparityToDepth(disparity, camera, params_.tri);
  out->mesh = disparityToMesh(disparity, camera, params_.tri, &out->vertex_pixels);
}

void StereoStage::setBackground(const cv::Mat1f& disparity, const StereoInput& in, double stamp, int dmin, int dmax) {
  auto g = std::make_shared<BackgroundGeometry>();
  g->stamp = stamp;
  g->disparity = disparity;
  g->camera = in.camera;
  g->min_disparity = dmin;
  g->max_disparity = dmax;
  g->mesh = disparityToMesh(disparity, in.camera, params_.tri);
  background_ = g;
  if (params_.method == "graphcut") lower_ = disparity - static_cast<float>(params_.background_margin);
}

void StereoStage::finishBackground(const StereoInput& in, StereoOutput* out) {
  period_.close();
  const int n = period_.received();
  if (n < params_.background.frames)
    out->warn(formatNote("only %.0f of %.0f background pairs received (the others were dropped); the background geometry uses "
                  "those %.0f",
                  n, params_.background.frames, n));
  cv::Mat1f bg;
  int dmin = params_.gc.min_disparity, dmax = params_.gc.max_disparity;
  if (params_.method == "graphcut") {
    cv::Mat ml, mr;
    acc_l_.convertTo(ml, CV_8UC3, 1.0 / n);
    acc_r_.convertTo(mr, CV_8UC3, 1.0 / n);
    acc_l_.release();
    acc_r_.release();
    const StereoResult r = computeDisparity(ml, mr, cv::Mat(), params_.gc);
    if (!r.ok) {
      out->error("background stereo failed: " + r.error + "; no background bound, no background geometry");
      return;
    }
    bg = r.disparity;
    out->info(formatNote("background geometry from %.0f pairs (%.2f s)", n, r.seconds_cost + r.seconds_expansion + r.seconds_refine));
  } else {
    // Per-pixel median of the background disparities.
    bg = cv::Mat1f(history_.front().size(), kNaN);
    std::vector<float> v;
    for (int y = 0; y < bg.rows; ++y)
      for (int x = 0; x < bg.cols; ++x) {
        v.clear();
        for (const cv::Mat1f& h : history_)
          if (std::isfinite(h(y, x))) v.push_back(h(y, x));
        if (v.empty()) continue;
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        bg(y, x) = v[v.size() / 2];
      }
    history_.clear();
    dmin = history_dmin_;
    dmax = history_dmax_;
    out->info(formatNote("background geometry: median of %.0f disparities", n));
  }
  setBackground(bg, in, in.stamp, dmin, dmax);
  out->background_built = true;
  if (store_prefix_.empty()) return;
  const std::string path = store_prefix_ + "_bg_disparity.bin";
  if (!writeDisparityFile(path, bg)) {
    out->warn("background disparity not saved (writing " + path + " failed): a respawned node could not restore it");
    return;
  }
  out->record_written = true;
  out->record.valid = true;
  out->record.start = period_.start();
  out->record.end = last_background_stamp_;
  out->record.count = n;
  out->record.path = store_prefix_;
  out->record.signature = signature_;
}

void StereoStage::restore(const StereoInput& in, StereoOutput* out) {
  const double t = in.stamp;
  period_.classify(t);
  period_.close();
  std::string why;
  cv::Mat1f d;
  if (!params_.restore_background) {
    why = "restore_background is false";
  } else {
    d = readDisparityFile(saved_.path + "_bg_disparity.bin");
    if (d.empty()) why = "cannot read " + saved_.path + "_bg_disparity.bin";
    else if (d.size() != in.left.size()) why = "size differs";
  }
  if (!why.empty()) {
    out->error(formatNote("started mid-sequence (first pair at %.3f, background %.3f..%.3f) and the saved background is "
                   "unusable (",
                   t, saved_.start, saved_.end) +
               why + "): no background bound or geometry (matching a foreground pair would be wrong)");
    return;
  }
  const int dmin = externalDisparity() ? out->min_disparity : params_.gc.min_disparity;
  const int dmax = externalDisparity() ? out->max_disparity : params_.gc.max_disparity;
  setBackground(d, in, saved_.start, dmin, dmax);
  out->background_built = true;
  out->warn(formatNote("started mid-sequence (first pair at %.3f, background %.3f..%.3f): background disparity restored", t,
                saved_.start, saved_.end));
}

StereoOutput StereoStage::process(const StereoInput& in) {
  StereoOutput out;
  const double t = in.stamp;
  stamps_.drainInto(&period_);
  period_.observe(t);
  out.background = background_;
  const cv::Size size = in.left.size();
  if (in.left.empty() || in.left.type() != CV_8UC3) return out.drop("left image must be CV_8UC3 (rgb8)"), out;
  if (in.mask.empty() || in.mask.type() != CV_8UC1) return out.drop("mask must be CV_8UC1 (mono8)"), out;
  if (params_.method != "external" && (in.right.type() != CV_8UC3 || in.right.size() != size))
    return out.drop("right image must be CV_8UC3 of the left's size"), out;
  if (in.mask.size() != size) return out.drop("left, right and mask sizes differ"), out;
  if (size.width != in.camera.width || size.height != in.camera.height)
    return out.drop("image size differs from camera_info"), out;

  cv::Mat1f external;
  out.min_disparity = params_.gc.min_disparity;
  out.max_disparity = params_.gc.max_disparity;
  const auto t0 = std::chrono::steady_clock::now();
  if (params_.method == "external") {
    if (in.disparity.size() != size) return out.drop("disparity, image and mask sizes differ"), out;
    external = in.disparity.clone();
    invalidateOutside(&external, in.min_disparity, in.max_disparity);
    out.min_disparity = in.min_disparity;
    out.max_disparity = in.max_disparity;
  } else if (params_.method == "sgbm") {
    external = computeSgbmDisparity(in.left, in.right, in.camera, params_.sgbm);
    out.min_disparity = params_.sgbm.min_disparity;
    out.max_disparity = params_.sgbm.min_disparity + params_.sgbm.disparity_range - 1;
  }

  const auto signature = [&] {
    const StereoCamera& c = in.camera;
    return signatureOf({c.fx, c.fy, c.cx, c.cy, c.baseline, c.cx_right, double(c.width), double(c.height)}, in.left);
  };
  if (!period_.started() && saved_.valid && t > saved_.end + 1e-6) {
    const SignatureMatch m = compareSignatures(saved_.signature, signature());
    if (m.same) {
      restore(in, &out);
      out.background = background_;
    } else {
      out.info(formatNote("the saved background (%.3f..%.3f) is of another input (", saved_.start, saved_.end) + m.why +
               "): this input's background is learned");
      saved_ = BackgroundRecord();
    }
  }
  if (!period_.closed()) {
    const bool size_differs = params_.method == "graphcut" ? (!acc_l_.empty() && acc_l_.size() != size)
                                                           : (!history_.empty() && history_.front().size() != size);
    if (size_differs) return out.drop("size differs from the background frames'"), out;
    if (period_.classify(t) == BackgroundPeriod::Decision::kBackground) {
      if (period_.received() == 1) signature_ = signature();
      if (params_.method == "graphcut") {
        if (acc_l_.empty()) {
          acc_l_ = cv::Mat3f(size, cv::Vec3f(0, 0, 0));
          acc_r_ = cv::Mat3f(size, cv::Vec3f(0, 0, 0));
        }
        cv::Mat3f fl, fr;
        in.left.convertTo(fl, CV_32FC3);
        in.right.convertTo(fr, CV_32FC3);
        acc_l_ += fl;
        acc_r_ += fr;
      } else {
        history_.push_back(external);
        history_dmin_ = out.min_disparity;
        history_dmax_ = out.max_disparity;
      }
      last_background_stamp_ = t;
      if (period_.complete()) finishBackground(in, &out);
      // The empty scene has no foreground: an all-invalid disparity and an empty mesh.
      fillOutputs(cv::Mat1f(size, kNaN), in.camera, &out);
      out.status = StageStatus::kBackground;
      out.background = background_;
      out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return out;
    }
    if (!acc_l_.empty() || !history_.empty()) {
      finishBackground(in, &out);  // the first pair after the period
    } else {
      period_.close();
      out.error(formatNote("the first pair (%.3f) is past the background period (from %.3f): no background geometry (none is "
                    "matched on foreground); foreground stereo without the background bound",
                    t, period_.start()));
    }
    out.background = background_;
  }

  cv::Mat1f disparity;
  if (params_.method == "graphcut") {
    if (!lower_.empty() && lower_.size() != size) return out.drop("image size differs from the background's"), out;
    const StereoResult res = computeDisparity(in.left, in.right, in.mask, params_.gc, lower_);
    if (!res.ok) return out.drop(res.error), out;
    disparity = res.disparity;
    out.active_pixels = res.active_pixels;
    if (res.active_pixels == 0) {
      out.debug(formatNote("empty mask at %.3f", t));
    } else {
      const int valid = cv::countNonZero(res.disparity == res.disparity);  // NaN != NaN
      if (valid < res.active_pixels / 2) {
        out.warn(formatNote("only %.0f of %.0f foreground pixels got a valid disparity at %.3f (textureless, out of the label "
                     "range or behind the background bound)",
                     valid, res.active_pixels, t),
                 true);
      } else {
        const double flat = texturelessFraction(in.left, in.mask);
        // The smoothness term fills a textureless region with some disparity: kept, but its
        // depth is a guess.
        if (flat > 0.9)
          out.warn(formatNote("%.0f %% of the foreground is textureless at %.3f: its disparity and depth are unreliable",
                       100.0 * flat, t),
                   true);
      }
    }
  } else {
    disparity = maskDisparity(external, in.mask);
    out.active_pixels = cv::countNonZero(in.mask);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fillOutputs(disparity, in.camera, &out);
  return out;
}

}  // namespace stereo
}  // namespace fiv
