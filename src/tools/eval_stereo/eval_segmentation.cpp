// fiv_eval_segmentation: mask scorer and contact sheets for the segmentation back ends.
//
//   fiv_eval_segmentation synthetic [scenes=walker,two_objects] [frames=12] [seed=1]
//                         [width=320 height=240] [shadows=0|1 flicker=F] [geometry=gt|stereo|none] [configs=...]
//                         [try="key=value,key=value;key=value"] [per_frame=1] [sheet=prefix [sheet_frame=N]]
//       Segments each synthetic scene (fiv::synthetic::SceneRenderer) with each config, both
//       cameras (StereoSegmenter), and prints per scene, config and camera the IoU min / mean
//       over the object frames, the error rate, the boundary F-measure and the share of the
//       objects' cast-shadow pixels (GT) labelled foreground. Configs: "old" (Background Cut
//       without shadow model, exposure compensation or geometry), "colour" (the defaults
//       without geometry), "default" (the defaults with the background geometry), "mog2", and
//       each ';'-separated set of `try` (the defaults with those keys changed). Background
//       geometry: geometry=gt the exact disparity of an empty frame, stereo (default) the
//       graph-cut stereo of the mean empty pair, as the stereo stage computes it (max disparity
//       max(63, 2 x width/320 x 32 - 1)), none appearance only. sheet: PNGs of one frame per
//       scene and config (rows left, right: image, evidence green + / red -, mask: right in
//       white, false foreground red, missed foreground blue).
//   fiv_eval_segmentation video background=<bg.avi> video=<video.avi> out=<sheet.png>
//                         [frames=60,160,260,360] [backend=background_cut] [scale=0.5]
//       Real footage without ground truth (e.g. shared/data/multicam_room/camN): the model from
//       every frame of background.avi, then the listed frames of video.avi; a contact sheet
//       (rows: frame, Background Cut mask overlay, MOG2 mask overlay) for looking at.
#include "fluid_in_video/segmentation/stereo_segmenter.h"
#include "fluid_in_video/synthetic/scene.h"
#ifdef FIV_HAVE_STEREO
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#endif
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace fiv::segmentation;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, sep))
    if (!t.empty()) out.push_back(t);
  return out;
}

// Sets one named field of the segmenter's parameters; false for an unknown key.
bool setParam(StereoSegmenterParams* p, const std::string& key, const std::string& value) {
  const double v = std::atof(value.c_str());
  BackgroundCutParams& b = p->background_cut;
  GeometryEvidenceParams& g = p->geometry;
  const std::map<std::string, double*> doubles = {
      {"shadow_weight", &b.shadow_weight}, {"change_weight", &b.change_weight}, {"geometry_weight", &b.geometry_weight},
      {"shadow_weight_appearance_only", &b.shadow_weight_appearance_only},
      {"shadow_min_brightness", &b.shadow_min_brightness}, {"shadow_max_brightness", &b.shadow_max_brightness},
      {"shadow_chroma", &b.shadow_chroma}, {"lambda", &b.lambda}, {"mix_alpha", &b.mix_alpha},
      {"fg_uniform_weight", &b.fg_uniform_weight}, {"min_sigma", &b.background.min_sigma},
      {"attenuation_k", &b.attenuation_k}, {"cost_scale", &g.cost_scale}, {"texture_scale", &g.texture_scale}, {"disparity_margin", &g.disparity_margin},
      {"fg_seed_evidence", &b.fg_seed_evidence}};
  const std::map<std::string, int*> ints = {{"census_window", &g.census_window}, {"fine_census_window", &g.fine_census_window}, {"aggregation_radius", &g.aggregation_radius},
                                            {"max_disparity", &g.max_disparity}, {"min_blob_area", &b.min_blob_area},
                                            {"fg_components", &b.fg_components}, {"gmm_components", &b.background.gmm_components}};
  if (doubles.count(key)) *doubles.at(key) = v;
  else if (ints.count(key)) *ints.at(key) = static_cast<int>(v);
  else if (key == "compensate_exposure") b.compensate_exposure = v != 0;
  else if (key == "use_geometry") p->use_geometry = v != 0;
  else if (key == "shiftable_windows") g.shiftable_windows = v != 0;
  else return false;
  return true;
}

