// fiv_batch_occlusion: the liquid drawn over the real object, through the offline pipeline
// (fiv_batch's stages on a bag) against fiv_synth's ground truth, per frame.
//
//   fiv_batch_occlusion --bag bags/two_objects.bag --gt two_objects_gt.bag [--frames N]
//                       [--config DIR] [--fluid water] [--save DIR]
//
// Occluded pixels: the true object (its mask) is nearer than the liquid's surface along the ray
// (eval_pipeline/occlusion_check.h, as fiv_score_pipeline on a pipeline.launch recording); changed:
// the composite differs from the input there. Each changed pixel is also split by what the
// compositor knew: our segmentation's mask there or not, and our stereo depth there within
// 5 % of the truth or not. Missed: liquid in front of the true scene outside the object that the
// composite leaves unchanged (what hiding more behind the object's edge costs). --save: per frame input | composite with the changed pixels in red.
#include "../batch/bag_frames.h"

#include "fluid_in_video/eval_pipeline/depth_raster.h"
#include "fluid_in_video/eval_pipeline/occlusion_check.h"
#include "fluid_in_video/pipeline/offline_pipeline.h"
#include "fluid_in_video/pipeline/pipeline_config.h"
#include "tools/common/cli.h"

#include <cv_bridge/cv_bridge.h>
#include <ros/package.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

namespace {

struct Truth {
  cv::Mat1b mask;
  cv::Mat1f depth;
};

// The truth by stamp (s, rounded to the microsecond: the input bag's stamps are the same).
long long key(double stamp) { return std::llround(stamp * 1e6); }

std::map<long long, Truth> readTruth(const std::string& path) {
  std::map<long long, Truth> truth;
  rosbag::Bag bag(path);
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    if (m.getTopic() != "/gt/left/mask" && m.getTopic() != "/gt/left/depth") continue;
    const auto msg = m.instantiate<sensor_msgs::Image>();
    Truth& t = truth[key(msg->header.stamp.toSec())];
    if (m.getTopic() == "/gt/left/mask") t.mask = cv_bridge::toCvCopy(*msg, "mono8")->image;
    else t.depth = cv_bridge::toCvCopy(*msg, "32FC1")->image;
  }
  return truth;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  fiv::pipeline::PipelineConfig cfg;
  const std::string package_dir = ros::package::getPath("fluid_in_video");
  cfg.config_dir = package_dir.empty() ? "" : package_dir + "/config";
  std::string bag_path, gt_path, save_dir;
  int max_frames = -1;
  fiv::cli::Parser cli("fiv_batch_occlusion",
                       "usage: fiv_batch_occlusion --bag BAG --gt GT.bag [options]\n"
                       "  The liquid drawn over the real object through fiv_batch's pipeline, per frame.\n");
  cli.add()("bag", po::value(&bag_path)->required(), "contract bag rendered by fiv_synth")
           ("gt", po::value(&gt_path)->required(), "its ground-truth bag (fiv_synth --gt)")
           ("frames", po::value(&max_frames)->default_value(-1), "stop after N stereo pairs (-1 = all)")
           ("fluid", po::value(&cfg.fluid)->default_value("water"), "fluid preset")
           ("scene", po::value(&cfg.scene)->default_value(""), "scene YAML (\"\" = scene_default)")
           ("config", po::value(&cfg.config_dir)->default_value(cfg.config_dir), "folder of the stage YAML files")
           ("save", po::value(&save_dir)->default_value(""), "per frame input | composite, changed pixels red");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (!save_dir.empty()) ::mkdir(save_dir.c_str(), 0755);

  fiv::pipeline::PipelineParams params;
  const std::string perr = fiv::pipeline::loadPipelineParams(cfg, &params);
  if (!perr.empty()) return std::fprintf(stderr, "fiv_batch_occlusion: parameters: %s\n", perr.c_str()), 2;
  const std::map<long long, Truth> truth = readTruth(gt_path);
  fiv::batch::BagFrames bag;
  std::string err;
  if (!bag.open(bag_path, &err)) return std::fprintf(stderr, "fiv_batch_occlusion: %s\n", err.c_str()), 1;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  const bool world_given = bag.worldFromCamera(params.fluid.world_frame, &world_from_camera, &err);

