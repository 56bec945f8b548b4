// Stereo nodelets (paper §3.3), sharing one output path (triangulate.h):
//
// fluid_in_video/StereoNodelet: graph-cut stereo of our core.
//   Subscribes (exact-time): /stereo/left/image_rect_color, /stereo/right/image_rect_color
//   (rgb8/bgr8/rgba8/bgra8), /fiv/left/mask (mono8); and /stereo/{left,right}/camera_info
//   (the latest pair is used; frames before one arrives are dropped with an error).
//   The pairs stamped within the first `background_frames` frames of the sequence are the empty
//   scene (background_period.h: by header stamp, robust to pairs dropped in live mode; the
//   camera_info stamps sharpen the frame period): their mean pair is matched once on the whole
//   image (background geometry, §3.1) when `background_frames` arrived or at the first later
//   pair (warned when fewer), and published latched on /fiv/background/disparity and
//   /fiv/background/mesh. Every later pair: graph cut on the mask's pixels, with the background
//   disparity - background_margin as lower bound. The background disparity is saved with a
//   record on the parameter server (background_record.h): a respawned node whose first pair is
//   past the background restores and republishes it instead of matching a foreground pair.
//   Live parameters: dynamic_reconfigure (config/Stereo.cfg), from the next pair.
// fluid_in_video/SgbmAdapterNodelet: the same outputs from stereo_image_proc's disparity
//   nodelet (/fiv/sgbm/disparity, stereo_msgs/DisparityImage), masked by /fiv/left/mask; its
//   background geometry is the per-pixel median of the SGBM disparities of the empty frames
//   (same background period, save and restore); live parameters: the triangulation group.
//
// Publishes, stamped as the input pair, frame of the left image, for every pair:
//   /fiv/disparity    stereo_msgs/DisparityImage (left reference), 32FC1, NaN = invalid
//                     (outside the foreground; on background frames everything is invalid)
//   /fiv/depth        32FC1 metres, NaN = invalid
//   /fiv/points       PointCloud2 x y z rgb normal_x normal_y normal_z (vertices of the mesh)
//   /fiv/visible_mesh fluid_in_video/Mesh (2.5-D, normals, visible = 1)
//   /fiv/markers/stereo  visualization_msgs/Marker TRIANGLE_LIST of the visible mesh
//   /fiv/stats        StageStats ("stereo" / "stereo_sgbm")
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"
#include "fluid_in_video/common/background_period.h"
#include "nodes/background_record.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <fluid_in_video/StereoConfig.h>
#include <fluid_in_video/Mesh.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <stereo_msgs/DisparityImage.h>
#include <visualization_msgs/Marker.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;
using sensor_msgs::CameraInfo;
using sensor_msgs::Image;

struct StereoNodeParams {
  fiv::BackgroundPeriodParams background;  // background_frames, frame_period, background_duration
  bool restore_background = true;   // respawned mid-sequence: restore the saved background disparity
  std::string background_cache_dir; // "" = this run's ROS log folder (background_record.h)
  int queue_size = 50;              // subscriber + synchroniser queue (pairs): holds the pairs that arrive during the background stereo (seconds)
  bool approximate_sync = false;    // exact stamps by default
  double background_margin = 1.5;   // pixels: foreground disparity >= background disparity - margin
  bool publish_markers = true;      // /fiv/markers/stereo
  fiv::stereo::GraphCutStereoParams gc;
  fiv::stereo::TriangulationParams tri;
  std::string validate() const {
    std::string b = background.validate();
    if (!b.empty()) return b;
    if (queue_size < 1) return "queue_size must be >= 1";
    if (!(background_margin >= 0)) return "background_margin must be >= 0";
    std::string e = gc.validate();
    if (!e.empty()) return e;
    return tri.validate();
  }
};

