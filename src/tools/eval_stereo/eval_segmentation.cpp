// fiv_eval_segmentation: mask scorer and contact sheets for the segmentation back ends.
//
//   fiv_eval_segmentation synthetic [scene=walker] [frames=24] [seed=1]
//       Both back ends on a synthetic scene (fiv::synthetic::SceneRenderer), both cameras:
//       per-frame IoU, error rate and boundary F-measure against the exact masks, and the
//       min / mean over the object frames.
//   fiv_eval_segmentation video background=<bg.avi> video=<video.avi> out=<sheet.png>
//                         [frames=60,160,260,360] [backend=background_cut] [scale=0.5]
//       Real footage without ground truth (e.g. shared/data/multicam_room/camN): the model from
//       every frame of background.avi, then the listed frames of video.avi; a contact sheet
//       (rows: frame, Background Cut mask overlay, MOG2 mask overlay) for looking at.
#include "fluid_in_video/segmentation/segmenter.h"
#include "fluid_in_video/synthetic/scene.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace fiv::segmentation;

namespace {

int synthetic(std::map<std::string, std::string>& kv) {
  fiv::synthetic::SceneParams sp;
  if (kv.count("scene")) sp.scene = kv["scene"];
  sp.frames = kv.count("frames") ? std::atoi(kv["frames"].c_str()) : 24;
  if (kv.count("seed")) sp.seed = static_cast<unsigned>(std::atoi(kv["seed"].c_str()));
  fiv::synthetic::SceneRenderer scene(sp);
  const char* names[2] = {"background_cut", "mog2"};
  std::unique_ptr<Segmenter> seg[2][2];
  for (int b = 0; b < 2; ++b)
    for (int c = 0; c < 2; ++c) seg[b][c] = makeSegmenter(names[b], BackgroundCutParams(), Mog2Params());
  double min_iou[2][2] = {{1, 1}, {1, 1}}, sum_iou[2][2] = {}, sum_bf[2][2] = {}, sum_err[2][2] = {};
  int n = 0;
  std::printf("frame  bc_left_iou bc_right_iou mog2_left_iou mog2_right_iou\n");
  for (int i = 0; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    const cv::Mat* img[2] = {&f.left_rgb, &f.right_rgb};
    const cv::Mat* gt[2] = {&f.left_mask, &f.right_mask};
    if (f.background_only) {
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 2; ++c) seg[b][c]->addBackgroundFrame(*img[c]);
      continue;
    }
    std::printf("%5d ", i);
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        if (!seg[b][c]->ready()) seg[b][c]->finishBackground();
        const auto r = seg[b][c]->segment(*img[c]);
        const MaskScore s = scoreMask(r.mask, *gt[c]);
        min_iou[b][c] = std::min(min_iou[b][c], s.iou);
        sum_iou[b][c] += s.iou;
        sum_bf[b][c] += s.boundary_f;
        sum_err[b][c] += s.error_rate;
        std::printf(" %12.4f", s.iou);
      }
    std::printf("\n");
    ++n;
  }
  for (int b = 0; b < 2; ++b)
    for (int c = 0; c < 2; ++c)
      std::printf("%s %-14s %-5s IoU min %.4f mean %.4f  error rate %.4f  boundary F %.3f (%d frames)\n",
                  sp.scene.c_str(), names[b], c ? "right" : "left", min_iou[b][c], sum_iou[b][c] / n, sum_err[b][c] / n,
                  sum_bf[b][c] / n, n);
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
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s synthetic|video [key=value ...]\n", argv[0]);
    return 2;
  }
  std::map<std::string, std::string> kv;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq != std::string::npos) kv[a.substr(0, eq)] = a.substr(eq + 1);
  }
  const std::string mode = argv[1];
  if (mode == "synthetic") return synthetic(kv);
  if (mode == "video") return video(kv);
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
