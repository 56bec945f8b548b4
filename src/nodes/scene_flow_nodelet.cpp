// Partial scene flow nodelet (paper §4.1): optical flow per camera on the segmented images,
// lifted to 3D vertex velocities of the visible mesh with the depth maps. Thin: the algorithm
// is fiv_core_flow (optical_flow.h, scene_flow.h).
//
// Inputs (ExactTime-synchronised, one set per stereo pair):
//   /stereo/{left,right}/image_rect_color  (rgb8/bgr8/mono8)   /stereo/{left,right}/camera_info
//   /fiv/{left,right}/mask (mono8)   /fiv/depth (32FC1, m, left)   /fiv/visible_mesh (Mesh)
// Outputs:
//   /fiv/left/flow, /fiv/right/flow   32FC2, pixels t -> t+1, stamped t (published when t+1 is in)
//   /fiv/scene_flow                   Mesh: the visible mesh, velocities (m/s), visible = measured
//   /fiv/markers/scene_flow           LINE_LIST velocity arrows of the measured vertices
//   /fiv/stats                        StageStats
// Velocity difference (param ~difference):
//   "backward" (default): frame t is published as soon as it arrives, with velocities from the
//     t -> t-1 flow and the depth of t-1 (dt < 0). No latency; the first frame (and the first
//     after a gap longer than ~max_frame_gap) is published with every vertex unmeasured.
//   "forward": frame t is published when t+1 arrives (stamp of t), velocities from t -> t+1.
//     The last frame is flushed as unmeasured after ~flush_timeout seconds (wall time) without
//     a new pair, or at shutdown.
#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <fluid_in_video/SceneFlowConfig.h>
#include <fluid_in_video/Mesh.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <visualization_msgs/Marker.h>

#include <opencv2/imgproc.hpp>

#include <memory>
#include <mutex>
#include <string>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;

struct SceneFlowNodeParams {
  fiv::flow::FlowParams flow;
  fiv::flow::SceneFlowParams scene;
  std::string difference = "backward";  // "backward" (no latency) or "forward" (one frame latency)
  int queue_size = 10;                  // synchroniser queue (pairs)
  double max_frame_gap = 1.0;           // s: a larger stamp gap starts a new sequence (no predecessor)
  double flush_timeout = 1.0;           // s (wall): forward mode flushes the pending frame after this
  int marker_stride = 10;               // every n-th measured vertex gets an arrow
  double marker_scale = 0.1;            // s: arrow length = velocity * scale (m)
  std::string validate() const {
    std::string e = flow.validate();
    if (!e.empty()) return e;
    e = scene.validate();
    if (!e.empty()) return e;
    if (difference != "backward" && difference != "forward") return "difference must be backward or forward";
    if (queue_size < 1) return "queue_size must be >= 1";
    if (!(max_frame_gap > 0)) return "max_frame_gap must be > 0 s";
    if (!(flush_timeout > 0)) return "flush_timeout must be > 0 s";
    if (marker_stride < 1) return "marker_stride must be >= 1";
    return "";
  }
};

// The only place that reads this stage's parameters (defaults = the structs' defaults).
SceneFlowNodeParams loadSceneFlowParams(const ros::NodeHandle& pnh) {
  SceneFlowNodeParams p;
  pnh.param("flow_method", p.flow.method, p.flow.method);
  pnh.param("mask_mode", p.flow.mask_mode, p.flow.mask_mode);
  pnh.param("mask_dilate", p.flow.mask_dilate, p.flow.mask_dilate);
  pnh.param("weight_radius", p.flow.weight_radius, p.flow.weight_radius);
  pnh.param("fb_sigma", p.flow.fb_sigma, p.flow.fb_sigma);
  pnh.param("fb_max_error", p.flow.fb_max_error, p.flow.fb_max_error);
  pnh.param("vr_iterations", p.flow.vr_iterations, p.flow.vr_iterations);
  p.flow.forward_backward = true;  // the confidence weights need it
  pnh.param("use_left", p.scene.use_left, p.scene.use_left);
  pnh.param("use_right", p.scene.use_right, p.scene.use_right);
  pnh.param("depth_tolerance", p.scene.depth_tolerance, p.scene.depth_tolerance);
  pnh.param("discontinuity_threshold", p.scene.discontinuity_threshold, p.scene.discontinuity_threshold);
  pnh.param("discontinuity_radius", p.scene.discontinuity_radius, p.scene.discontinuity_radius);
  pnh.param("depth_fit", p.scene.depth_fit, p.scene.depth_fit);
  pnh.param("max_outlier_fraction", p.scene.max_outlier_fraction, p.scene.max_outlier_fraction);
  pnh.param("min_confidence", p.scene.min_confidence, p.scene.min_confidence);
  pnh.param("max_camera_disagreement", p.scene.max_camera_disagreement, p.scene.max_camera_disagreement);
  pnh.param("max_speed", p.scene.max_speed, p.scene.max_speed);
  pnh.param("difference", p.difference, p.difference);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("max_frame_gap", p.max_frame_gap, p.max_frame_gap);
  pnh.param("flush_timeout", p.flush_timeout, p.flush_timeout);
  pnh.param("marker_stride", p.marker_stride, p.marker_stride);
  pnh.param("marker_scale", p.marker_scale, p.marker_scale);
  return p;
}