// The only place that reads this stage's parameters (defaults = the structs' defaults).
StereoNodeParams loadStereoParams(const ros::NodeHandle& pnh) {
  StereoNodeParams p;
  pnh.param("background_frames", p.background.frames, p.background.frames);
  pnh.param("frame_period", p.background.frame_period, p.background.frame_period);
  pnh.param("background_duration", p.background.duration, p.background.duration);
  pnh.param("restore_background", p.restore_background, p.restore_background);
  pnh.param("background_cache_dir", p.background_cache_dir, p.background_cache_dir);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("approximate_sync", p.approximate_sync, p.approximate_sync);
  pnh.param("background_margin", p.background_margin, p.background_margin);
  pnh.param("publish_markers", p.publish_markers, p.publish_markers);
  auto& g = p.gc;
  pnh.param("min_disparity", g.min_disparity, g.min_disparity);
  pnh.param("max_disparity", g.max_disparity, g.max_disparity);
  std::string term = fiv::stereo::toString(g.data_term);
  pnh.param("data_term", term, term);
  bool ok = true;
  g.data_term = fiv::stereo::dataTermFromString(term, &ok);
  if (!ok) g.data_truncation = -1;  // makes validate() fail, naming the data cost
  pnh.param("data_truncation", g.data_truncation, g.data_truncation);
  if (!ok) g.data_truncation = -1;
  pnh.param("census_window", g.census_window, g.census_window);
  pnh.param("census_weight", g.census_weight, g.census_weight);
  pnh.param("smoothness_lambda", g.smoothness_lambda, g.smoothness_lambda);
  pnh.param("smoothness_truncation", g.smoothness_truncation, g.smoothness_truncation);
  pnh.param("contrast_threshold", g.contrast_threshold, g.contrast_threshold);
  pnh.param("contrast_factor", g.contrast_factor, g.contrast_factor);
  pnh.param("max_cycles", g.max_cycles, g.max_cycles);
  pnh.param("coarse_to_fine", g.coarse_to_fine, g.coarse_to_fine);
  pnh.param("coarse_radius", g.coarse_radius, g.coarse_radius);
  pnh.param("coarse_min_labels", g.coarse_min_labels, g.coarse_min_labels);
  pnh.param("coarse_level_min_labels", g.coarse_level_min_labels, g.coarse_level_min_labels);
  pnh.param("revisit_radius", g.revisit_radius, g.revisit_radius);
  pnh.param("refined_max_cycles", g.refined_max_cycles, g.refined_max_cycles);
  pnh.param("candidate_labels", g.candidate_labels, g.candidate_labels);
  pnh.param("candidate_margin", g.candidate_margin, g.candidate_margin);
  pnh.param("candidate_window", g.candidate_window, g.candidate_window);
  pnh.param("grid_maxflow", g.grid_maxflow, g.grid_maxflow);
  pnh.param("threads", g.threads, g.threads);
  pnh.param("subpixel", g.subpixel, g.subpixel);
  pnh.param("filter_iterations", g.filter_iterations, g.filter_iterations);
  pnh.param("filter_max_diff", g.filter_max_diff, g.filter_max_diff);
  pnh.param("max_disparity_jump", p.tri.max_disparity_jump, p.tri.max_disparity_jump);
  pnh.param("min_depth", p.tri.min_depth, p.tri.min_depth);
  pnh.param("max_depth", p.tri.max_depth, p.tri.max_depth);
  pnh.param("boundary_erosion", p.tri.boundary_erosion, p.tri.boundary_erosion);
  return p;
}

// Share of the mask's pixels without image gradient (Sobel |gx| + |gy| < 8, i.e. under about one
// grey level per pixel): where stereo has nothing to match.
static double texturelessFraction(const cv::Mat& rgb, const cv::Mat& mask) {
  cv::Mat grey, gx, gy, flat;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  cv::Sobel(grey, gx, CV_16S, 1, 0);
  cv::Sobel(grey, gy, CV_16S, 0, 1);
  cv::Mat magnitude = cv::abs(gx) + cv::abs(gy);
  flat = (magnitude < 8) & (mask > 0);
  const int n = cv::countNonZero(mask);
  return n > 0 ? static_cast<double>(cv::countNonZero(flat)) / n : 0.0;
}

// Live parameters <-> node parameters (config/Stereo.cfg).
void toConfig(const StereoNodeParams& p, StereoConfig* c) {
  const auto& g = p.gc;
  c->min_disparity = g.min_disparity;
  c->max_disparity = g.max_disparity;
  c->data_truncation = g.data_truncation;
  c->census_weight = g.census_weight;
  c->smoothness_lambda = g.smoothness_lambda;
  c->smoothness_truncation = g.smoothness_truncation;
  c->contrast_threshold = g.contrast_threshold;
  c->contrast_factor = g.contrast_factor;
  c->max_cycles = g.max_cycles;
  c->coarse_to_fine = g.coarse_to_fine;
  c->candidate_margin = g.candidate_margin;
  c->subpixel = g.subpixel;
  c->filter_iterations = g.filter_iterations;
  c->filter_max_diff = g.filter_max_diff;
  c->background_margin = p.background_margin;
  c->max_disparity_jump = p.tri.max_disparity_jump;
  c->min_depth = p.tri.min_depth;
  c->max_depth = p.tri.max_depth;
}

