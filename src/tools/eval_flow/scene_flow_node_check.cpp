// End-to-end check of the scene_flow nodelet on the synthetic scene, over ROS: loads
// fluid_in_video/SceneFlow in-process (nodelet::Loader), publishes the eight inputs of
// each synthetic pair (ground-truth masks, depth and a visible mesh built from them), waits for
// /fiv/scene_flow of that stamp and scores the measured velocities against the ground truth.
// Needs a running master (roscore) and the sourced devel space.
//
//   fiv_scene_flow_node_check [--scene walker] [--frames N] [--difference backward|forward]
//                             [--bad-depth 1]
// Exit status 0 when every stamp came back and the median error is <= 10 % of the peak speed.
// With --bad-depth 1 the depth is sent as 16UC1 (mm, a wrong encoding): every stamp must still
// come back, with no vertex measured.
#include "fluid_in_video/synthetic/scene.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "tools/common/cli.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  ros::init(argc, argv, "scene_flow_node_check");  // removes the name:=value remappings from argv
  fiv::synthetic::SceneParams sp;
  sp.frames = 8;
  std::string difference = "backward";
  bool bad_depth = false;
  fiv::cli::Parser cli("fiv_scene_flow_node_check",
                       "usage: fiv_scene_flow_node_check [--scene walker] [--frames N] [--difference backward|forward]\n"
                       "                                 [--bad-depth 1]\n"
                       "  The scene_flow nodelet over ROS on the synthetic scene (needs a master; see the file's top).\n");
  cli.add()("scene", po::value(&sp.scene)->default_value(sp.scene), "walker | two_objects")(
      "frames", po::value(&sp.frames)->default_value(sp.frames), "object frames")(
      "difference", po::value(&difference)->default_value(difference), "backward | forward")(
      "bad-depth", po::value(&bad_depth)->default_value(bad_depth), "1: send the depth as 16UC1 (a wrong encoding)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  ros::NodeHandle nh;
  // The nodelet in the pipeline's namespace /fiv (pipeline.launch), the camera under /stereo.
  ros::param::set("/fiv/scene_flow/difference", difference);
  // Forward mode publishes frame t when t+1 arrives; rendering a pair here can take longer than
  // the default flush timeout under load, which would flush frames unmeasured.
  ros::param::set("/fiv/scene_flow/flush_timeout", 3.0);
  nodelet::M_string camera;
  for (const char* t : {"left/image_rect_color", "right/image_rect_color", "left/camera_info", "right/camera_info"})
    camera["/fiv/stereo/" + std::string(t)] = "/stereo/" + std::string(t);
  nodelet::Loader loader;
  if (!loader.load("/fiv/scene_flow", "fluid_in_video/SceneFlow", camera, nodelet::V_string())) {
    std::fprintf(stderr, "could not load fluid_in_video/SceneFlow\n");
    return 1;
  }
  auto pub_l = nh.advertise<sensor_msgs::Image>("/stereo/left/image_rect_color", 5);
  auto pub_r = nh.advertise<sensor_msgs::Image>("/stereo/right/image_rect_color", 5);
  auto pub_lm = nh.advertise<sensor_msgs::Image>("/fiv/left/mask", 5);
  auto pub_rm = nh.advertise<sensor_msgs::Image>("/fiv/right/mask", 5);
  auto pub_d = nh.advertise<sensor_msgs::Image>("/fiv/depth", 5);
  auto pub_m = nh.advertise<fluid_in_video::Mesh>("/fiv/visible_mesh", 5);
  auto pub_li = nh.advertise<sensor_msgs::CameraInfo>("/stereo/left/camera_info", 5);
  auto pub_ri = nh.advertise<sensor_msgs::CameraInfo>("/stereo/right/camera_info", 5);
  std::map<double, fluid_in_video::Mesh> received;
  int flows = 0;
  auto sub = nh.subscribe<fluid_in_video::Mesh>("/fiv/scene_flow", 20, [&](const fluid_in_video::MeshConstPtr& m) {
    received[m->header.stamp.toSec()] = *m;
  });
  auto subf = nh.subscribe<sensor_msgs::Image>("/fiv/left/flow", 20, [&](const sensor_msgs::ImageConstPtr& f) {
    if (f->encoding == "32FC2") ++flows;
  });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  ros::WallDuration(1.0).sleep();  // connections

  fiv::synthetic::SceneRenderer renderer(sp);
  const fiv::StereoCamera cam = renderer.camera();
  sensor_msgs::CameraInfo li, ri;
  fiv::stereoCameraToCameraInfo(cam, &li, &ri);
  std::map<double, std::pair<std::vector<cv::Point>, cv::Mat>> gt;  // stamp -> vertex pixels, velocity image
  double peak = 0;
  std::vector<double> sent;
  for (int i = sp.background_frames; i < renderer.numFrames(); ++i) {
    const fiv::synthetic::Frame f = renderer.render(i);
    for (auto& v : f.object_mesh.velocities) peak = std::max(peak, static_cast<double>(v.norm()));
    std_msgs::Header h;
    h.stamp = ros::Time(1.0 + f.time);
    h.frame_id = "stereo_left_optical";
    fiv::Mesh mesh;
    std::vector<cv::Point> px;
    for (int y = 0; y < f.left_mask.rows; y += 2)
      for (int x = 0; x < f.left_mask.cols; x += 2)
        if (f.left_mask.at<uint8_t>(y, x) && f.left_depth.at<float>(y, x) > 0) {
          mesh.positions.push_back(cam.unproject(x, y, f.left_depth.at<float>(y, x)).cast<float>());
          px.emplace_back(x, y);
        }
    gt[h.stamp.toSec()] = {px, f.left_velocity};
    fluid_in_video::Mesh mm;
    fiv::meshToMsg(mesh, &mm);
    mm.header = h;
    li.header = h;
    ri.header = h;
    pub_l.publish(cv_bridge::CvImage(h, "rgb8", f.left_rgb).toImageMsg());
    pub_r.publish(cv_bridge::CvImage(h, "rgb8", f.right_rgb).toImageMsg());
    pub_lm.publish(cv_bridge::CvImage(h, "mono8", f.left_mask).toImageMsg());
    pub_rm.publish(cv_bridge::CvImage(h, "mono8", f.right_mask).toImageMsg());
    if (bad_depth) {
      cv::Mat mm16;
      f.left_depth.convertTo(mm16, CV_16UC1, 1000.0);
      pub_d.publish(cv_bridge::CvImage(h, "16UC1", mm16).toImageMsg());
    } else {
      pub_d.publish(cv_bridge::CvImage(h, "32FC1", f.left_depth).toImageMsg());
    }
    pub_m.publish(mm);
    pub_li.publish(li);
    pub_ri.publish(ri);
    sent.push_back(h.stamp.toSec());
    // Lockstep: wait for this stamp (backward) or the previous one (forward).
    const double expect = difference == "forward" ? (sent.size() > 1 ? sent[sent.size() - 2] : -1) : sent.back();
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(10.0);
    while (expect > 0 && !received.count(expect) && ros::WallTime::now() < until) ros::WallDuration(0.01).sleep();
  }
  // Forward mode: the last frame arrives by the flush timeout.
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(6.0);
  while (!received.count(sent.back()) && ros::WallTime::now() < until) ros::WallDuration(0.01).sleep();

  std::vector<double> err;
  long vertices = 0;
  int missing = 0;
  for (double s : sent) {
    auto it = received.find(s);
    if (it == received.end()) {
      ++missing;
      continue;
    }
    const auto& [px, vel] = gt[s];
    const fluid_in_video::Mesh& m = it->second;
    vertices += static_cast<long>(px.size());
    if (m.visible.size() != px.size() || m.velocities.size() != 3 * px.size()) {
      std::fprintf(stderr, "stamp %.3f: %zu visible flags / %zu velocity floats for %zu vertices\n", s,
                   m.visible.size(), m.velocities.size(), px.size());
      ++missing;
      continue;
    }
    for (std::size_t i = 0; i < px.size(); ++i) {
      if (!m.visible[i]) continue;
      const cv::Vec3f g = vel.at<cv::Vec3f>(px[i]);
      err.push_back(std::sqrt(std::pow(m.velocities[3 * i] - g[0], 2) + std::pow(m.velocities[3 * i + 1] - g[1], 2) +
                              std::pow(m.velocities[3 * i + 2] - g[2], 2)));
    }
  }
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  const double median = err.empty() ? 1e9 : err[err.size() / 2];
  std::printf("%s difference: %zu stamps sent, %d missing, %d flow images, measured %zu / %ld vertices, "
              "median velocity error %.4f m/s = %.1f %% of peak %.3f m/s\n",
              difference.c_str(), sent.size(), missing, flows, err.size(), vertices, median, 100 * median / peak, peak);
  spinner.stop();
  if (bad_depth) return missing == 0 && err.empty() ? 0 : 1;
  return missing == 0 && median <= 0.1 * peak ? 0 : 1;
}