class SceneFlowNodelet : public nodelet::Nodelet {
 public:
  ~SceneFlowNodelet() override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_ && !pending_->published && ros::ok()) publishUnmeasured(*pending_, "shutdown");
  }

 private:
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using Policy = message_filters::sync_policies::ExactTime<Image, Image, Image, Image, Image, fluid_in_video::Mesh,
                                                           Info, Info>;

  // Everything kept of one frame.
  struct Frame {
    ros::Time stamp;
    std_msgs::Header mesh_header;
    cv::Mat left, right;             // grey or colour, as received (converted to 8-bit)
    cv::Mat left_mask, right_mask;   // CV_8UC1
    fiv::flow::SceneFlowFrame sf;    // depth (+ right depth, masks)
    fiv::Mesh mesh;
    fiv::StereoCamera camera;
    bool usable = false;             // images/depth/camera all valid
    bool published = false;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadSceneFlowParams(pnh);
    const std::string problem = params_.validate();
    if (!problem.empty()) {
      NODELET_FATAL("scene_flow: invalid parameters: %s; not starting", problem.c_str());
      return;
    }
    reporter_.init(nh, "scene_flow");
    // dynamic_reconfigure on the private handle; it starts from the parameters already there.
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<SceneFlowConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](SceneFlowConfig& c, uint32_t level) { configCb(c, level); });
    pub_left_flow_ = nh.advertise<Image>("/fiv/left/flow", 5);
    pub_right_flow_ = nh.advertise<Image>("/fiv/right/flow", 5);
    pub_scene_flow_ = nh.advertise<fluid_in_video::Mesh>("/fiv/scene_flow", 5);
    pub_marker_ = nh.advertise<visualization_msgs::Marker>("/fiv/markers/scene_flow", 2);

    const uint32_t q = 2;  // the synchroniser's queue is the one that matters
    sub_left_.subscribe(nh, "/stereo/left/image_rect_color", q);
    sub_right_.subscribe(nh, "/stereo/right/image_rect_color", q);
    sub_left_mask_.subscribe(nh, "/fiv/left/mask", q);
    sub_right_mask_.subscribe(nh, "/fiv/right/mask", q);
    sub_depth_.subscribe(nh, "/fiv/depth", q);
    sub_mesh_.subscribe(nh, "/fiv/visible_mesh", q);
    sub_left_info_.subscribe(nh, "/stereo/left/camera_info", q);
    sub_right_info_.subscribe(nh, "/stereo/right/camera_info", q);
    sync_ = std::make_unique<message_filters::Synchronizer<Policy>>(
        Policy(params_.queue_size), sub_left_, sub_right_, sub_left_mask_, sub_right_mask_, sub_depth_, sub_mesh_,
        sub_left_info_, sub_right_info_);
    sync_->registerCallback(&SceneFlowNodelet::callback, this);
    if (params_.difference == "forward")
      flush_timer_ = nh.createWallTimer(ros::WallDuration(params_.flush_timeout), &SceneFlowNodelet::flushCb, this,
                                        /*oneshot=*/true, /*autostart=*/false);
    NODELET_INFO("scene_flow: flow %s, mask_mode %s, %s difference", params_.flow.method.c_str(),
                 params_.flow.mask_mode.c_str(), params_.difference.c_str());
  }

  // Runtime changes: applied when valid, otherwise logged and the previous values kept.
  void configCb(SceneFlowConfig& c, uint32_t) {
    std::lock_guard<std::mutex> lock(mutex_);
    SceneFlowNodeParams p = params_;
    p.flow.method = c.flow_method;
    p.flow.mask_mode = c.mask_mode;
    p.flow.mask_dilate = c.mask_dilate;
    p.flow.weight_radius = c.weight_radius;
    p.flow.fb_sigma = c.fb_sigma;
    p.flow.fb_max_error = c.fb_max_error;
    p.flow.vr_iterations = c.vr_iterations;
    p.scene.use_left = c.use_left;
    p.scene.use_right = c.use_right;
    p.scene.depth_tolerance = c.depth_tolerance;
    p.scene.discontinuity_threshold = c.discontinuity_threshold;
    p.scene.discontinuity_radius = c.discontinuity_radius;
    p.scene.depth_fit = c.depth_fit;
    p.scene.max_outlier_fraction = c.max_outlier_fraction;
    p.scene.min_confidence = c.min_confidence;
    p.scene.max_camera_disagreement = c.max_camera_disagreement;
    p.scene.max_speed = c.max_speed;
    const std::string problem = p.validate();
    if (!problem.empty()) {
      NODELET_ERROR("scene_flow: reconfigure rejected (%s); previous values kept", problem.c_str());
      return;
    }
    params_ = p;
  }

  // 8-bit image of a camera (a copy: frames outlive their messages), or empty with the reason.
  static cv::Mat toImage(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
    try {
      if (msg->encoding == enc::RGB8 || msg->encoding == enc::BGR8 || msg->encoding == enc::MONO8)
        return cv_bridge::toCvShare(msg)->image.clone();
      if (msg->encoding == enc::RGBA8 || msg->encoding == enc::BGRA8)
        return cv_bridge::toCvCopy(msg, enc::RGB8)->image;
    } catch (const cv_bridge::Exception& e) {
      *why = e.what();
      return cv::Mat();
    }
    *why = "unsupported image encoding " + msg->encoding;
    return cv::Mat();
  }

  void callback(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right,
                const sensor_msgs::ImageConstPtr& left_mask, const sensor_msgs::ImageConstPtr& right_mask,
                const sensor_msgs::ImageConstPtr& depth, const fluid_in_video::MeshConstPtr& mesh_msg,
                const sensor_msgs::CameraInfoConstPtr& left_info, const sensor_msgs::CameraInfoConstPtr& right_info) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    auto frame = std::make_shared<Frame>();
    frame->stamp = mesh_msg->header.stamp;
    frame->mesh_header = mesh_msg->header;
    std::string why;
    if (!fiv::msgToMesh(*mesh_msg, &frame->mesh, &why)) {
      // Nothing sensible can be published for a broken mesh: count and log it.
      NODELET_ERROR_THROTTLE(10, "scene_flow: invalid /fiv/visible_mesh at %.3f: %s; frame dropped",
                             frame->stamp.toSec(), why.c_str());
      reporter_.dropped(frame->stamp);
      return;
    }
    if (mesh_msg->header.frame_id != "stereo_left_optical" && !mesh_msg->header.frame_id.empty())
      NODELET_WARN_ONCE("scene_flow: visible mesh in frame '%s', expected stereo_left_optical (used as is)",
                        mesh_msg->header.frame_id.c_str());
    frame->usable = readInputs(left, right, left_mask, right_mask, depth, left_info, right_info, frame.get(), &why);
    if (!frame->usable)
      NODELET_ERROR_THROTTLE(10, "scene_flow: frame %.3f published unmeasured: %s", frame->stamp.toSec(), why.c_str());

    if (prev_ && !(frame->stamp > prev_->stamp)) {
      NODELET_WARN_THROTTLE(10, "scene_flow: stamp %.3f not after the previous %.3f; sequence restarted",
                            frame->stamp.toSec(), prev_->stamp.toSec());
      prev_.reset();
    }
    if (prev_ && (frame->stamp - prev_->stamp).toSec() > params_.max_frame_gap) prev_.reset();
    const bool pair = prev_ && prev_->usable && frame->usable && prev_->camera.width == frame->camera.width &&
                      prev_->camera.height == frame->camera.height;

    if (params_.difference == "backward") {
      if (pair) processPair(*frame, *prev_, /*publish_flow_of_b=*/true);
      else publishUnmeasured(*frame, prev_ ? "predecessor unusable" : "first frame of a sequence");
    } else {
      if (pending_ && !pending_->published) {
        if (pair) processPair(*pending_, *frame, /*publish_flow_of_b=*/false);
        else publishUnmeasured(*pending_, "no usable successor");
      }
      pending_ = frame;
      flush_timer_.stop();
      flush_timer_.setPeriod(ros::WallDuration(params_.flush_timeout));
      flush_timer_.start();
    }
    prev_ = frame;
    reporter_.done(frame->stamp);
  }

  bool readInputs(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right,
                  const sensor_msgs::ImageConstPtr& left_mask, const sensor_msgs::ImageConstPtr& right_mask,
                  const sensor_msgs::ImageConstPtr& depth, const sensor_msgs::CameraInfoConstPtr& left_info,
                  const sensor_msgs::CameraInfoConstPtr& right_info, Frame* f, std::string* why) {
    if (!fiv::cameraInfoToStereoCamera(*left_info, *right_info, &f->camera, why)) return false;
    f->left = toImage(left, why);
    if (f->left.empty()) return false;
    f->right = toImage(right, why);
    if (f->right.empty()) return false;
    if (left_mask->encoding != enc::MONO8 || right_mask->encoding != enc::MONO8) {
      *why = "masks must be mono8 (got " + left_mask->encoding + ", " + right_mask->encoding + ")";
      return false;
    }
    if (depth->encoding != enc::TYPE_32FC1) {
      *why = "depth must be 32FC1 (got " + depth->encoding + ")";
      return false;
    }
    try {
      f->left_mask = cv_bridge::toCvCopy(left_mask)->image;
      f->right_mask = cv_bridge::toCvCopy(right_mask)->image;
      f->sf.depth = cv_bridge::toCvCopy(depth)->image;
    } catch (const cv_bridge::Exception& e) {
      *why = e.what();
      return false;
    }
    const cv::Size size(f->camera.width, f->camera.height);
    for (const cv::Mat* m : {&f->left, &f->right, &f->left_mask, &f->right_mask, &f->sf.depth})
      if (m->size() != size) {
        *why = "image sizes differ from camera_info (" + std::to_string(size.width) + "x" +
               std::to_string(size.height) + ")";
        return false;
      }
    if (f->left.type() != f->right.type()) {
      *why = "left and right images have different encodings";
      return false;
    }
    f->sf.left_mask = f->left_mask;
    f->sf.right_mask = f->right_mask;
    fiv::flow::prepareSceneFlowFrame(f->camera, &f->sf);
    return true;
  }

  // Velocities of frame a's mesh from a to b (b later in forward mode, earlier in backward
  // mode). Publishes frame a's scene flow, and the t -> t+1 flows of the earlier frame.
  void processPair(Frame& a, const Frame& b, bool earlier_is_b) {
    fiv::flow::FlowResult fl, fr;
    try {
      fl = fiv::flow::computeFlow(a.left, b.left, a.left_mask, b.left_mask, params_.flow);
      fr = fiv::flow::computeFlow(a.right, b.right, a.right_mask, b.right_mask, params_.flow);
    } catch (const std::exception& e) {
      NODELET_ERROR_THROTTLE(10, "scene_flow: optical flow failed at %.3f: %s", a.stamp.toSec(), e.what());
      publishUnmeasured(a, "optical flow failed");
      return;
    }
    const double dt = (b.stamp - a.stamp).toSec();
    fiv::Mesh mesh = a.mesh;
    fiv::flow::SceneFlowStats st;
    try {
      st = fiv::flow::computePartialSceneFlow(a.camera, a.sf, b.sf, {fl.flow, fl.confidence},
                                              {fr.flow, fr.confidence}, dt, params_.scene, &mesh);
    } catch (const std::exception& e) {
      NODELET_ERROR_THROTTLE(10, "scene_flow: scene flow failed at %.3f: %s", a.stamp.toSec(), e.what());
      publishUnmeasured(a, "scene flow failed");
      return;
    }
    NODELET_DEBUG("scene_flow %.3f: %d/%d measured (both %d, left %d, right %d), rejected: hidden %d, "
                  "discontinuity %d, confidence %d, disagreement %d", a.stamp.toSec(), st.measured, st.vertices,
                  st.measured_both, st.measured_left_only, st.measured_right_only, st.rejected_not_visible,
                  st.rejected_discontinuity, st.rejected_confidence, st.rejected_disagreement);
    // Flow topics carry t -> t+1 at the stamp of t: in backward mode that is b -> a (the
    // backward field of the a -> b computation), stamped b.
    std_msgs::Header fh = a.mesh_header;
    if (earlier_is_b) {
      fh.stamp = b.stamp;
      publishFlow(fh, fl.backward, fr.backward);
    } else {
      publishFlow(fh, fl.flow, fr.flow);
    }
    publishMesh(a, mesh);
  }

  void publishFlow(const std_msgs::Header& h, const cv::Mat& left, const cv::Mat& right) {
    std_msgs::Header lh = h, rh = h;
    lh.frame_id = "stereo_left_optical";
    rh.frame_id = "stereo_right_optical";
    if (!left.empty()) pub_left_flow_.publish(cv_bridge::CvImage(lh, enc::TYPE_32FC2, left).toImageMsg());
    if (!right.empty()) pub_right_flow_.publish(cv_bridge::CvImage(rh, enc::TYPE_32FC2, right).toImageMsg());
  }

  void publishUnmeasured(Frame& f, const char* reason) {
    NODELET_DEBUG("scene_flow %.3f: published unmeasured (%s)", f.stamp.toSec(), reason);
    fiv::Mesh mesh = f.mesh;
    mesh.velocities.assign(mesh.positions.size(), Eigen::Vector3f::Zero());
    mesh.visible.assign(mesh.positions.size(), 0);
    publishMesh(f, mesh);
  }

  void publishMesh(Frame& f, const fiv::Mesh& mesh) {
    fluid_in_video::Mesh out;
    fiv::meshToMsg(mesh, &out);
    out.header = f.mesh_header;
    pub_scene_flow_.publish(out);
    f.published = true;
    if (pub_marker_.getNumSubscribers() > 0) {
      fiv::Mesh measured;
      for (std::size_t i = 0; i < mesh.positions.size(); ++i)
        if (mesh.visible[i]) {
          measured.positions.push_back(mesh.positions[i]);
          measured.velocities.push_back(mesh.velocities[i]);
        }
      visualization_msgs::Marker m;
      fiv::velocitiesToMarker(measured, params_.marker_stride, static_cast<float>(params_.marker_scale), &m);
      m.header = f.mesh_header;
      m.ns = "scene_flow";
      pub_marker_.publish(m);
    }
  }

  void flushCb(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_ && !pending_->published) {
      NODELET_INFO("scene_flow: no pair for %.1f s: last frame %.3f flushed unmeasured", params_.flush_timeout,
                   pending_->stamp.toSec());
      publishUnmeasured(*pending_, "flush timeout");
    }
  }

  SceneFlowNodeParams params_;
  fiv::StageReporter reporter_;
  ros::Publisher pub_left_flow_, pub_right_flow_, pub_scene_flow_, pub_marker_;
  message_filters::Subscriber<Image> sub_left_, sub_right_, sub_left_mask_, sub_right_mask_, sub_depth_;
  message_filters::Subscriber<fluid_in_video::Mesh> sub_mesh_;
  message_filters::Subscriber<Info> sub_left_info_, sub_right_info_;
  std::unique_ptr<message_filters::Synchronizer<Policy>> sync_;
  ros::WallTimer flush_timer_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<SceneFlowConfig>> reconfigure_;
  std::mutex mutex_;
  std::shared_ptr<Frame> prev_;     // the last frame received
  std::shared_ptr<Frame> pending_;  // forward mode: waiting for its successor
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::SceneFlowNodelet, nodelet::Nodelet)