StereoNodeParams fromConfig(StereoNodeParams p, const StereoConfig& c, bool triangulation_only) {
  p.tri.max_disparity_jump = c.max_disparity_jump;
  p.tri.min_depth = c.min_depth;
  p.tri.max_depth = c.max_depth;
  if (triangulation_only) return p;
  auto& g = p.gc;
  g.min_disparity = c.min_disparity;
  g.max_disparity = c.max_disparity;
  g.data_truncation = c.data_truncation;
  g.census_weight = c.census_weight;
  g.smoothness_lambda = c.smoothness_lambda;
  g.smoothness_truncation = c.smoothness_truncation;
  g.contrast_threshold = c.contrast_threshold;
  g.contrast_factor = c.contrast_factor;
  g.max_cycles = c.max_cycles;
  g.coarse_to_fine = c.coarse_to_fine;
  g.candidate_margin = c.candidate_margin;
  g.subpixel = c.subpixel;
  g.filter_iterations = c.filter_iterations;
  g.filter_max_diff = c.filter_max_diff;
  p.background_margin = c.background_margin;
  return p;
}

namespace {

// Background disparity file (raw: rows, cols as int32, then rows*cols float32 with NaN kept).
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

// The background period, its record and the saved disparity of one stereo nodelet.
class BackgroundKeeper {
 public:
  void init(const ros::NodeHandle& pnh, const std::string& name, const StereoNodeParams& p) {
    pnh_ = pnh;
    name_ = name;
    params_ = p;
    period_ = fiv::BackgroundPeriod(p.background);
    record_ = fiv::readBackgroundRecord(pnh);
  }
  fiv::BackgroundPeriod& period() { return period_; }
  // First pair of a node started past the background of its record: the saved disparity
  // (empty with the reason in *why when none can be used). *mid_sequence tells whether it is.
  cv::Mat1f restore(double t, bool* mid_sequence, std::string* why) {
    *mid_sequence = false;
    if (period_.started() || !record_.valid || !(t > record_.end + 1e-6)) return cv::Mat1f();
    *mid_sequence = true;
    period_.classify(t);
    period_.close();
    if (!params_.restore_background) {
      *why = "restore_background is false";
      return cv::Mat1f();
    }
    cv::Mat1f d = readDisparityFile(record_.path + "_bg_disparity.bin");
    if (d.empty()) *why = "cannot read " + record_.path + "_bg_disparity.bin";
    return d;
  }
  const fiv::BackgroundRecord& record() const { return record_; }
  // Saves the background disparity and the record; the reason when it could not.
  std::string save(const cv::Mat1f& d, double last_stamp) {
    std::string err;
    const std::string prefix = fiv::backgroundCachePrefix(params_.background_cache_dir, name_, &err);
    if (prefix.empty()) return err;
    if (!writeDisparityFile(prefix + "_bg_disparity.bin", d)) return "writing " + prefix + "_bg_disparity.bin failed";
    record_.valid = true;
    record_.start = period_.start();
    record_.end = last_stamp;
    record_.count = period_.received();
    record_.path = prefix;
    fiv::writeBackgroundRecord(pnh_, record_);
    return std::string();
  }

