// fiv_score_pipeline: scores what pipeline.launch published (a bag recorded by
// launch/record_pipeline.launch) against fiv_synth's ground-truth bag, per foreground frame and
// per camera (docs/evaluation.md):
//
//   fiv_score_pipeline --recorded outputs.bag --gt scene_gt.bag [--name walker] [--csv frames.csv]
//                      [--summary summary.txt] [--markdown report.md] [--spacing 0.01] [--voxel 0.005]
//                      [--completeness 0.05] [--object-gap 0.05] [--boundary-tolerance 2]
//                      [--disparity-threshold 1] [--occlusion-tolerance 0] [--ns fiv] [--camera /stereo]
//
// --ns and --camera are pipeline.launch's (and record_pipeline.launch's) arguments of the same
// names: the recorded topics are <ns>/left/mask ... and <camera>/left/image_rect_color, a
// relative camera under ns.
// Exit 0 when every foreground frame was scored, 1 when a bag cannot be read or a frame lacks
// an output (the summary says which), 2 on bad options.
#include "fluid_in_video/eval_pipeline/depth_raster.h"
#include "fluid_in_video/eval_pipeline/disparity_scores.h"
#include "fluid_in_video/eval_pipeline/liquid_inside.h"
#include "fluid_in_video/eval_pipeline/occlusion_check.h"
#include "fluid_in_video/eval_pipeline/shape_scores.h"
#include "fluid_in_video/eval_pipeline/solid_union.h"
#include "fluid_in_video/eval_pipeline/surface_samples.h"
#include "fluid_in_video/eval_pipeline/closest_surface_point.h"
#include "fluid_in_video/segmentation/segmenter.h"
#include "fiv_ros/conversions.h"
#include "tools/common/cli.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <stereo_msgs/DisparityImage.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

using namespace fiv;
using namespace fiv::eval_pipeline;

