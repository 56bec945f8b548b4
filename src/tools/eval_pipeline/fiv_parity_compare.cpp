// fiv_parity_compare: the two front ends of one pipeline against each other (issue 16 step 4,
// docs/pipeline.md "Parity"): what pipeline.launch published (a bag of launch/record_pipeline.launch)
// against what fiv_batch wrote with --meshes and --png on the same bag, frame by frame:
//
//   fiv_parity_compare --recorded outputs.bag --meshes DIR --png DIR [--csv frames.csv]
//
// Frame k of fiv_batch (composite_k.png, object_k.ply) is the k-th composite of the recording in
// stamp order (both front ends write one composite per stereo pair). Per frame: the composites'
// largest channel difference, the share of pixels that differ and the PSNR; the object meshes'
// vertex and triangle counts, the largest distance of a vertex of one to the surface of the other
// (both ways) and the volume difference. The summary (key value lines) gives the worst of each.
// Exit 0 when both sides have the same frames, 1 when a file or bag cannot be read or the frame
// counts differ, 2 on bad options. The bounds are the caller's (test/pipeline/pipeline_parity.test).
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/eval_pipeline/closest_surface_point.h"
#include "fiv_ros/conversions.h"
#include "tools/common/cli.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <string>

#include <sys/stat.h>

using namespace fiv;

namespace {

struct RosFrame {
  cv::Mat composite;  // rgb8
  Mesh mesh;
  bool has_mesh = false;
};

bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

std::string indexed(const std::string& dir, const char* prefix, std::size_t k, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof(name), "/%s%06zu.%s", prefix, k, ext);
  return dir + name;
}

// Largest distance (m) of a vertex of `a` to the surface of `b` (+inf when b has no surface).
double vertexToSurface(const Mesh& a, const eval_pipeline::ClosestSurfacePoint& b) {
  double worst = 0;
  for (const Eigen::Vector3f& p : a.positions) worst = std::max(worst, b.distance(p));
  return worst;
}

struct ImageDiff {
  int max_abs = 0;          // grey levels, largest over pixels and channels
  double differ_share = 0;  // pixels with any channel different
  double psnr_db = std::numeric_limits<double>::infinity();
};