 private:
  ros::NodeHandle pnh_;
  std::string name_;
  StereoNodeParams params_;
  fiv::BackgroundPeriod period_;
  fiv::BackgroundRecord record_;
};

cv::Mat toRgb(const sensor_msgs::ImageConstPtr& msg, std::string* error) {
  const std::string& e = msg->encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8) {
    *error = "encoding '" + e + "' (need rgb8, bgr8, rgba8 or bgra8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& ex) {
    *error = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

cv::Mat toMask(const sensor_msgs::ImageConstPtr& msg, std::string* error) {
  if (msg->encoding != enc::MONO8 && msg->encoding != enc::TYPE_8UC1) {
    *error = "mask encoding '" + msg->encoding + "' (need mono8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg)->image;
  } catch (const cv_bridge::Exception& ex) {
    *error = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

// Publishers and the message building shared by both nodelets.
class StereoOutputs {
 public:
  void init(ros::NodeHandle& nh, bool markers) {
    pub_disp_ = nh.advertise<stereo_msgs::DisparityImage>("/fiv/disparity", 5);
    pub_depth_ = nh.advertise<Image>("/fiv/depth", 5);
    pub_points_ = nh.advertise<sensor_msgs::PointCloud2>("/fiv/points", 5);
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("/fiv/visible_mesh", 5);
    pub_bg_disp_ = nh.advertise<stereo_msgs::DisparityImage>("/fiv/background/disparity", 1, true);
    pub_bg_mesh_ = nh.advertise<fluid_in_video::Mesh>("/fiv/background/mesh", 1, true);
    if (markers) pub_marker_ = nh.advertise<visualization_msgs::Marker>("/fiv/markers/stereo", 2);
  }

  static stereo_msgs::DisparityImage disparityMsg(const cv::Mat1f& d, const fiv::StereoCamera& cam, int dmin, int dmax,
                                                  const std_msgs::Header& header) {
    stereo_msgs::DisparityImage msg;
    msg.header = header;
    cv_bridge::CvImage(header, enc::TYPE_32FC1, d).toImageMsg(msg.image);
    msg.f = static_cast<float>(cam.fx);
    msg.T = static_cast<float>(cam.baseline);
    msg.min_disparity = static_cast<float>(dmin);
    msg.max_disparity = static_cast<float>(dmax);
    msg.delta_d = 1.0f / 16.0f;
    msg.valid_window.x_offset = 0;
    msg.valid_window.y_offset = 0;
    msg.valid_window.width = d.cols;
    msg.valid_window.height = d.rows;
    return msg;
  }

  void publishBackground(const cv::Mat1f& d, const fiv::StereoCamera& cam, int dmin, int dmax,
                         const fiv::stereo::TriangulationParams& tri, const std_msgs::Header& header) {
    pub_bg_disp_.publish(disparityMsg(d, cam, dmin, dmax, header));
    const fiv::Mesh mesh = fiv::stereo::disparityToMesh(d, cam, tri);
    fluid_in_video::Mesh m;
    fiv::meshToMsg(mesh, &m);
    m.header = header;
    pub_bg_mesh_.publish(m);
  }

  // rgb: CV_8UC3 (RGB order) left image for the point colours.
  void publish(const cv::Mat1f& d, const cv::Mat& rgb, const fiv::StereoCamera& cam, int dmin, int dmax,
               const fiv::stereo::TriangulationParams& tri, const std_msgs::Header& header) {
    pub_disp_.publish(disparityMsg(d, cam, dmin, dmax, header));
    const cv::Mat1f depth = fiv::stereo::disparityToDepth(d, cam, tri);
    pub_depth_.publish(cv_bridge::CvImage(header, enc::TYPE_32FC1, depth).toImageMsg());
    std::vector<cv::Point> pix;
    const fiv::Mesh mesh = fiv::stereo::disparityToMesh(d, cam, tri, &pix);
    fluid_in_video::Mesh m;
    fiv::meshToMsg(mesh, &m);
    m.header = header;
    pub_mesh_.publish(m);

    sensor_msgs::PointCloud2 cloud;
    cloud.header = header;
    sensor_msgs::PointCloud2Modifier mod(cloud);
    mod.setPointCloud2Fields(7, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32,
                             "z", 1, sensor_msgs::PointField::FLOAT32, "rgb", 1, sensor_msgs::PointField::FLOAT32,
                             "normal_x", 1, sensor_msgs::PointField::FLOAT32, "normal_y", 1,
                             sensor_msgs::PointField::FLOAT32, "normal_z", 1, sensor_msgs::PointField::FLOAT32);
    mod.resize(mesh.positions.size());
    cloud.height = 1;
    cloud.width = static_cast<std::uint32_t>(mesh.positions.size());
    cloud.is_dense = true;
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), nx(cloud, "normal_x");
    sensor_msgs::PointCloud2Iterator<std::uint8_t> c(cloud, "rgb");
    for (std::size_t i = 0; i < mesh.positions.size(); ++i, ++x, ++nx, ++c) {
      x[0] = mesh.positions[i].x();
      x[1] = mesh.positions[i].y();
      x[2] = mesh.positions[i].z();
      nx[0] = mesh.normals[i].x();
      nx[1] = mesh.normals[i].y();
      nx[2] = mesh.normals[i].z();
      const cv::Vec3b v = rgb.at<cv::Vec3b>(pix[i]);
      c[0] = v[2];  // packed rgb float: b g r (little endian)
      c[1] = v[1];
      c[2] = v[0];
      c[3] = 0;
    }
    pub_points_.publish(cloud);

    if (pub_marker_) {
      visualization_msgs::Marker marker;
      fiv::meshToMarker(mesh, fiv::MeshColoring::kUniform, 0.2f, 0.6f, 1.0f, 1.0f, 1.0f, &marker);
      marker.header = header;
      marker.ns = "stereo";
      pub_marker_.publish(marker);
    }
  }

 private:
  ros::Publisher pub_disp_, pub_depth_, pub_points_, pub_mesh_, pub_bg_disp_, pub_bg_mesh_, pub_marker_;
};

// Latest camera_info pair, converted once per change.
class CameraCache {
 public:
  // on_stamp: called with every left camera_info stamp (the background period's estimate).
  void subscribe(ros::NodeHandle& nh, std::function<void(double)> on_stamp = nullptr) {
    on_stamp_ = std::move(on_stamp);
    sub_l_ = nh.subscribe("/stereo/left/camera_info", 100, &CameraCache::left, this);
    sub_r_ = nh.subscribe("/stereo/right/camera_info", 100, &CameraCache::right, this);
  }
  // False with the reason when no usable pair has arrived.
  bool get(fiv::StereoCamera* cam, std::string* error) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!l_ || !r_) {
      *error = std::string("no camera_info yet on ") + (!l_ ? "/stereo/left/camera_info" : "/stereo/right/camera_info");
      return false;
    }
    if (dirty_) {
      ok_ = fiv::cameraInfoToStereoCamera(*l_, *r_, &cam_, &why_);
      dirty_ = false;
    }
    if (!ok_) {
      *error = "unusable camera_info: " + why_;
      return false;
    }
    *cam = cam_;
    return true;
  }

 private:
  void left(const sensor_msgs::CameraInfoConstPtr& m) {
    {
      std::lock_guard<std::mutex> l(mutex_);
      l_ = m;
      dirty_ = true;
    }
    if (on_stamp_) on_stamp_(m->header.stamp.toSec());
  }
  void right(const sensor_msgs::CameraInfoConstPtr& m) { std::lock_guard<std::mutex> l(mutex_); r_ = m; dirty_ = true; }
  std::mutex mutex_;
  ros::Subscriber sub_l_, sub_r_;
  sensor_msgs::CameraInfoConstPtr l_, r_;
  std::function<void(double)> on_stamp_;
  fiv::StereoCamera cam_;
  bool dirty_ = false, ok_ = false;
  std::string why_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
class StereoNodelet : public nodelet::Nodelet {
 private:
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, Image, Image>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, Image, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadStereoParams(pnh);
    const std::string err = params_.validate();
    if (!err.empty()) {
      NODELET_FATAL("stereo: invalid parameter: %s; not starting", err.c_str());
      return;
    }
    keeper_.init(pnh, getName(), params_);
    reporter_.init(nh, "stereo");
    out_.init(nh, params_.publish_markers);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<StereoConfig>>(reconfigure_mutex_, pnh);
    StereoConfig cfg;
    toConfig(params_, &cfg);
    reconfigure_->updateConfig(cfg);
    reconfigure_->setCallback([this](StereoConfig& c, uint32_t) { onReconfigure(c); });
    cameras_.subscribe(nh, [this](double t) { camera_stamps_.push(t); });
    sub_left_.subscribe(nh, "/stereo/left/image_rect_color", params_.queue_size);
    sub_right_.subscribe(nh, "/stereo/right/image_rect_color", params_.queue_size);
    sub_mask_.subscribe(nh, "/fiv/left/mask", params_.queue_size);
    if (params_.approximate_sync) {
      approx_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(params_.queue_size), sub_left_,
                                                                               sub_right_, sub_mask_);
      approx_->registerCallback(&StereoNodelet::callback, this);
    } else {
      exact_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(params_.queue_size), sub_left_,
                                                                             sub_right_, sub_mask_);
      exact_->registerCallback(&StereoNodelet::callback, this);
    }
    NODELET_INFO("stereo: graph cut, disparities %d..%d, data term %s, %d background frames", params_.gc.min_disparity,
                 params_.gc.max_disparity, fiv::stereo::toString(params_.gc.data_term).c_str(), params_.background.frames);
  }

  // Live change: validated now (refused values are put back), used from the next pair.
  void onReconfigure(StereoConfig& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    const StereoNodeParams p = fromConfig(params_, c, false);
    const std::string e = p.validate();
    if (!e.empty()) {
      NODELET_ERROR("stereo: reconfigure rejected: %s; keeping the previous values", e.c_str());
      toConfig(params_, &c);
      return;
    }
    if (p.background_margin != params_.background_margin && !background_.empty())
      lower_ = background_ - static_cast<float>(p.background_margin);
    params_ = p;
  }

  void drop(const ros::Time& stamp, const std::string& why) {
    NODELET_ERROR_THROTTLE(10, "stereo: pair at %.3f dropped: %s", stamp.toSec(), why.c_str());
    reporter_.dropped(stamp);
  }

  // The background geometry from the pairs received in the background period.
  void finishBackground(const fiv::StereoCamera& cam, const std_msgs::Header& header) {
    auto& period = keeper_.period();
    period.close();
    if (period.received() < params_.background.frames)
      NODELET_WARN("stereo: only %d of %d background pairs received (the others were dropped); the background "
                   "geometry uses those %d", period.received(), params_.background.frames, period.received());
    cv::Mat ml, mr;
    acc_l_.convertTo(ml, CV_8UC3, 1.0 / period.received());
    acc_r_.convertTo(mr, CV_8UC3, 1.0 / period.received());
    acc_l_.release();
    acc_r_.release();
    const auto bg = fiv::stereo::computeDisparity(ml, mr, cv::Mat(), params_.gc);
    if (!bg.ok) {
      NODELET_ERROR("stereo: background stereo failed: %s; no background bound, no background topics", bg.error.c_str());
      return;
    }
    setBackground(bg.disparity, cam, header);
    NODELET_INFO("stereo: background geometry from %d pairs (%.2f s)", period.received(),
                 bg.seconds_cost + bg.seconds_expansion + bg.seconds_refine);
    const std::string e = keeper_.save(background_, last_background_stamp_);
    if (!e.empty()) NODELET_WARN("stereo: background disparity not saved (%s): a respawned node could not restore it", e.c_str());
  }

  void setBackground(const cv::Mat1f& d, const fiv::StereoCamera& cam, const std_msgs::Header& header) {
    background_ = d;
    lower_ = background_ - static_cast<float>(params_.background_margin);
    out_.publishBackground(background_, cam, params_.gc.min_disparity, params_.gc.max_disparity, params_.tri, header);
  }

  void callback(const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& rmsg,
                const sensor_msgs::ImageConstPtr& mmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time stamp = lmsg->header.stamp;
    const double t = stamp.toSec();
    auto& period = keeper_.period();
    camera_stamps_.drainInto(&period);
    period.observe(t);
    std::string err;
    fiv::StereoCamera cam;
    if (!cameras_.get(&cam, &err)) return drop(stamp, err);
    const cv::Mat l = toRgb(lmsg, &err);
    if (l.empty()) return drop(stamp, "left image " + err);
    const cv::Mat r = toRgb(rmsg, &err);
    if (r.empty()) return drop(stamp, "right image " + err);
    const cv::Mat mask = toMask(mmsg, &err);
    if (mask.empty()) return drop(stamp, err);
    if (l.size() != r.size() || l.size() != mask.size()) return drop(stamp, "left, right and mask sizes differ");
    if (l.cols != cam.width || l.rows != cam.height) return drop(stamp, "image size differs from camera_info");
    const int dmin = params_.gc.min_disparity, dmax = params_.gc.max_disparity;
    const float nan = std::numeric_limits<float>::quiet_NaN();

    bool mid_sequence = false;
    const cv::Mat1f restored = keeper_.restore(t, &mid_sequence, &err);
    if (mid_sequence) {
      const auto& rec = keeper_.record();
      if (restored.size() == l.size()) {
        std_msgs::Header h = lmsg->header;
        h.stamp.fromSec(rec.start);
        setBackground(restored, cam, h);
        NODELET_WARN("stereo: started mid-sequence (first pair at %.3f, background %.3f..%.3f): background disparity "
                     "restored and republished", t, rec.start, rec.end);
      } else {
        NODELET_ERROR("stereo: started mid-sequence (first pair at %.3f, background %.3f..%.3f) and the saved background "
                      "is unusable (%s): no background bound or topics (matching a foreground pair would be wrong)",
                      t, rec.start, rec.end, restored.empty() ? err.c_str() : "size differs");
      }
    }
    if (!period.closed()) {
      if (!acc_l_.empty() && acc_l_.size() != l.size()) return drop(stamp, "size differs from the background frames'");
      if (period.classify(t) == fiv::BackgroundPeriod::Decision::kBackground) {
        if (acc_l_.empty()) {
          acc_l_ = cv::Mat3f(l.size(), cv::Vec3f(0, 0, 0));
          acc_r_ = cv::Mat3f(l.size(), cv::Vec3f(0, 0, 0));
        }
        cv::Mat3f fl, fr;
        l.convertTo(fl, CV_32FC3);
        r.convertTo(fr, CV_32FC3);
        acc_l_ += fl;
        acc_r_ += fr;
        last_background_stamp_ = t;
        if (period.complete()) finishBackground(cam, lmsg->header);
        // The empty scene has no foreground: an all-invalid disparity and an empty mesh.
        out_.publish(cv::Mat1f(l.size(), nan), l, cam, dmin, dmax, params_.tri, lmsg->header);
        reporter_.done(stamp);
        return;
      }
      if (!acc_l_.empty()) {
        finishBackground(cam, lmsg->header);  // first pair after the period
      } else {
        period.close();
        NODELET_ERROR("stereo: the first pair (%.3f) is past the background period (from %.3f): no background "
                      "geometry (none is matched on foreground); foreground stereo without the background bound", t,
                      period.start());
      }
    }
    if (!lower_.empty() && lower_.size() != l.size()) return drop(stamp, "image size differs from the background's");
    const auto res = fiv::stereo::computeDisparity(l, r, mask, params_.gc, lower_);
    if (!res.ok) return drop(stamp, res.error);
    if (res.active_pixels == 0) {
      NODELET_DEBUG_THROTTLE(10, "stereo: empty mask at %.3f", stamp.toSec());
    } else {
      const int valid = cv::countNonZero(res.disparity == res.disparity);  // NaN != NaN
      const double flat = texturelessFraction(l, mask);
      if (valid < res.active_pixels / 2)
        NODELET_WARN_THROTTLE(10, "stereo: only %d of %d foreground pixels got a valid disparity at %.3f (textureless, "
                              "out of the label range or behind the background bound)", valid, res.active_pixels,
                              stamp.toSec());
      else if (flat > 0.9)
        // The smoothness term fills a textureless region with some disparity: it is published,
        // but its depth is a guess.
        NODELET_WARN_THROTTLE(10, "stereo: %.0f %% of the foreground is textureless at %.3f: its disparity and depth are "
                              "unreliable", 100.0 * flat, stamp.toSec());
    }
    out_.publish(res.disparity, l, cam, dmin, dmax, params_.tri, lmsg->header);
    reporter_.done(stamp);
  }

  std::mutex mutex_;  // pairs and live parameters (a multi-threaded manager)
  fiv::CameraStampInbox camera_stamps_;  // camera_info stamps not yet given to the background period
  StereoNodeParams params_;
  fiv::StageReporter reporter_;
  StereoOutputs out_;
  CameraCache cameras_;
  BackgroundKeeper keeper_;
  double last_background_stamp_ = 0.0;
  cv::Mat3f acc_l_, acc_r_;
  cv::Mat1f background_, lower_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<StereoConfig>> reconfigure_;
  message_filters::Subscriber<Image> sub_left_, sub_right_, sub_mask_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
};

