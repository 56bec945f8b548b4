// Visual hull of the real four-camera room footage (shared/data/multicam_room):
//   fiv_visual_hull_room <data_dir> <out_dir> [first=100] [count=5] [step=20] [voxel=0.03] [misses=0] [diag=0]
//                        [backend=background_cut]
// Silhouettes: one segmentation-stage segmenter per camera (background_cut or mog2, default
// parameters) learned on every 5th frame of its background.avi, components under 400 px
// dropped (as the visual-hull stage does). Carving bounds: a coarse pass over the box spanned by
// the camera centres finds the person, a fine pass at `voxel` carves around it. Writes
// hull_<frame>.ply, one overlay PNG per frame (the hull's edges projected into camera 1) and
// prints per-frame figures (watertight, components, volume, time).
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/visual_hull.h"
#include "fluid_in_video/segmentation/segmenter.h"
#include "tools/common/cli.h"

#include <Eigen/Geometry>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

using namespace fiv;
using namespace fiv::completion;

namespace {
// A segmenter learned on every `stride`-th frame of the clip at `path`; frame size in *size.
std::unique_ptr<segmentation::Segmenter> learnBackground(const std::string& path, int stride, const std::string& backend,
                                                         cv::Size* size, std::string* err) {
  auto seg = segmentation::makeSegmenter(backend, segmentation::BackgroundCutParams(), segmentation::Mog2Params());
  if (!seg) {
    *err = "unknown backend " + backend;
    return nullptr;
  }
  cv::VideoCapture cap(path);
  cv::Mat f;
  for (int i = 0; cap.read(f); ++i) {
    if (i % stride) continue;
    *size = f.size();
    if (!seg->addBackgroundFrame(f, err)) return nullptr;
  }
  if (size->area() == 0) {
    *err = "cannot read " + path;
    return nullptr;
  }
  if (!seg->finishBackground(err)) return nullptr;
  return seg;
}
}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string dir, out_dir, backend = "background_cut";
  std::map<std::string, double> kv = {{"first", 100}, {"count", 5}, {"step", 20}, {"voxel", 0.03}, {"misses", 0}, {"diag", 0}, {"head", 10}};
  fiv::cli::Parser cli("fiv_visual_hull_room",
                       "usage: fiv_visual_hull_room <multicam_room dir> <out dir> [first=100] [count=5] [step=20] [voxel=0.03]\n"
                       "                            [misses=0] [diag=0] [head=10] [backend=background_cut|mog2]\n"
                       "  Visual hull of the real four-camera room footage (see the file's top).\n");
  cli.add()("data_dir", po::value(&dir)->required(), "shared/data/multicam_room (first bare word)")(
      "out_dir", po::value(&out_dir)->required(), "output folder (second bare word)");
  for (const auto& k : kv) cli.add()(k.first.c_str(), po::value<double>(), "(key=value, a number)");
  cli.add()("backend", po::value(&backend), "silhouettes: background_cut (default) or mog2");
  cli.positional("data_dir", 1);
  cli.positional("out_dir", 1);
  cli.allowKeyValue();
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  for (auto& k : kv)
    if (cli.given(k.first)) k.second = cli.values()[k.first].as<double>();
  std::vector<CalibratedCamera> cams;
  std::vector<std::unique_ptr<segmentation::Segmenter>> segmenters;
  std::vector<cv::VideoCapture> videos;
  for (int c = 1; c <= 4; ++c) {
    const std::string cd = dir + "/cam" + std::to_string(c);
    cv::Size size;
    std::string err;
    segmenters.push_back(learnBackground(cd + "/background.avi", 5, backend, &size, &err));
    if (!segmenters.back()) { std::fprintf(stderr, "cam%d: %s\n", c, err.c_str()); return 1; }
    CalibratedCamera cam;
    if (!readCameraConfig(cd + "/config.xml", 1000.0, size.width, size.height, &cam, &err)) { std::fprintf(stderr, "%s\n", err.c_str()); return 1; }
    const Eigen::Vector3d cc = cam.centre();
    std::printf("cam%d centre %.2f %.2f %.2f m, %dx%d\n", c, cc.x(), cc.y(), cc.z(), cam.width, cam.height);
    cams.push_back(cam);
    videos.emplace_back(cd + "/video.avi");
  }
  // Bounds: the box of the camera centres (they stand in the room's corners), floor z in [.., ..].
  Eigen::Vector3f lo = cams[0].centre().cast<float>(), hi = lo;
  for (const auto& c : cams) { lo = lo.cwiseMin(c.centre().cast<float>()); hi = hi.cwiseMax(c.centre().cast<float>()); }
  const int first = static_cast<int>(kv["first"]), count = static_cast<int>(kv["count"]), step = static_cast<int>(kv["step"]);
  int frame_index = 0;
  std::vector<cv::Mat> frames(4);
  std::printf("frame watertight components vertices volume_m3 bbox_m ms\n");
  for (int k = 0; k < count; ++k) {
    const int target = first + k * step;
    bool ok = true;
    while (frame_index <= target && ok) {
      for (int c = 0; c < 4; ++c) ok = ok && videos[c].read(frames[c]);
      ++frame_index;
    }
    if (!ok) { std::printf("video ended before frame %d\n", target); break; }
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<cv::Mat> masks(4);
    for (int c = 0; c < 4; ++c) {
      segmentation::SegmentationResult sr = segmenters[c]->segment(frames[c]);
      if (!sr.ok) { std::fprintf(stderr, "%d cam%d: %s\n", target, c + 1, sr.error.c_str()); return 1; }
      segmentation::removeSmallBlobs(&sr.mask, 400);
      masks[c] = sr.mask;
    }
    VisualHullParams coarse;
    coarse.min_corner = Eigen::Vector3f(lo.x(), lo.y(), std::min(lo.z(), -2.5f));
    coarse.max_corner = Eigen::Vector3f(hi.x(), hi.y(), std::max(hi.z(), 0.2f));
    coarse.voxel_size = 0.08f;
    coarse.smoothing_passes = 0;
    coarse.keep_largest = true;
    coarse.max_misses = static_cast<int>(kv["misses"]);
    const VisualHullResult c0 = visualHull(cams, masks, coarse);
    if (!c0.error.empty()) { std::printf("%d coarse: %s\n", target, c0.error.c_str()); continue; }
    Eigen::Vector3f blo, bhi;
    boundingBox(c0.mesh, &blo, &bhi);
    VisualHullParams fine;
    fine.min_corner = blo.array() - 0.2f;
    fine.max_corner = bhi.array() + 0.2f;
    fine.voxel_size = static_cast<float>(kv["voxel"]);
    fine.keep_largest = true;
    fine.max_misses = static_cast<int>(kv["misses"]);
    const VisualHullResult r = visualHull(cams, masks, fine);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.error.empty()) { std::printf("%d: %s\n", target, r.error.c_str()); continue; }
    const MeshTopology topo = analyzeTopology(r.mesh);
    boundingBox(r.mesh, &blo, &bhi);
    const Eigen::Vector3f ext = bhi - blo;
    std::printf("%d %d %zu %zu %.4f %.2fx%.2fx%.2f %.0f\n", target, topo.watertight() ? 1 : 0, topo.components,
                r.mesh.numVertices(), signedVolume(r.mesh), ext.x(), ext.y(), ext.z(), ms);
    writePly(out_dir + "/hull_" + std::to_string(target) + ".ply", r.mesh);
    if (kv["diag"] != 0) {
      // Which camera carves what (run with misses=1): the vertices of this hull farther than 2
      // voxels from the all-cameras (misses=0) hull are what one camera carves away; per camera,
      // how many of them project onto its background, their centroid, and how far (px) they land
      // from its silhouette.
      VisualHullParams strict = fine;
      strict.max_misses = 0;
      const VisualHullResult r0 = visualHull(cams, masks, strict);
      const MeshDistance d0(r0.mesh);
      std::vector<std::size_t> carved;
      for (std::size_t i = 0; i < r.mesh.numVertices(); ++i)
        if (d0.distance(r.mesh.positions[i]) > 2 * fine.voxel_size && r.mesh.positions[i].z() < blo.z() + kv["head"]) carved.push_back(i);
      std::printf("  diag: %zu of %zu vertices of the misses=%d hull are > 2 voxels from the misses=0 hull\n", carved.size(),
                  r.mesh.numVertices(), fine.max_misses);
      for (int c = 0; c < 4; ++c) {
        std::vector<cv::Point3f> pts;
        for (std::size_t i : carved) pts.emplace_back(r.mesh.positions[i].x(), r.mesh.positions[i].y(), r.mesh.positions[i].z());
        if (pts.empty()) break;
        std::vector<cv::Point2f> px;
        cv::Mat rvec;
        cv::Rodrigues(cv::Mat(cams[c].R), rvec);
        cv::projectPoints(pts, rvec, cv::Mat(cams[c].t), cv::Mat(cams[c].K), cams[c].distortion, px);
        cv::Mat dist;
        cv::distanceTransform(masks[c] == 0, dist, cv::DIST_L2, 5);
        std::vector<float> d;
        Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
        cv::Point2f offset(0, 0);
        for (std::size_t i = 0; i < px.size(); ++i) {
          const int u = cvRound(px[i].x), v = cvRound(px[i].y);
          if (u < 0 || v < 0 || u >= masks[c].cols || v >= masks[c].rows || masks[c].at<uchar>(v, u)) continue;
          d.push_back(dist.at<float>(v, u));
          centroid += r.mesh.positions[carved[i]];
        }
        {  // The carved vertices (red: on this camera's background) over the frame and silhouette.
          cv::Mat view = frames[c].clone();
          cv::Mat tint(view.size(), view.type(), cv::Scalar(255, 255, 255));
          tint.copyTo(view, masks[c]);
          cv::addWeighted(view, 0.4, frames[c], 0.6, 0, view);
          for (const auto& q : px) {
            const int u = cvRound(q.x), v = cvRound(q.y);
            const bool bg = u >= 0 && v >= 0 && u < masks[c].cols && v < masks[c].rows && !masks[c].at<uchar>(v, u);
            cv::circle(view, q, 1, bg ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 200, 0), -1);
          }
          cv::imwrite(out_dir + "/diag_" + std::to_string(target) + "_cam" + std::to_string(c + 1) + ".png", view);
        }
        std::sort(d.begin(), d.end());
        if (!d.empty()) centroid /= static_cast<float>(d.size());
        std::printf("  diag cam%d: %zu of %zu vertices on background, distance to silhouette median %.1f px, p90 %.1f px, "
                    "centroid %.2f %.2f %.2f (hull z %.2f..%.2f)\n", c + 1, d.size(), px.size(), d.empty() ? 0.f : d[d.size() / 2],
                    d.empty() ? 0.f : d[d.size() * 9 / 10], centroid.x(), centroid.y(), centroid.z(), blo.z(), bhi.z());
      }
    }
    // Overlay in camera 1: silhouette tinted, hull edges projected.
    cv::Mat view = frames[0].clone();
    cv::Mat tint(view.size(), view.type(), cv::Scalar(0, 0, 255));
    tint.copyTo(view, masks[0]);
    cv::addWeighted(view, 0.35, frames[0], 0.65, 0, view);
    std::vector<cv::Point3f> pts;
    for (const auto& p : r.mesh.positions) pts.emplace_back(p.x(), p.y(), p.z());
    std::vector<cv::Point2f> px;
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(cams[0].R), rvec);
    cv::projectPoints(pts, rvec, cv::Mat(cams[0].t), cv::Mat(cams[0].K), cams[0].distortion, px);
    const Eigen::Vector3d cc = cams[0].centre();
    for (std::size_t t = 0; t < r.mesh.triangles.size(); t += 2) {
      const auto& tr = r.mesh.triangles[t];
      const Eigen::Vector3f ctr = (r.mesh.positions[tr[0]] + r.mesh.positions[tr[1]] + r.mesh.positions[tr[2]]) / 3.f;
      const Eigen::Vector3f nrm = (r.mesh.positions[tr[1]] - r.mesh.positions[tr[0]]).cross(r.mesh.positions[tr[2]] - r.mesh.positions[tr[0]]);
      const bool front = nrm.dot(cc.cast<float>() - ctr) > 0;
      const cv::Scalar col = front ? cv::Scalar(80, 255, 80) : cv::Scalar(255, 160, 40);
      if (!front) continue;
      for (int e = 0; e < 3; ++e) cv::line(view, px[tr[e]], px[tr[(e + 1) % 3]], col, 1, cv::LINE_AA);
    }
    cv::imwrite(out_dir + "/hull_" + std::to_string(target) + "_cam1.png", view);
    // The four silhouettes, 2x2, half size.
    std::vector<cv::Mat> small(4);
    for (int c = 0; c < 4; ++c) {
      cv::Mat m3;
      cv::cvtColor(masks[c], m3, cv::COLOR_GRAY2BGR);
      cv::addWeighted(frames[c], 0.5, m3, 0.5, 0, m3);
      cv::resize(m3, small[c], cv::Size(), 0.5, 0.5);
    }
    cv::Mat top, bottom, grid;
    cv::hconcat(small[0], small[1], top);
    cv::hconcat(small[2], small[3], bottom);
    cv::vconcat(top, bottom, grid);
    cv::imwrite(out_dir + "/masks_" + std::to_string(target) + ".png", grid);
  }
  return 0;
}