struct CameraStats {
  double min_iou = 1, sum_iou = 0, sum_err = 0, sum_bf = 0, shadow_fg = 0, shadow_px = 0, fp = 0, fn = 0, truth = 0;
  int frames = 0;
};

struct Config {
  std::string name;
  StereoSegmenterParams params;
  bool geometry = true;
};

// Mean of the empty frames (CV_8UC3), as the stereo stage matches it.
cv::Mat meanImage(const std::vector<cv::Mat>& frames) {
  cv::Mat acc(frames[0].size(), CV_32FC3, cv::Scalar::all(0));
  for (const cv::Mat& m : frames) cv::accumulate(m, acc);
  cv::Mat out;
  acc.convertTo(out, CV_8UC3, 1.0 / frames.size());
  return out;
}

int synthetic(std::map<std::string, std::string>& kv) {
  const std::vector<std::string> scenes = split(kv.count("scenes") ? kv["scenes"] : (kv.count("scene") ? kv["scene"] : "walker,two_objects"), ',');
  const std::string geometry = kv.count("geometry") ? kv["geometry"] : "stereo";
  const bool per_frame = kv.count("per_frame") && kv["per_frame"] == "1";
  std::vector<Config> configs;
  for (const std::string& c : split(kv.count("configs") ? kv["configs"] : "old,colour,default", ',')) {
    Config cfg;
    cfg.name = c;
    if (c == "old") {
      cfg.params.background_cut = BackgroundCutParams();
      cfg.params.background_cut.shadow_weight = 0;
      cfg.params.background_cut.change_weight = 0;
      cfg.params.background_cut.geometry_weight = 0;
      cfg.params.background_cut.compensate_exposure = false;
      cfg.geometry = false;
    } else if (c == "colour") {
      cfg.geometry = false;
    } else if (c == "mog2") {
      cfg.params.backend = "mog2";
      cfg.geometry = false;
    } else if (c != "default") {
      std::fprintf(stderr, "unknown config %s (old, colour, default, mog2)\n", c.c_str());
      return 2;
    }
    configs.push_back(cfg);
  }
  for (const std::string& set : split(kv.count("try") ? kv["try"] : "", ';')) {
    Config cfg;
    cfg.name = set;
    for (const std::string& kvp : split(set, ',')) {
      const auto eq = kvp.find('=');
      if (eq == std::string::npos || !setParam(&cfg.params, kvp.substr(0, eq), kvp.substr(eq + 1))) {
        std::fprintf(stderr, "bad try entry '%s'\n", kvp.c_str());
        return 2;
      }
    }
    configs.push_back(cfg);
  }
  for (Config& c : configs) {
    const std::string e = c.params.validate();
    if (!e.empty()) {
      std::fprintf(stderr, "config %s: %s\n", c.name.c_str(), e.c_str());
      return 2;
    }
  }

  for (const std::string& scene_name : scenes) {
    fiv::synthetic::SceneParams sp;
    sp.scene = scene_name;
    sp.frames = kv.count("frames") ? std::atoi(kv["frames"].c_str()) : 12;
    if (kv.count("seed")) sp.seed = static_cast<unsigned>(std::atoi(kv["seed"].c_str()));
    if (kv.count("width")) sp.width = std::atoi(kv["width"].c_str());
    if (kv.count("height")) sp.height = std::atoi(kv["height"].c_str());
    sp.fx = 300.0 * sp.width / 320.0;
    if (kv.count("shadows")) sp.shadows = std::atoi(kv["shadows"].c_str());
    if (kv.count("flicker")) sp.exposure_flicker = std::atof(kv["flicker"].c_str());
    if (!sp.validate().empty()) {
      std::fprintf(stderr, "%s\n", sp.validate().c_str());
      return 2;
    }
    const fiv::synthetic::SceneRenderer scene(sp);
    std::vector<fiv::synthetic::Frame> frames;
    for (int i = 0; i < scene.numFrames(); ++i) frames.push_back(scene.render(i));
    // Background geometry of the empty scene.
    cv::Mat1f bg_left, bg_right;
    const int max_d = std::max(63, static_cast<int>(2.0 * sp.width / 320.0 * 32.0) - 1);
    if (geometry == "gt") {
      bg_left = frames[0].left_disparity;
      bg_right = frames[0].right_disparity;
    } else if (geometry == "stereo") {
#ifdef FIV_HAVE_STEREO
      std::vector<cv::Mat> lefts, rights;
      for (const auto& f : frames)
        if (f.background_only) {
          lefts.push_back(f.left_rgb);
          rights.push_back(f.right_rgb);
        }
      const cv::Mat ml = meanImage(lefts), mr = meanImage(rights);
      fiv::stereo::GraphCutStereoParams gp;
      gp.max_disparity = max_d;
      const auto t0 = std::chrono::steady_clock::now();
      const fiv::stereo::StereoResult sr = fiv::stereo::computeDisparity(ml, mr, cv::Mat(), gp);
      if (!sr.ok) {
        std::fprintf(stderr, "stereo: %s\n", sr.error.c_str());
        return 1;
      }
      bg_left = sr.disparity;
      double bad = 0, n = 0;
      for (int y = 0; y < bg_left.rows; ++y)
        for (int x = 0; x < bg_left.cols; ++x) {
          const float d = bg_left(y, x), t = frames[0].left_disparity.at<float>(y, x);
          n += 1;
          bad += !(std::abs(d - t) <= 1.0f);
        }
      std::printf("%s: background stereo (graph cut, 0..%d) %.1f s, bad-1.0 %.2f %% of all pixels\n", scene_name.c_str(),
                  max_d, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 100.0 * bad / n);
#else
      std::fprintf(stderr, "geometry=stereo needs the stereo stage configured\n");
      return 2;
#endif
    } else if (geometry != "none") {
      std::fprintf(stderr, "geometry must be gt, stereo or none\n");
      return 2;
    }

    for (const Config& cfg : configs) {
      StereoSegmenterParams params = cfg.params;
      params.geometry.max_disparity = std::max(params.geometry.max_disparity, max_d);
      StereoSegmenter seg(params);
      CameraStats st[2];
      double seconds = 0;
      for (const auto& f : frames) {
        if (f.background_only) {
          seg.addBackgroundPair(f.left_rgb, f.right_rgb);
          continue;
        }
        if (!seg.ready()) {
          std::string err;
          if (!seg.finishBackground(&err)) {
            std::fprintf(stderr, "%s\n", err.c_str());
            return 1;
          }
          if (cfg.geometry && !bg_left.empty()) seg.setBackgroundDisparity(bg_left, bg_right);
        }
        const auto t0 = std::chrono::steady_clock::now();
        const StereoSegmentation r = seg.segment(f.left_rgb, f.right_rgb);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!r.ok) {
          std::fprintf(stderr, "%s\n", r.error.c_str());
          return 1;
        }
        if (per_frame) std::printf("%s %s frame %d", scene_name.c_str(), cfg.name.c_str(), f.index);
        for (int c = 0; c < 2; ++c) {
          const cv::Mat1b& m = c ? r.right_mask : r.left_mask;
          const cv::Mat1b gt = c ? f.right_mask : f.left_mask, sh = c ? f.right_shadow : f.left_shadow;
          const MaskScore s = scoreMask(m, gt);
          st[c].min_iou = std::min(st[c].min_iou, s.iou);
          st[c].sum_iou += s.iou;
          st[c].sum_err += s.error_rate;
          st[c].sum_bf += s.boundary_f;
          st[c].shadow_px += cv::countNonZero(sh);
          st[c].shadow_fg += cv::countNonZero(sh & m);
          st[c].fp += cv::countNonZero(m & ~gt);
          st[c].fn += cv::countNonZero(~m & gt);
          st[c].truth += cv::countNonZero(gt);
          st[c].frames++;
          if (per_frame) std::printf("  %s IoU %.4f", c ? "right" : "left", s.iou);
        }
        if (per_frame) std::printf("\n");
        const int sheet_frame = kv.count("sheet_frame") ? std::atoi(kv["sheet_frame"].c_str()) : sp.background_frames + sp.frames / 2;
        if (kv.count("sheet") && f.index == sheet_frame) {
          cv::Mat row[2];
          for (int c = 0; c < 2; ++c) {
            const cv::Mat& rgb = c ? f.right_rgb : f.left_rgb;
            cv::Mat bgr, ev(rgb.size(), CV_8UC3, cv::Scalar(128, 128, 128));
            cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
            const cv::Mat1f& e = c ? r.right_evidence : r.left_evidence;
            if (!e.empty())
              for (int y = 0; y < e.rows; ++y)
                for (int x = 0; x < e.cols; ++x) {
                  const float v = e(y, x);
                  ev.at<cv::Vec3b>(y, x) = v >= 0 ? cv::Vec3b(128, static_cast<uchar>(128 + 127 * v), 128)
                                                  : cv::Vec3b(128, 128, static_cast<uchar>(128 - 127 * v));
                }
            // Mask errors: false foreground red, missed foreground blue, the rest grey / white.
            const cv::Mat1b& mk = c ? r.right_mask : r.left_mask;
            const cv::Mat& truth = c ? f.right_mask : f.left_mask;
            cv::Mat m3(mk.size(), CV_8UC3);
            for (int y = 0; y < mk.rows; ++y)
              for (int x = 0; x < mk.cols; ++x) {
                const bool a = mk(y, x) != 0, b = truth.at<uchar>(y, x) != 0;
                m3.at<cv::Vec3b>(y, x) = a && b ? cv::Vec3b(255, 255, 255) : a ? cv::Vec3b(0, 0, 255) : b ? cv::Vec3b(255, 0, 0) : bgr.at<cv::Vec3b>(y, x) / 3;
              }
            cv::hconcat(std::vector<cv::Mat>{bgr, ev, m3}, row[c]);
          }
          cv::Mat sheet;
          cv::vconcat(row[0], row[1], sheet);
          cv::imwrite(kv["sheet"] + "_" + scene_name + "_" + cfg.name + ".png", sheet);
        }
      }
      for (int c = 0; c < 2; ++c) {
        const CameraStats& t = st[c];
        const int n = std::max(1, t.frames);
        std::printf("%-12s %-28s %-5s IoU min %.4f mean %.4f  error %.4f  boundary F %.3f  shadow->fg %.3f  "
                    "false fg %.3f missed %.3f of the object  (%d frames, %.0f ms/pair)\n",
                    scene_name.c_str(), cfg.name.c_str(), c ? "right" : "left", t.min_iou, t.sum_iou / n, t.sum_err / n,
                    t.sum_bf / n, t.shadow_px > 0 ? t.shadow_fg / t.shadow_px : 0.0, t.fp / std::max(1.0, t.truth),
                    t.fn / std::max(1.0, t.truth), t.frames, 1e3 * seconds / n);
      }
      std::fflush(stdout);
    }
  }
  return 0;
}