ImageDiff compareImages(const cv::Mat& a, const cv::Mat& b) {
  ImageDiff d;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  double mx = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &mx);
  d.max_abs = static_cast<int>(mx);
  cv::Mat any;
  cv::transform(diff, any, cv::Matx13f(1, 1, 1));
  d.differ_share = double(cv::countNonZero(any)) / double(a.total());
  const double mse = cv::norm(a, b, cv::NORM_L2SQR) / double(a.total() * a.channels());
  if (mse > 0) d.psnr_db = 10.0 * std::log10(255.0 * 255.0 / mse);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string recorded, mesh_dir, png_dir, csv_path;
  fiv::cli::Parser cli("fiv_parity_compare",
                       "usage: fiv_parity_compare --recorded outputs.bag --meshes DIR --png DIR [--csv FILE]\n"
                       "  pipeline.launch's recorded outputs against fiv_batch --meshes DIR --png DIR on the same bag.\n");
  cli.add()("recorded", po::value(&recorded)->required(), "record_pipeline.launch's bag")(
      "meshes", po::value(&mesh_dir)->required(), "fiv_batch --meshes folder (object_NNNNNN.ply)")(
      "png", po::value(&png_dir)->required(), "fiv_batch --png folder (composite_NNNNNN.png)")(
      "csv", po::value(&csv_path), "per-frame figures as CSV");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;

  std::map<ros::Time, RosFrame> ros_frames;
  try {
    rosbag::Bag rec(recorded);
    for (const rosbag::MessageInstance& m : rosbag::View(rec)) {
      if (m.getTopic() == "/fiv/composite/image") {
        const auto msg = m.instantiate<sensor_msgs::Image>();
        ros_frames[msg->header.stamp].composite = cv_bridge::toCvCopy(*msg, "rgb8")->image;
      } else if (m.getTopic() == "/fiv/object_mesh") {
        const auto msg = m.instantiate<fluid_in_video::Mesh>();
        RosFrame& f = ros_frames[msg->header.stamp];
        std::string err;
        if (!msgToMesh(*msg, &f.mesh, &err))
          return std::fprintf(stderr, "fiv_parity_compare: /fiv/object_mesh: %s\n", err.c_str()), 1;
        f.has_mesh = !f.mesh.empty();  // an empty mesh: a frame the stage could not complete
      }
    }
  } catch (const std::exception& e) {
    return std::fprintf(stderr, "fiv_parity_compare: %s: %s\n", recorded.c_str(), e.what()), 1;
  }

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "frame,stamp,composite_max_abs,composite_differ_percent,composite_psnr_db,ros_vertices,batch_vertices,"
           "ros_triangles,batch_triangles,ros_to_batch_m,batch_to_ros_m,volume_diff_percent\n";
  }
  std::size_t k = 0, composites = 0, identical_composites = 0, meshes = 0, identical_meshes = 0, mesh_missing = 0;
  int worst_abs = 0;
  long first_differing = -1;
  double worst_share = 0, worst_psnr = std::numeric_limits<double>::infinity(), worst_dist = 0, worst_volume = 0;
  std::size_t extra_ros = 0;
  for (const auto& kv : ros_frames) {
    const RosFrame& f = kv.second;
    if (f.composite.empty()) {  // a mesh without its composite: the recording lost a frame
      ++extra_ros;
      continue;
    }
    const std::string png = indexed(png_dir, "composite_", k, "png");
    cv::Mat batch_bgr = cv::imread(png, cv::IMREAD_COLOR), batch;
    if (batch_bgr.empty()) {
      std::fprintf(stderr, "fiv_parity_compare: recorded frame %zu (stamp %.6f) has no %s\n", k, kv.first.toSec(),
                   png.c_str());
      return 1;
    }
    cv::cvtColor(batch_bgr, batch, cv::COLOR_BGR2RGB);
    if (batch.size() != f.composite.size()) {
      std::fprintf(stderr, "fiv_parity_compare: frame %zu: sizes differ\n", k);
      return 1;
    }
    const ImageDiff d = compareImages(f.composite, batch);
    ++composites;
    if (d.max_abs == 0) ++identical_composites;
    else if (first_differing < 0) first_differing = static_cast<long>(k);
    worst_abs = std::max(worst_abs, d.max_abs);
    worst_share = std::max(worst_share, d.differ_share);
    worst_psnr = std::min(worst_psnr, d.psnr_db);

    Mesh bm;
    const std::string ply = indexed(mesh_dir, "object_", k, "ply");
    std::string err;
    const bool batch_mesh = exists(ply) && readPly(ply, &bm, &err) && !bm.empty();
    if (exists(ply) && !err.empty()) return std::fprintf(stderr, "fiv_parity_compare: %s: %s\n", ply.c_str(), err.c_str()), 1;
    double r2b = std::nan(""), b2r = std::nan(""), dv = std::nan("");
    if (batch_mesh != f.has_mesh) {
      ++mesh_missing;
      std::fprintf(stderr, "fiv_parity_compare: frame %zu: object mesh only from %s\n", k,
                   f.has_mesh ? "pipeline.launch" : "fiv_batch");
    } else if (batch_mesh) {
      ++meshes;
      if (bm.positions == f.mesh.positions && bm.triangles == f.mesh.triangles) ++identical_meshes;
      r2b = vertexToSurface(f.mesh, eval_pipeline::ClosestSurfacePoint(bm));
      b2r = vertexToSurface(bm, eval_pipeline::ClosestSurfacePoint(f.mesh));
      const double vb = signedVolume(bm), vr = signedVolume(f.mesh);
      dv = 100.0 * (vr - vb) / std::max(std::abs(vb), 1e-12);
      worst_dist = std::max({worst_dist, r2b, b2r});
      if (std::abs(dv) > std::abs(worst_volume)) worst_volume = dv;
    }
    if (csv.is_open())
      csv << k << ',' << cv::format("%.6f", kv.first.toSec()) << ',' << d.max_abs << ','
          << 100.0 * d.differ_share << ',' << d.psnr_db << ',' << (f.has_mesh ? f.mesh.numVertices() : 0) << ','
          << (batch_mesh ? bm.numVertices() : 0) << ',' << (f.has_mesh ? f.mesh.numTriangles() : 0) << ','
          << (batch_mesh ? bm.numTriangles() : 0) << ',' << r2b << ',' << b2r << ',' << dv << '\n';
    ++k;
  }
  const bool extra_batch = exists(indexed(png_dir, "composite_", k, "png"));
  std::printf("frames %zu\n", composites);
  std::printf("composites_identical %zu\n", identical_composites);
  std::printf("composite_first_differing %ld\n", first_differing);
  std::printf("composite_max_abs_diff %d\n", worst_abs);
  std::printf("composite_differ_percent_max %.4f\n", 100.0 * worst_share);
  std::printf("composite_psnr_min_db %.2f\n", std::isinf(worst_psnr) ? 999.0 : worst_psnr);
  std::printf("meshes_compared %zu\n", meshes);
  std::printf("meshes_identical %zu\n", identical_meshes);
  std::printf("mesh_only_one_side %zu\n", mesh_missing);
  std::printf("mesh_distance_max_m %.6g\n", worst_dist);
  std::printf("mesh_volume_diff_worst_percent %.4f\n", worst_volume);
  if (extra_ros || extra_batch) {
    std::fprintf(stderr, "fiv_parity_compare: frame counts differ (%zu recorded meshes without a composite%s)\n",
                 extra_ros, extra_batch ? ", fiv_batch has more composites" : "");
    return 1;
  }
  return composites > 0 ? 0 : 1;
}