// ---------------------------------------------------------------------------------------------
class SgbmAdapterNodelet : public nodelet::Nodelet {
 private:
  using Disparity = stereo_msgs::DisparityImage;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Disparity, Image, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadStereoParams(pnh);
    const std::string err = params_.validate();
    if (!err.empty()) {
      NODELET_FATAL("stereo_sgbm: invalid parameter: %s; not starting", err.c_str());
      return;
    }
    keeper_.init(pnh, getName(), params_);
    reporter_.init(nh, "stereo_sgbm");
    out_.init(nh, params_.publish_markers);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<StereoConfig>>(reconfigure_mutex_, pnh);
    StereoConfig cfg;
    toConfig(params_, &cfg);
    reconfigure_->updateConfig(cfg);
    reconfigure_->setCallback([this](StereoConfig& c, uint32_t) { onReconfigure(c); });
    cameras_.subscribe(nh, [this](double t) { camera_stamps_.push(t); });
    sub_disp_.subscribe(nh, "/fiv/sgbm/disparity", params_.queue_size);
    sub_left_.subscribe(nh, "/stereo/left/image_rect_color", params_.queue_size);
    sub_mask_.subscribe(nh, "/fiv/left/mask", params_.queue_size);
    sync_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(params_.queue_size), sub_disp_,
                                                                          sub_left_, sub_mask_);
    sync_->registerCallback(&SgbmAdapterNodelet::callback, this);
    NODELET_INFO("stereo_sgbm: adapting /fiv/sgbm/disparity, %d background frames", params_.background.frames);
  }

  // Live change of the triangulation group only (the disparities come from stereo_image_proc).
  void onReconfigure(StereoConfig& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    const StereoNodeParams p = fromConfig(params_, c, true);
    const std::string e = p.validate();
    toConfig(p.validate().empty() ? p : params_, &c);  // the graph-cut fields do not apply here
    if (!e.empty()) {
      NODELET_ERROR("stereo_sgbm: reconfigure rejected: %s; keeping the previous values", e.c_str());
      return;
    }
    params_ = p;
  }

  void drop(const ros::Time& stamp, const std::string& why) {
    NODELET_ERROR_THROTTLE(10, "stereo_sgbm: frame at %.3f dropped: %s", stamp.toSec(), why.c_str());
    reporter_.dropped(stamp);
  }

  // Background geometry: per-pixel median of the SGBM disparities of the background frames.
  void finishBackground(const fiv::StereoCamera& cam, int dmin, int dmax, const std_msgs::Header& header) {
    auto& period = keeper_.period();
    period.close();
    if (period.received() < params_.background.frames)
      NODELET_WARN("stereo_sgbm: only %d of %d background frames received (the others were dropped); the background "
                   "geometry uses those %d", period.received(), params_.background.frames, period.received());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    cv::Mat1f bg(history_.front().size(), nan);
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
    out_.publishBackground(bg, cam, dmin, dmax, params_.tri, header);
    const std::string e = keeper_.save(bg, last_background_stamp_);
    if (!e.empty()) NODELET_WARN("stereo_sgbm: background disparity not saved (%s)", e.c_str());
  }

  void callback(const stereo_msgs::DisparityImageConstPtr& dmsg, const sensor_msgs::ImageConstPtr& lmsg,
                const sensor_msgs::ImageConstPtr& mmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time stamp = lmsg->header.stamp;
    const double t = stamp.toSec();
    auto& period = keeper_.period();
    camera_stamps_.drainInto(&period);
    period.observe(t);
    std::string err;
    fiv::StereoCamera cam;
    if (!cameras_.get(&cam, &err)) return drop(stamp, err);
    if (dmsg->image.encoding != enc::TYPE_32FC1) return drop(stamp, "disparity encoding " + dmsg->image.encoding);
    cv::Mat1f d;
    try {
      d = cv_bridge::toCvCopy(dmsg->image)->image;
    } catch (const cv_bridge::Exception& ex) {
      return drop(stamp, ex.what());
    }
    const cv::Mat l = toRgb(lmsg, &err);
    if (l.empty()) return drop(stamp, "left image " + err);
    const cv::Mat mask = toMask(mmsg, &err);
    if (mask.empty()) return drop(stamp, err);
    if (d.size() != l.size() || mask.size() != l.size()) return drop(stamp, "disparity, image and mask sizes differ");
    // stereo_image_proc marks invalid pixels with values below min_disparity.
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (float& v : d)
      if (!std::isfinite(v) || v < dmsg->min_disparity || v > dmsg->max_disparity) v = nan;
    const int dmin = static_cast<int>(dmsg->min_disparity), dmax = static_cast<int>(dmsg->max_disparity);
    bool mid_sequence = false;
    const cv::Mat1f restored = keeper_.restore(t, &mid_sequence, &err);
    if (mid_sequence) {
      const auto& rec = keeper_.record();
      if (restored.size() == l.size()) {
        std_msgs::Header h = lmsg->header;
        h.stamp.fromSec(rec.start);
        out_.publishBackground(restored, cam, dmin, dmax, params_.tri, h);
        NODELET_WARN("stereo_sgbm: started mid-sequence (first frame at %.3f, background %.3f..%.3f): background "
                     "disparity restored and republished", t, rec.start, rec.end);
      } else {
        NODELET_ERROR("stereo_sgbm: started mid-sequence (first frame at %.3f) and the saved background is unusable "
                      "(%s): no background topics", t, restored.empty() ? err.c_str() : "size differs");
      }
    }
    if (!period.closed()) {
      if (!history_.empty() && history_.front().size() != d.size()) return drop(stamp, "size differs from the background frames'");
      if (period.classify(t) == fiv::BackgroundPeriod::Decision::kBackground) {
        history_.push_back(d);
        last_background_stamp_ = t;
        if (period.complete()) finishBackground(cam, dmin, dmax, lmsg->header);
        out_.publish(cv::Mat1f(l.size(), nan), l, cam, dmin, dmax, params_.tri, lmsg->header);
        reporter_.done(stamp);
        return;
      }
      if (!history_.empty()) {
        finishBackground(cam, dmin, dmax, lmsg->header);  // first frame after the period
      } else {
        period.close();
        NODELET_ERROR("stereo_sgbm: the first frame (%.3f) is past the background period (from %.3f): no background "
                      "geometry", t, period.start());
      }
    }
    out_.publish(fiv::stereo::maskDisparity(d, mask), l, cam, dmin, dmax, params_.tri, lmsg->header);
    reporter_.done(stamp);
  }

  std::mutex mutex_;  // frames and live parameters
  fiv::CameraStampInbox camera_stamps_;
  StereoNodeParams params_;
  fiv::StageReporter reporter_;
  StereoOutputs out_;
  CameraCache cameras_;
  BackgroundKeeper keeper_;
  double last_background_stamp_ = 0.0;
  std::vector<cv::Mat1f> history_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<StereoConfig>> reconfigure_;
  message_filters::Subscriber<Disparity> sub_disp_;
  message_filters::Subscriber<Image> sub_left_, sub_mask_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> sync_;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::StereoNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(fluid_in_video::SgbmAdapterNodelet, nodelet::Nodelet)