  fiv::eval_pipeline::OcclusionScore total;
  std::size_t unmasked = 0, depth_off = 0, visible = 0, missed = 0;
  std::printf("frame occluded changed changed%% changed_unmasked changed_depth_off liquid_visible missed\n");
  auto sink = [&](fiv::pipeline::FrameResult&& r) {
    const auto t = truth.find(key(r.stamp));
    if (t == truth.end() || t->second.mask.empty() || t->second.depth.empty() || r.fluid_surface.empty()) return;
    fiv::Mesh liquid = r.fluid_surface;
    const Eigen::Isometry3d cam_from_world = r.world_from_camera.inverse();
    fiv::transformMesh(cam_from_world.linear().cast<float>(), cam_from_world.translation().cast<float>(), &liquid);
    fiv::eval_pipeline::Pinhole cam;
    cam.fx = r.camera.fx, cam.fy = r.camera.fy, cam.cx = r.camera.cx, cam.cy = r.camera.cy;
    cam.size = r.composite.size();
    const cv::Mat1f liquid_depth = fiv::eval_pipeline::rasterizeDepth(liquid, cam);
    const fiv::eval_pipeline::OcclusionScore s = fiv::eval_pipeline::occludedPixelsChanged(
        r.composite, r.left, t->second.depth, t->second.mask, liquid_depth);
    total += s;
    // The changed pixels, by what the compositor had there.
    std::size_t f_unmasked = 0, f_depth_off = 0, f_visible = 0, f_missed = 0;
    cv::Mat shown = r.composite.clone();
    for (int y = 0; y < shown.rows; ++y)
      for (int x = 0; x < shown.cols; ++x) {
        const float zo = t->second.depth(y, x), zl = liquid_depth(y, x);
        if (!t->second.mask(y, x) && std::isfinite(zl) && zl < zo) {
          ++f_visible;
          if (r.composite.at<cv::Vec3b>(y, x) == r.left.at<cv::Vec3b>(y, x)) ++f_missed;
        }
        if (!t->second.mask(y, x) || !std::isfinite(zl) || !(zo < zl)) continue;
        if (r.composite.at<cv::Vec3b>(y, x) == r.left.at<cv::Vec3b>(y, x)) continue;
        shown.at<cv::Vec3b>(y, x) = cv::Vec3b(255, 0, 0);
        if (r.left_mask.empty() || !r.left_mask(y, x)) ++f_unmasked;
        const float d = r.disparity.empty() ? NAN : r.disparity(y, x);
        const double z = d > 0 ? r.camera.depthFromDisparity(d) : NAN;
        if (!(std::abs(z - zo) <= 0.05 * zo)) ++f_depth_off;
      }
    unmasked += f_unmasked;
    depth_off += f_depth_off;
    visible += f_visible;
    missed += f_missed;
    std::printf("%zu %zu %zu %.1f %zu %zu %zu %zu\n", r.index, s.occluded, s.changed, 100 * s.changedFraction(), f_unmasked,
                f_depth_off, f_visible, f_missed);
    std::fflush(stdout);
    if (!save_dir.empty()) {
      cv::Mat pair, bgr;
      cv::hconcat(r.left, shown, pair);
      cv::cvtColor(pair, bgr, cv::COLOR_RGB2BGR);
      char name[64];
      std::snprintf(name, sizeof(name), "/occlusion_%06zu.png", r.index);
      cv::imwrite(save_dir + name, bgr);
    }
  };
  fiv::pipeline::PipelineOptions options;
  options.world_given = world_given;
  options.fluid_surface = true;
  fiv::pipeline::OfflinePipeline pipe(params, world_from_camera, options, sink);
  if (!pipe.error().empty()) std::fprintf(stderr, "fiv_batch_occlusion: %s\n", pipe.error().c_str());
  bag.read(max_frames, [&](fiv::pipeline::PipelineFrame&& f) { pipe.push(std::move(f)); },
           [](const std::string&, const std::string& what) { std::fprintf(stderr, "%s\n", what.c_str()); });
  pipe.finish();
  std::printf("total occluded %zu changed %zu (%.2f %%), of them unmasked %zu, stereo depth > 5 %% off %zu; "
              "liquid visible %zu, missed %zu (%.2f %%)\n",
              total.occluded, total.changed, 100 * total.changedFraction(), unmasked, depth_off, visible, missed,
              visible ? 100.0 * missed / visible : 0.0);
  return 0;
}