cv::Mat overlay(const cv::Mat& bgr, const cv::Mat1b& mask) {
  cv::Mat out = bgr.clone();
  cv::Mat tint(bgr.size(), CV_8UC3, cv::Scalar(0, 0, 255));
  cv::Mat blended;
  cv::addWeighted(bgr, 0.5, tint, 0.5, 0, blended);
  blended.copyTo(out, mask);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(out, contours, -1, cv::Scalar(0, 255, 255), 1);
  return out;
}

int video(std::map<std::string, std::string>& kv) {
  if (!kv.count("background") || !kv.count("video") || !kv.count("out")) {
    std::fprintf(stderr, "video mode needs background=, video= and out=\n");
    return 2;
  }
  const double scale = kv.count("scale") ? std::atof(kv["scale"].c_str()) : 0.5;
  std::vector<int> frames = {60, 160, 260, 360};
  if (kv.count("frames")) {
    frames.clear();
    std::stringstream ss(kv["frames"]);
    std::string t;
    while (std::getline(ss, t, ',')) frames.push_back(std::atoi(t.c_str()));
  }
  auto bc = makeSegmenter("background_cut", BackgroundCutParams(), Mog2Params());
  auto mog = makeSegmenter("mog2", BackgroundCutParams(), Mog2Params());
  cv::VideoCapture bgcap(kv["background"]);
  if (!bgcap.isOpened()) {
    std::fprintf(stderr, "cannot open %s\n", kv["background"].c_str());
    return 1;
  }
  cv::Mat f;
  int nbg = 0;
  while (bgcap.read(f)) {
    cv::Mat s;
    cv::resize(f, s, cv::Size(), scale, scale, cv::INTER_AREA);
    bc->addBackgroundFrame(s);
    mog->addBackgroundFrame(s);
    ++nbg;
  }
  std::string err;
  if (!bc->finishBackground(&err) || !mog->finishBackground(&err)) {
    std::fprintf(stderr, "background: %s\n", err.c_str());
    return 1;
  }
  cv::VideoCapture cap(kv["video"]);
  std::vector<cv::Mat> cols;
  int idx = 0;
  std::size_t next = 0;
  while (next < frames.size() && cap.read(f)) {
    cv::Mat s;
    cv::resize(f, s, cv::Size(), scale, scale, cv::INTER_AREA);
    // Every frame goes through both (the foreground GMM follows the video); kept frames are drawn.
    const auto rb = bc->segment(s);
    const auto rm = mog->segment(s);
    if (idx == frames[next]) {
      cv::Mat col;
      cv::Mat a = s.clone();
      cv::putText(a, "frame " + std::to_string(idx), cv::Point(5, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
      cv::Mat b = overlay(s, rb.mask), c = overlay(s, rm.mask);
      cv::putText(b, "Background Cut", cv::Point(5, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
      cv::putText(c, "MOG2", cv::Point(5, 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
      cv::vconcat(std::vector<cv::Mat>{a, b, c}, col);
      cols.push_back(col);
      std::printf("frame %d: Background Cut %d px, MOG2 %d px foreground\n", idx, cv::countNonZero(rb.mask),
                  cv::countNonZero(rm.mask));
      ++next;
    }
    ++idx;
  }
  if (cols.empty()) {
    std::fprintf(stderr, "no frame read from %s\n", kv["video"].c_str());
    return 1;
  }
  cv::Mat sheet;
  cv::hconcat(cols, sheet);
  cv::imwrite(kv["out"], sheet);
  std::printf("%d background frames; sheet %s (%dx%d)\n", nbg, kv["out"].c_str(), sheet.cols, sheet.rows);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string mode;
  const char* kKeys[] = {"scene", "scenes", "frames", "seed", "width", "height", "shadows", "flicker", "geometry",
                         "configs", "try", "per_frame", "sheet", "sheet_frame", "background", "video", "out", "scale"};
  fiv::cli::Parser cli("fiv_eval_segmentation",
                       "usage: fiv_eval_segmentation synthetic [scenes=walker,two_objects] [frames=12] [seed=1]\n"
                       "                             [width=320 height=240] [shadows=0|1 flicker=F] [geometry=gt|stereo|none]\n"
                       "                             [configs=...] [try=\"key=value,...;...\"] [per_frame=1] [sheet=prefix [sheet_frame=N]]\n"
                       "       fiv_eval_segmentation video background=<bg.avi> video=<video.avi> out=<sheet.png>\n"
                       "                             [frames=60,160,260,360] [scale=0.5]\n"
                       "  (see the file's top; key=value or --key value)\n");
  cli.add()("mode", po::value(&mode)->required(), "synthetic | video");
  for (const char* k : kKeys) cli.add()(k, po::value<std::string>(), "(key=value)");
  cli.positional("mode", 1);
  cli.allowKeyValue();
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  std::map<std::string, std::string> kv;
  for (const char* k : kKeys)
    if (cli.given(k)) kv[k] = cli.values()[k].as<std::string>();
  if (mode == "synthetic") return synthetic(kv);
  if (mode == "video") return video(kv);
  return cli.usageError("unknown mode " + mode + " (synthetic | video)");
}
