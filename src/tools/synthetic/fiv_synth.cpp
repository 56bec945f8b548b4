// fiv_synth: renders a synthetic binocular scene (fiv::synthetic::SceneRenderer) into an input
// contract bag (/stereo/*, /tf_static) and a ground-truth bag (/gt/*), optionally verifying the
// ground truth (--self-check) and writing PNG previews.
//
//   fiv_synth --scene walker --seed 1 --out bags/walker.bag --gt bags/walker_gt.bag
//   (scenes: walker, two_objects, lamp_walker, hall_objects, creature_box)
//             [--width 320 --height 240 --fx 300 --frames 30 --background-frames 5 --fps 15 --speed 1
//              --noise 1.5 --compression bz2|lz4|none --start-time 1000 --png-dir DIR --self-check]
#include "fluid_in_video/synthetic/scene.h"
#include "fluid_in_video/synthetic/self_check.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "tools/common/cli.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <stereo_msgs/DisparityImage.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <iostream>
#include <string>

namespace {

const char* kUsage =
    "usage: fiv_synth --scene walker|two_objects|lamp_walker|hall_objects|creature_box [--seed N]\n"
    "                 [--out input.bag] [--gt gt.bag]\n"
    "                 [--width 320] [--height 240] [--fx 300] [--frames 30] [--background-frames 5] [--fps 15]\n"
    "                 [--speed 1] [--noise 1.5] [--compression bz2|lz4|none] [--start-time 1000]\n"
    "                 [--png-dir DIR] [--self-check] [--flicker F] [--shadows 0|1] [--ambient A]\n"
    "                 (the last three: default = the scene's own)\n"
    "Writes the input contract bag (/stereo/{left,right}/{image_raw,camera_info}, /tf_static)\n"
    "and the ground-truth bag (/gt/...); --self-check verifies the ground truth and exits 1\n"
    "when a check fails.\n";

struct Options {
  fiv::synthetic::SceneParams scene;
  std::string out, gt, png_dir, compression = "bz2";
  double start_time = 1000.0;
  bool self_check = false;
};

// The command line into *o (fiv::cli::Parser): -1 to go on, else the exit status.
int parse(int argc, char** argv, Options* o) {
  namespace po = fiv::cli::po;
  fiv::cli::Parser cli("fiv_synth", kUsage);
  fiv::synthetic::SceneParams& sc = o->scene;
  cli.add()("scene", po::value(&sc.scene)->default_value(sc.scene),
            "walker | two_objects | lamp_walker | hall_objects | creature_box")(
      "seed", po::value(&sc.seed)->default_value(sc.seed), "random seed")(
      "out", po::value(&o->out), "input contract bag to write")("gt", po::value(&o->gt), "ground-truth bag to write")(
      "width", po::value(&sc.width)->default_value(sc.width), "pixels")(
      "height", po::value(&sc.height)->default_value(sc.height), "pixels")(
      "fx", po::value(&sc.fx)->default_value(sc.fx), "focal length, pixels (600 at 640x480 keeps the 320x240 view)")(
      "frames", po::value(&sc.frames)->default_value(sc.frames), "pairs with the object(s)")(
      "background-frames", po::value(&sc.background_frames)->default_value(sc.background_frames),
      "pairs of the empty scene first")("fps", po::value(&sc.fps)->default_value(sc.fps), "frames per second")(
      "speed", po::value(&sc.speed)->default_value(sc.speed), "motion factor")(
      "noise", po::value(&sc.noise_sigma)->default_value(sc.noise_sigma), "grey levels of sensor noise")(
      "flicker", po::value(&sc.exposure_flicker)->default_value(sc.exposure_flicker),
      "exposure flicker per camera and frame (< 0: the scene's own)")(
      "shadows", po::value(&sc.shadows)->default_value(sc.shadows), "0 | 1 (< 0: the scene's own)")(
      "ambient", po::value(&sc.ambient)->default_value(sc.ambient), "share of unshaded light (< 0: the scene's own)")(
      "compression", po::value(&o->compression)->default_value(o->compression), "bz2 | lz4 | none")(
      "start-time", po::value(&o->start_time)->default_value(o->start_time), "s, first stamp")(
      "png-dir", po::value(&o->png_dir), "also left/right/mask PNGs here")(
      "self-check", po::bool_switch(&o->self_check), "verify the ground truth; exit 1 when a check fails");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (o->compression != "bz2" && o->compression != "lz4" && o->compression != "none")
    return cli.usageError("--compression must be bz2, lz4 or none");
  if (!(o->start_time > 0.0)) return cli.usageError("--start-time must be > 0 (ROS time zero means 'unset')");
  const std::string problem = o->scene.validate();
  if (!problem.empty()) return cli.usageError(problem);
  if (o->out.empty() && o->gt.empty() && !o->self_check && o->png_dir.empty())
    return cli.usageError("nothing to do (give --out, --gt, --png-dir or --self-check)");
  return -1;
}

sensor_msgs::ImagePtr toImage(const std_msgs::Header& header, const std::string& encoding, const cv::Mat& m) {
  return cv_bridge::CvImage(header, encoding, m).toImageMsg();
}

void openBag(rosbag::Bag* bag, const std::string& path, const std::string& compression) {
  bag->open(path, rosbag::bagmode::Write);
  if (compression == "bz2") bag->setCompression(rosbag::compression::BZ2);
  else if (compression == "lz4") bag->setCompression(rosbag::compression::LZ4);
  else bag->setCompression(rosbag::compression::Uncompressed);
}

// Connection header of a latched topic (rosbag play then latches it); a custom header must
// carry the type, md5sum and definition itself.
template <typename M>
boost::shared_ptr<ros::M_string> latched() {
  auto h = boost::make_shared<ros::M_string>();
  (*h)["latching"] = "1";
  (*h)["callerid"] = "/fiv_synth";
  (*h)["type"] = ros::message_traits::datatype<M>();
  (*h)["md5sum"] = ros::message_traits::md5sum<M>();
  (*h)["message_definition"] = ros::message_traits::definition<M>();
  return h;
}

geometry_msgs::TransformStamped transform(const ros::Time& stamp, const std::string& parent, const std::string& child,
                                          const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = parent;
  tf.child_frame_id = child;
  tf.transform.translation.x = t.x();
  tf.transform.translation.y = t.y();
  tf.transform.translation.z = t.z();
  const Eigen::Quaterniond q(R);
  tf.transform.rotation.x = q.x();
  tf.transform.rotation.y = q.y();
  tf.transform.rotation.z = q.z();
  tf.transform.rotation.w = q.w();
  return tf;
}

void writePreviews(const fiv::synthetic::Frame& f, const std::string& dir) {
  char name[64];
  cv::Mat bgr;
  std::snprintf(name, sizeof(name), "/left_%03d.png", f.index);
  cv::cvtColor(f.left_rgb, bgr, cv::COLOR_RGB2BGR);
  cv::imwrite(dir + name, bgr);
  std::snprintf(name, sizeof(name), "/right_%03d.png", f.index);
  cv::cvtColor(f.right_rgb, bgr, cv::COLOR_RGB2BGR);
  cv::imwrite(dir + name, bgr);
  std::snprintf(name, sizeof(name), "/mask_%03d.png", f.index);
  cv::imwrite(dir + name, f.left_mask);
  std::snprintf(name, sizeof(name), "/shadow_%03d.png", f.index);
  cv::imwrite(dir + name, f.left_shadow);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (const int rc = parse(argc, argv, &opt); rc >= 0) return rc;
  const fiv::synthetic::SceneRenderer renderer(opt.scene);
  const fiv::StereoCamera cam = renderer.camera();
  const std::string left_frame = "stereo_left_optical", right_frame = "stereo_right_optical";

  rosbag::Bag in_bag, gt_bag;
  try {
    if (!opt.out.empty()) openBag(&in_bag, opt.out, opt.compression);
    if (!opt.gt.empty()) openBag(&gt_bag, opt.gt, opt.compression);
  } catch (const rosbag::BagException& e) {
    std::cerr << "fiv_synth: cannot open a bag for writing: " << e.what() << "\n";
    return 1;
  }

  sensor_msgs::CameraInfo left_info, right_info;
  fiv::stereoCameraToCameraInfo(cam, &left_info, &right_info);
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d t_cw;
  renderer.cameraToWorld(&R_cw, &t_cw);

  const int n = renderer.numFrames();
  double render_seconds = 0;
  const std::clock_t cpu0 = std::clock();
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const fiv::synthetic::Frame f = renderer.render(i);
    render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const ros::Time stamp(opt.start_time + f.time);
    std_msgs::Header lh, rh;
    lh.stamp = rh.stamp = stamp;
    lh.seq = rh.seq = static_cast<std::uint32_t>(i);
    lh.frame_id = left_frame;
    rh.frame_id = right_frame;
    if (!opt.out.empty()) {
      if (i == 0) {
        tf2_msgs::TFMessage tfs;
        tfs.transforms.push_back(transform(stamp, "fiv_world", left_frame, R_cw, t_cw));
        tfs.transforms.push_back(transform(stamp, left_frame, right_frame, Eigen::Matrix3d::Identity(),
                                           Eigen::Vector3d(cam.baseline, 0, 0)));
        in_bag.write("/tf_static", stamp, tfs, latched<tf2_msgs::TFMessage>());
      }
      in_bag.write("/stereo/left/image_raw", stamp, toImage(lh, "rgb8", f.left_rgb));
      in_bag.write("/stereo/right/image_raw", stamp, toImage(rh, "rgb8", f.right_rgb));
      // Both camera_info share the left optical frame (the ROS 1 stereo convention: the right
      // P carries the baseline; image_geometry::StereoCameraModel asserts equal frame ids).
      left_info.header = lh;
      right_info.header = rh;
      right_info.header.frame_id = left_frame;
      in_bag.write("/stereo/left/camera_info", stamp, left_info);
      in_bag.write("/stereo/right/camera_info", stamp, right_info);
    }
    if (!opt.gt.empty()) {
      if (i == 0) {
        fluid_in_video::Mesh bg;
        fiv::meshToMsg(f.background_mesh, &bg);
        bg.header = lh;
        gt_bag.write("/gt/background_mesh", stamp, bg, latched<fluid_in_video::Mesh>());
      }
      gt_bag.write("/gt/left/mask", stamp, toImage(lh, "mono8", f.left_mask));
      gt_bag.write("/gt/right/mask", stamp, toImage(rh, "mono8", f.right_mask));
      gt_bag.write("/gt/left/shadow", stamp, toImage(lh, "mono8", f.left_shadow));
      gt_bag.write("/gt/right/shadow", stamp, toImage(rh, "mono8", f.right_shadow));
      gt_bag.write("/gt/left/depth", stamp, toImage(lh, "32FC1", f.left_depth));
      gt_bag.write("/gt/right/depth", stamp, toImage(rh, "32FC1", f.right_depth));
      stereo_msgs::DisparityImage disp;
      disp.header = lh;
      disp.image = *toImage(lh, "32FC1", f.left_disparity);
      disp.f = static_cast<float>(cam.fx);
      disp.T = static_cast<float>(cam.baseline);
      double lo = 0, hi = 0;
      cv::minMaxLoc(f.left_disparity, &lo, &hi);
      disp.min_disparity = static_cast<float>(std::floor(lo));
      disp.max_disparity = static_cast<float>(std::ceil(hi));
      disp.delta_d = 1.0f / 16.0f;  // nominal: the values are exact floats, not quantized
      disp.valid_window.x_offset = 0;
      disp.valid_window.y_offset = 0;
      disp.valid_window.width = static_cast<std::uint32_t>(cam.width);
      disp.valid_window.height = static_cast<std::uint32_t>(cam.height);
      gt_bag.write("/gt/left/disparity", stamp, disp);
      gt_bag.write("/gt/left/velocity", stamp, toImage(lh, "32FC3", f.left_velocity));
      gt_bag.write("/gt/right/velocity", stamp, toImage(rh, "32FC3", f.right_velocity));
      gt_bag.write("/gt/left/flow", stamp, toImage(lh, "32FC2", f.left_flow));
      gt_bag.write("/gt/right/flow", stamp, toImage(rh, "32FC2", f.right_flow));
      if (!f.object_mesh.empty()) {
        fluid_in_video::Mesh mesh;
        fiv::meshToMsg(f.object_mesh, &mesh);
        mesh.header = lh;
        gt_bag.write("/gt/object_mesh", stamp, mesh);
      }
    }
    if (!opt.png_dir.empty()) writePreviews(f, opt.png_dir);
    std::fprintf(stderr, "\rfiv_synth: %s frame %d/%d", opt.scene.scene.c_str(), i + 1, n);
  }
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  std::fprintf(stderr, "\nfiv_synth: rendered %d pairs of %dx%d in %.1f s wall (%.0f ms per pair); %.1f s CPU in all\n", n,
               cam.width, cam.height, render_seconds, 1e3 * render_seconds / n, cpu);
  if (!opt.out.empty()) in_bag.close();
  if (!opt.gt.empty()) gt_bag.close();

  if (opt.self_check) {
    const fiv::synthetic::SelfCheckReport report = fiv::synthetic::selfCheck(renderer);
    std::cout << report.summary();
    return report.passed() ? 0 : 1;
  }
  return 0;
}