namespace {

struct Options {
  std::string recorded, gt, name = "scene", csv, summary, markdown;
  std::string ns = "fiv", camera = "/stereo";  // pipeline.launch's ns:= and camera:=
  std::vector<std::string> outputs;            // the recorded topics scored, kOutputNames resolved
  ShapeParams shape;
  int boundary_tolerance = 2;       // px, as the segmentation stage's figures
  double disparity_threshold = 1.0;  // px (bad-1.0)
  int occlusion_tolerance = 0;       // grey levels
};

const char* kUsage =
    "usage: fiv_score_pipeline --recorded outputs.bag --gt scene_gt.bag [--name NAME] [--csv FILE]\n"
    "         [--summary FILE] [--markdown FILE] [--spacing M] [--voxel M] [--completeness SHARE]\n"
    "         [--object-gap M] [--boundary-tolerance PX] [--disparity-threshold PX] [--occlusion-tolerance LEVELS]\n"
    "         [--ns NS] [--camera NS]\n";

// The outputs scored, in this order (the left image last: under the camera's namespace, the rest under ns).
const char* const kOutputNames[] = {"left/mask",     "right/mask",    "disparity",       "object_mesh",
                                    "fluid/volume",  "fluid/surface", "composite/image", "left/image_rect_color"};
enum Output { kLeftMask, kRightMask, kDisparity, kObjectMesh, kVolume, kSurface, kComposite, kInput, kOutputCount };

// A namespace as roslaunch resolves it from the global one ("fiv" -> "/fiv", "" -> "").
std::string globalNamespace(const std::string& ns) {
  const std::size_t b = ns.find_first_not_of('/'), e = ns.find_last_not_of('/');
  return b == std::string::npos ? "" : "/" + ns.substr(b, e - b + 1);
}

// The command line into *o (fiv::cli::Parser): -1 to go on, else the exit status.
int parse(int argc, char** argv, Options* o) {
  namespace po = fiv::cli::po;
  fiv::cli::Parser cli("fiv_score_pipeline", kUsage);
  ShapeParams& sh = o->shape;
  cli.add()("recorded", po::value(&o->recorded)->required(), "the pipeline's recorded outputs (record_pipeline.launch)")(
      "gt", po::value(&o->gt)->required(), "fiv_synth's ground-truth bag")(
      "name", po::value(&o->name)->default_value(o->name), "scene name in the tables")(
      "csv", po::value(&o->csv), "per-frame scores as CSV")("summary", po::value(&o->summary), "summary file")(
      "markdown", po::value(&o->markdown), "Markdown table file")(
      "spacing", po::value(&sh.sample_spacing)->default_value(sh.sample_spacing), "m between surface samples")(
      "voxel", po::value(&sh.voxel_size)->default_value(sh.voxel_size), "m, the truth's level-set voxel")(
      "completeness", po::value(&sh.completeness_tolerance)->default_value(sh.completeness_tolerance),
      "share of the object's size within which a true point counts as covered")(
      "object-gap", po::value(&sh.object_gap)->default_value(sh.object_gap), "m: true parts nearer are one object")(
      "boundary-tolerance", po::value(&o->boundary_tolerance)->default_value(o->boundary_tolerance), "px")(
      "disparity-threshold", po::value(&o->disparity_threshold)->default_value(o->disparity_threshold), "px (bad-1.0)")(
      "occlusion-tolerance", po::value(&o->occlusion_tolerance)->default_value(o->occlusion_tolerance), "grey levels")(
      "ns", po::value(&o->ns)->default_value(o->ns), "the pipeline's namespace (pipeline.launch ns:=)")(
      "camera", po::value(&o->camera)->default_value(o->camera),
      "the camera's namespace (pipeline.launch camera:=; relative: under ns)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const std::string ns = globalNamespace(o->ns);
  const std::string camera = !o->camera.empty() && o->camera[0] == '/' ? globalNamespace(o->camera)
                                                                       : ns + globalNamespace(o->camera);
  o->outputs.clear();
  for (int k = 0; k < kOutputCount; ++k) o->outputs.push_back((k == kInput ? camera : ns) + "/" + kOutputNames[k]);
  o->outputs.push_back(camera + "/left/camera_info");  // read, not scored
  const std::string s = o->shape.validate();
  if (!s.empty()) return cli.usageError(s);
  if (o->boundary_tolerance < 0 || o->occlusion_tolerance < 0 || !(o->disparity_threshold > 0))
    return cli.usageError("tolerances must be >= 0 and the disparity threshold > 0");
  return -1;
}

// Every message of one frame that the scores need, from both bags.
struct Frame {
  cv::Mat gt_mask[2], gt_shadow[2], gt_depth;  // left, right masks and cast shadows; left depth (m)
  cv::Mat1f gt_disparity;
  Mesh gt_mesh;
  bool has_gt_mesh = false;
  cv::Mat mask[2], composite, input;
  cv::Mat1f disparity;
  Mesh mesh, liquid_surface;
  bool has_mesh = false, has_surface = false, has_volume = false;
  VoxelGrid volume;
  std::string volume_frame, surface_frame;
};

cv::Mat image(const sensor_msgs::Image& msg, const std::string& encoding) {
  return cv_bridge::toCvCopy(msg, encoding)->image;
}

bool readBags(const Options& o, std::map<ros::Time, Frame>* frames, tf2::BufferCore* tf, sensor_msgs::CameraInfo* left_info,
              std::string* gt_frame, std::string* error) {
  try {
    rosbag::Bag gt(o.gt);
    for (const rosbag::MessageInstance& m : rosbag::View(gt)) {
      const std::string& t = m.getTopic();
      if (t == "/gt/left/mask" || t == "/gt/right/mask" || t == "/gt/left/depth" || t == "/gt/left/shadow" ||
          t == "/gt/right/shadow") {
        const auto msg = m.instantiate<sensor_msgs::Image>();
        Frame& f = (*frames)[msg->header.stamp];
        const bool right = t.rfind("/gt/right/", 0) == 0;
        if (t == "/gt/left/depth") f.gt_depth = image(*msg, "32FC1");
        else if (t.size() > 7 && t.compare(t.size() - 7, 7, "/shadow") == 0) f.gt_shadow[right] = image(*msg, "mono8");
        else f.gt_mask[right] = image(*msg, "mono8");
      } else if (t == "/gt/left/disparity") {
        const auto msg = m.instantiate<stereo_msgs::DisparityImage>();
        (*frames)[msg->header.stamp].gt_disparity = image(msg->image, "32FC1");
      } else if (t == "/gt/object_mesh") {
        const auto msg = m.instantiate<fluid_in_video::Mesh>();
        Frame& f = (*frames)[msg->header.stamp];
        std::string err;
        if (!msgToMesh(*msg, &f.gt_mesh, &err)) { *error = "gt mesh: " + err; return false; }
        f.has_gt_mesh = !f.gt_mesh.empty();
        *gt_frame = msg->header.frame_id;
      }
    }
    rosbag::Bag rec(o.recorded);
    const std::vector<std::string>& out = o.outputs;
    for (const rosbag::MessageInstance& m : rosbag::View(rec)) {
      const std::string& t = m.getTopic();
      if (t == "/tf_static") {
        const auto msg = m.instantiate<tf2_msgs::TFMessage>();
        for (const auto& tr : msg->transforms) tf->setTransform(tr, "bag", true);
      } else if (t == out[kOutputCount]) {
        *left_info = *m.instantiate<sensor_msgs::CameraInfo>();
      } else if (t == out[kLeftMask] || t == out[kRightMask]) {
        const auto msg = m.instantiate<sensor_msgs::Image>();
        (*frames)[msg->header.stamp].mask[t == out[kRightMask]] = image(*msg, "mono8");
      } else if (t == out[kComposite] || t == out[kInput]) {
        const auto msg = m.instantiate<sensor_msgs::Image>();
        Frame& f = (*frames)[msg->header.stamp];
        (t == out[kComposite] ? f.composite : f.input) = image(*msg, "rgb8");
      } else if (t == out[kDisparity]) {
        const auto msg = m.instantiate<stereo_msgs::DisparityImage>();
        (*frames)[msg->header.stamp].disparity = image(msg->image, "32FC1");
      } else if (t == out[kObjectMesh] || t == out[kSurface]) {
        const auto msg = m.instantiate<fluid_in_video::Mesh>();
        Frame& f = (*frames)[msg->header.stamp];
        const bool obj = t == out[kObjectMesh];
        std::string err;
        if (!msgToMesh(*msg, obj ? &f.mesh : &f.liquid_surface, &err)) { *error = t + ": " + err; return false; }
        (obj ? f.has_mesh : f.has_surface) = true;
        if (!obj) f.surface_frame = msg->header.frame_id;
      } else if (t == out[kVolume]) {
        const auto msg = m.instantiate<fluid_in_video::VoxelGrid>();
        Frame& f = (*frames)[msg->header.stamp];
        std::string err;
        if (!msgToVoxelGrid(*msg, &f.volume, &err)) { *error = t + ": " + err; return false; }
        f.has_volume = true;
        f.volume_frame = msg->header.frame_id;
      }
    }
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}

// source -> target from the recorded /tf_static; false with the reason in *notes.
bool lookup(const tf2::BufferCore& tf, const std::string& target, const std::string& source, Eigen::Isometry3f* out,
            std::vector<std::string>* notes) {
  if (target == source) { *out = Eigen::Isometry3f::Identity(); return true; }
  try {
    *out = tf2::transformToEigen(tf.lookupTransform(target, source, ros::Time(0))).cast<float>();
    return true;
  } catch (const tf2::TransformException& e) {
    notes->push_back(source + " -> " + target + " not in /tf_static (" + e.what() + "): not scored");
    return false;
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double quantile(std::vector<double> v, double q) {
  std::vector<std::pair<double, double>> w;
  for (double x : v) w.emplace_back(x, 1.0);
  return weightedQuantile(w, q);
}
double minOf(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::min_element(v.begin(), v.end()); }
double maxOf(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end()); }
// The signed value of largest magnitude.
double worstSigned(const std::vector<double>& v) {
  double w = std::nan("");
  for (double x : v)
    if (!(std::abs(x) <= std::abs(w))) w = x;
  return w;
}

// Per-frame figures gathered over the sequence.
struct Series {
  std::vector<double> iou[2], bf[2];
  std::size_t shadow_pixels[2] = {0, 0}, shadow_foreground[2] = {0, 0};  // true cast shadow; of it, masked
  DisparityScore disparity;
  std::vector<std::vector<double>> volume_error, p95_m2t, max_m2t, p95_t2m, max_t2m, completeness;  // per object, share of size
  std::vector<double> object_size;
  std::vector<double> total_volume_error;
  std::vector<double> vel_visible, vel_hidden;  // m/s, every vertex of every frame
  std::vector<double> vel_visible_frame, vel_hidden_frame;  // per-frame medians, m/s
  LiquidInside liquid;
  OcclusionScore occlusion;
  int frames = 0, watertight = 0, object_count_changes = 0;
  std::map<std::string, int> missing;
  std::vector<std::string> notes;
};


// The masks of both cameras and the disparity inside the true left mask: four and two CSV columns.
void scoreMasks(const Options& o, const Frame& f, Series* s, std::ostringstream* row) {
  for (int c = 0; c < 2; ++c) {
    if (f.mask[c].empty() || f.gt_mask[c].empty() || f.mask[c].size() != f.gt_mask[c].size()) {
      ++s->missing[o.outputs[c]];
      *row << ",,";
      continue;
    }
    const segmentation::MaskScore m = segmentation::scoreMask(f.mask[c], f.gt_mask[c], o.boundary_tolerance);
    s->iou[c].push_back(m.iou);
    s->bf[c].push_back(m.boundary_f);
    if (!f.gt_shadow[c].empty() && f.gt_shadow[c].size() == f.mask[c].size()) {
      s->shadow_pixels[c] += cv::countNonZero(f.gt_shadow[c]);
      s->shadow_foreground[c] += cv::countNonZero(f.gt_shadow[c] & f.mask[c]);
    }
    *row << "," << m.iou << "," << m.boundary_f;
  }
  if (f.disparity.empty() || f.gt_disparity.empty() || f.disparity.size() != f.gt_disparity.size()) {
    ++s->missing[o.outputs[kDisparity]];
    *row << ",,";
  } else {
    const DisparityScore d = scoreForegroundDisparity(f.disparity, f.gt_disparity, f.gt_mask[0], o.disparity_threshold);
    s->disparity += d;
    *row << "," << d.coverage() << "," << d.badFraction();
  }
}

// Shape per object and velocity of the object mesh: the CSV columns from watertight to
// vel_hidden_median. False with the reason in *error when the shape cannot be scored.
bool scoreObject(const Options& o, const Frame& f, Series* s, std::ostringstream* row, std::string* error) {
  std::string objects_csv;
  if (!f.has_mesh) {
    ++s->missing[o.outputs[kObjectMesh]];
    *row << ",,";
  } else {
    const ShapeScore sh = scoreShape(f.mesh, f.gt_mesh, o.shape);
    if (!sh.error.empty()) {
      *error = sh.error;
      return false;
    }
    s->watertight += sh.result_watertight;
    const double verr = sh.truth_volume > 0 ? sh.mesh_volume / sh.truth_volume - 1 : std::nan("");
    s->total_volume_error.push_back(verr);
    *row << "," << sh.result_watertight << "," << verr;
    if (s->volume_error.empty()) {
      const std::size_t n = sh.objects.size();
      for (auto* v : {&s->volume_error, &s->p95_m2t, &s->max_m2t, &s->p95_t2m, &s->max_t2m, &s->completeness}) v->resize(n);
      s->object_size.assign(n, 0.0);
    }
    if (sh.objects.size() != s->volume_error.size()) {
      ++s->object_count_changes;  // true objects touched or parted: this frame's objects are not comparable
    } else {
      for (std::size_t k = 0; k < sh.objects.size(); ++k) {
        const ObjectShape& ob = sh.objects[k];
        s->object_size[k] = std::max(s->object_size[k], ob.size);
        s->volume_error[k].push_back(ob.volumeError());
        s->p95_m2t[k].push_back(ob.p95_mesh_to_truth / ob.size);
        s->max_m2t[k].push_back(ob.max_mesh_to_truth / ob.size);
        s->p95_t2m[k].push_back(ob.p95_truth_to_mesh / ob.size);
        s->max_t2m[k].push_back(ob.max_truth_to_mesh / ob.size);
        s->completeness[k].push_back(ob.completeness);
        std::ostringstream oc;
        oc.precision(6);
        oc << k << "," << ob.size << "," << ob.volumeError() << "," << ob.p95_mesh_to_truth << ","
           << ob.max_mesh_to_truth << "," << ob.p95_truth_to_mesh << "," << ob.max_truth_to_mesh << ","
           << ob.completeness;
        objects_csv += (objects_csv.empty() ? "" : "|") + oc.str();
      }
    }
  }
  *row << "," << objects_csv;
  if (f.has_mesh) {
    const VelocityErrors ve = velocityErrors(f.mesh, ClosestSurfacePoint(f.gt_mesh));
    s->vel_visible.insert(s->vel_visible.end(), ve.visible.begin(), ve.visible.end());
    s->vel_hidden.insert(s->vel_hidden.end(), ve.hidden.begin(), ve.hidden.end());
    if (!ve.visible.empty()) s->vel_visible_frame.push_back(median(ve.visible));
    if (!ve.hidden.empty()) s->vel_hidden_frame.push_back(median(ve.hidden));
    *row << "," << median(ve.visible) << "," << median(ve.hidden);
  } else {
    *row << ",,";
  }
  return true;
}

// The liquid against the true object: inside it, and drawn over it where it is in front (four
// CSV columns).
void scoreLiquid(const Options& o, const tf2::BufferCore& tf, const Pinhole& cam, const std::string& gt_frame,
                 const Frame& f, Series* s, std::ostringstream* row) {
  const SolidUnion solid(f.gt_mesh, o.shape.voxel_size);
  Eigen::Isometry3f to_gt;
  if (!f.has_volume) {
    ++s->missing[o.outputs[kVolume]];
    *row << ",,";
  } else if (!lookup(tf, gt_frame, f.volume_frame, &to_gt, &s->notes)) {
    *row << ",,";
  } else {
    const LiquidInside li = liquidInsideSolid(f.volume, to_gt, solid);
    s->liquid += li;
    *row << "," << li.liquid_cells << "," << li.inside_cells;
  }
  if (!f.has_surface) ++s->missing[o.outputs[kSurface]];
  if (f.composite.empty()) ++s->missing[o.outputs[kComposite]];
  if (f.input.empty()) ++s->missing[o.outputs[kInput]];
  Eigen::Isometry3f surface_to_cam;
  if (f.has_surface && !f.composite.empty() && !f.input.empty() && !f.gt_depth.empty() &&
      cam.size == f.composite.size() && lookup(tf, gt_frame, f.surface_frame, &surface_to_cam, &s->notes)) {
    Mesh liquid = f.liquid_surface;
    transformMesh(surface_to_cam.linear(), surface_to_cam.translation(), &liquid);
    const OcclusionScore oc = occludedPixelsChanged(f.composite, f.input, f.gt_depth, f.gt_mask[0],
                                                    rasterizeDepth(liquid, cam), o.occlusion_tolerance);
    s->occlusion += oc;
    *row << "," << oc.occluded << "," << oc.changed;
  } else {
    *row << ",,";
  }
}

const char* const kCameras[2] = {"left", "right"};

// The summary: one "key value" per line (percentages, metres).
std::string summaryText(const Options& o, const Series& s, double peak) {
  std::ostringstream sum;
  sum.precision(5);
  sum << "scene " << o.name << "\nframes " << s.frames << "\npeak_speed_mps " << peak << "\n";
  for (int k = 0; k < kOutputCount; ++k) {
    const auto it = s.missing.find(o.outputs[k]);
    sum << "missing " << o.outputs[k] << " " << (it == s.missing.end() ? 0 : it->second) << "\n";
  }
  for (int c = 0; c < 2; ++c) {
    sum << kCameras[c] << "_iou_min " << minOf(s.iou[c]) << "\n" << kCameras[c] << "_iou_median " << median(s.iou[c]) << "\n";
    sum << kCameras[c] << "_bf_min " << minOf(s.bf[c]) << "\n" << kCameras[c] << "_bf_median " << median(s.bf[c]) << "\n";
    sum << kCameras[c] << "_shadow_pixels " << s.shadow_pixels[c] << "\n" << kCameras[c] << "_shadow_as_foreground_percent "
        << (s.shadow_pixels[c] ? 100.0 * s.shadow_foreground[c] / s.shadow_pixels[c] : 0.0) << "\n";
  }
  sum << "disparity_bad_percent " << 100 * s.disparity.badFraction() << "\ndisparity_coverage_percent "
      << 100 * s.disparity.coverage() << "\n";
  sum << "watertight_frames " << s.watertight << "\nvolume_error_median_percent " << 100 * median(s.total_volume_error)
      << "\nvolume_error_worst_percent " << 100 * worstSigned(s.total_volume_error) << "\n";
  sum << "objects " << s.volume_error.size() << "\nobject_count_changes " << s.object_count_changes << "\n";
  for (std::size_t k = 0; k < s.volume_error.size(); ++k) {
    const std::string p = "object" + std::to_string(k) + "_";
    sum << p << "size_m " << s.object_size[k] << "\n"
        << p << "volume_error_median_percent " << 100 * median(s.volume_error[k]) << "\n"
        << p << "volume_error_worst_percent " << 100 * worstSigned(s.volume_error[k]) << "\n"
        << p << "p95_mesh_to_truth_median_percent " << 100 * median(s.p95_m2t[k]) << "\n"
        << p << "p95_mesh_to_truth_worst_percent " << 100 * maxOf(s.p95_m2t[k]) << "\n"
        << p << "hausdorff_mesh_to_truth_worst_percent " << 100 * maxOf(s.max_m2t[k]) << "\n"
        << p << "p95_truth_to_mesh_median_percent " << 100 * median(s.p95_t2m[k]) << "\n"
        << p << "hausdorff_truth_to_mesh_worst_percent " << 100 * maxOf(s.max_t2m[k]) << "\n"
        << p << "completeness_median_percent " << 100 * median(s.completeness[k]) << "\n"
        << p << "completeness_min_percent " << 100 * minOf(s.completeness[k]) << "\n";
  }
  const double pk = peak > 0 ? 100 / peak : std::nan("");
  sum << "velocity_visible_median_percent " << pk * median(s.vel_visible) << "\n"
      << "velocity_visible_p90_percent " << pk * quantile(s.vel_visible, 0.9) << "\n"
      << "velocity_visible_worst_frame_median_percent " << pk * maxOf(s.vel_visible_frame) << "\n"
      << "velocity_hidden_median_percent " << pk * median(s.vel_hidden) << "\n"
      << "velocity_hidden_p90_percent " << pk * quantile(s.vel_hidden, 0.9) << "\n"
      << "velocity_hidden_worst_frame_median_percent " << pk * maxOf(s.vel_hidden_frame) << "\n"
      << "velocity_visible_vertices " << s.vel_visible.size() << "\nvelocity_hidden_vertices " << s.vel_hidden.size()
      << "\n";
  sum << "liquid_cells " << s.liquid.liquid_cells << "\nliquid_inside_percent " << 100 * s.liquid.fraction() << "\n";
  sum << "occluded_pixels " << s.occlusion.occluded << "\noccluded_changed_percent "
      << 100 * s.occlusion.changedFraction() << "\n";
  for (const std::string& n : s.notes) sum << "note " << n << "\n";
  return sum.str();
}

// The Markdown report.
void writeMarkdown(const Options& o, const Series& s, double peak) {
  const double pk = peak > 0 ? 100 / peak : std::nan("");
  std::ofstream md(o.markdown);
  char buf[512];
  md << "#### " << o.name << " (" << s.frames << " foreground frames, peak speed " << peak << " m/s)\n\n";
  md << "| camera | mask IoU min | median | boundary F min | median | true cast shadow masked |\n"
        "|---|---|---|---|---|---|\n";
  for (int c = 0; c < 2; ++c) {
    std::snprintf(buf, sizeof buf, "| %s | %.3f | %.3f | %.3f | %.3f | %s |\n", kCameras[c], minOf(s.iou[c]),
                  median(s.iou[c]), minOf(s.bf[c]), median(s.bf[c]),
                  s.shadow_pixels[c] ? (std::to_string(int(std::lround(100.0 * s.shadow_foreground[c] / s.shadow_pixels[c]))) +
                                        " % of " + std::to_string(s.shadow_pixels[c]) + " px").c_str() : "no shadow");
    md << buf;
  }
  std::snprintf(buf, sizeof buf,
                "\nDisparity inside the true left mask: bad-%.1f %.2f %% of the covered pixels, coverage %.1f %%.\n\n",
                o.disparity_threshold, 100 * s.disparity.badFraction(), 100 * s.disparity.coverage());
  md << buf;
  md << "| object (size) | volume error median / worst | p95 mesh→truth median / worst | Hausdorff mesh→truth worst "
        "| p95 / Hausdorff truth→mesh | completeness median / min |\n|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < s.volume_error.size(); ++k) {
    std::snprintf(buf, sizeof buf, "| %zu (%.2f m) | %+.1f / %+.1f %% | %.1f / %.1f %% | %.1f %% (%.3f m) | %.1f / %.1f %% | %.1f / %.1f %% |\n", k,
                  s.object_size[k], 100 * median(s.volume_error[k]), 100 * worstSigned(s.volume_error[k]),
                  100 * median(s.p95_m2t[k]), 100 * maxOf(s.p95_m2t[k]), 100 * maxOf(s.max_m2t[k]),
                  maxOf(s.max_m2t[k]) * s.object_size[k], 100 * median(s.p95_t2m[k]), 100 * maxOf(s.max_t2m[k]),
                  100 * median(s.completeness[k]), 100 * minOf(s.completeness[k]));
    md << buf;
  }
  std::snprintf(buf, sizeof buf,
                "\nDistances in %% of the object's size; completeness within %.0f %% of it. Closed meshes: %d of %d "
                "frames. Volume error of the whole scene: median %+.1f %%, worst %+.1f %%.\n\n",
                100 * o.shape.completeness_tolerance, s.watertight, s.frames, 100 * median(s.total_volume_error),
                100 * worstSigned(s.total_volume_error));
  md << buf;
  std::snprintf(buf, sizeof buf,
                "| velocity error (%% of peak) | median | p90 | worst frame's median |\n|---|---|---|---|\n"
                "| visible vertices (%zu) | %.1f | %.1f | %.1f |\n| hidden vertices (%zu) | %.1f | %.1f | %.1f |\n\n",
                s.vel_visible.size(), pk * median(s.vel_visible), pk * quantile(s.vel_visible, 0.9),
                pk * maxOf(s.vel_visible_frame), s.vel_hidden.size(), pk * median(s.vel_hidden),
                pk * quantile(s.vel_hidden, 0.9), pk * maxOf(s.vel_hidden_frame));
  md << buf;
  std::snprintf(buf, sizeof buf,
                "Liquid inside the true object: %.2f %% of %zu liquid cells. Composite changed where the true object "
                "is in front of the liquid: %.2f %% of %zu pixels.\n",
                100 * s.liquid.fraction(), s.liquid.liquid_cells, 100 * s.occlusion.changedFraction(),
                s.occlusion.occluded);
  md << buf;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const int rc = parse(argc, argv, &o); rc >= 0) return rc;
  std::string error;
  std::map<ros::Time, Frame> frames;
  tf2::BufferCore tf;
  sensor_msgs::CameraInfo left_info;
  std::string gt_frame = "stereo_left_optical";
  if (!readBags(o, &frames, &tf, &left_info, &gt_frame, &error)) {
    std::fprintf(stderr, "fiv_score_pipeline: %s\n", error.c_str());
    return 1;
  }
  Pinhole cam;
  cam.fx = left_info.P[0];
  cam.cx = left_info.P[2];
  cam.fy = left_info.P[5];
  cam.cy = left_info.P[6];
  cam.size = cv::Size(static_cast<int>(left_info.width), static_cast<int>(left_info.height));

  // The scene's peak speed: the fastest true vertex over the foreground frames.
  double peak = 0;
  for (const auto& kv : frames)
    for (const Eigen::Vector3f& v : kv.second.gt_mesh.velocities) peak = std::max(peak, double(v.norm()));

  Series s;
  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    csv << "stamp,left_iou,left_bf,right_iou,right_bf,disparity_coverage,disparity_bad,watertight,volume_error,"
           "object,size_m,object_volume_error,p95_mesh_to_truth,max_mesh_to_truth,p95_truth_to_mesh,max_truth_to_mesh,"
           "completeness,vel_visible_median,vel_hidden_median,liquid_cells,liquid_inside,occluded,occluded_changed\n";
  }
  const bool progress = isatty(STDERR_FILENO);  // a frame counter on a terminal, not in logs
  for (auto& kv : frames) {
    const Frame& f = kv.second;
    if (!f.has_gt_mesh) continue;  // background frame
    ++s.frames;
    std::ostringstream row;
    row.precision(6);
    row << kv.first.toSec();
    scoreMasks(o, f, &s, &row);
    if (!scoreObject(o, f, &s, &row, &error)) {
      std::fprintf(stderr, "fiv_score_pipeline: frame %.3f: %s\n", kv.first.toSec(), error.c_str());
      return 1;
    }
    scoreLiquid(o, tf, cam, gt_frame, f, &s, &row);
    if (csv.is_open()) csv << row.str() << "\n";
    if (progress) std::fprintf(stderr, "\rfiv_score_pipeline: %d frames", s.frames);
  }
  if (progress) std::fprintf(stderr, "\n");
  if (s.frames == 0) {
    std::fprintf(stderr, "fiv_score_pipeline: no foreground frame (/gt/object_mesh) in %s\n", o.gt.c_str());
    return 1;
  }
  std::sort(s.notes.begin(), s.notes.end());
  s.notes.erase(std::unique(s.notes.begin(), s.notes.end()), s.notes.end());
  const std::string sum = summaryText(o, s, peak);
  std::printf("%s", sum.c_str());
  if (!o.summary.empty()) std::ofstream(o.summary) << sum;
  if (!o.markdown.empty()) writeMarkdown(o, s, peak);
  int missing = 0;
  for (const auto& m : s.missing) missing += m.second;
  return missing == 0 ? 0 : 1;
}
