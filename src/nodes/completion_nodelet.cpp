// Completion nodelet (paper §3.4 surface completion, §4.2 velocity completion, §4.3 shape
// prediction). Thin: the algorithm is fiv_core_completion (shape_prediction.h).
//
// Inputs (ExactTime-synchronised per stereo pair), geometry selected by ~input:
//   "scene_flow" (default): /fiv/scene_flow   Mesh: visible mesh, normals, velocities, visible = measured
//   "visible_mesh":         /fiv/visible_mesh Mesh with normals (no velocities: fallback / zero)
//   "points":               /fiv/points       PointCloud2 with x y z normal_x normal_y normal_z (no velocities)
//   "implicit":             ~implicit_topic (/fiv/object_field) fluid_in_video/VoxelGrid, an indicator or
//                           signed-distance field (implicit_input.h); alone, no masks or camera_info:
//                           iso-surface -> closed mesh, velocities by ICP against the previous frame's mesh
//   and (not for implicit) /fiv/left/mask, /fiv/right/mask (mono8), /stereo/left/camera_info, /stereo/right/camera_info.
// Outputs (stamp and frame of the input):
//   /fiv/object_mesh          Mesh: closed, outward, every vertex with a velocity, visible flags.
//                             Several objects = several connected components of this one mesh.
//   /fiv/markers/completion   MarkerArray: the mesh (measured green / completed orange) + velocity arrows
//   /fiv/stats                StageStats
// Bad input (wrong encoding, bad camera_info, broken mesh, too few points, empty mask) is logged
// (throttled, with the reason) and counted; when a previous shape exists, the advected
// prediction is published instead, so that every input frame gets an /fiv/object_mesh.
#include "fluid_in_video/completion/implicit_input.h"
#include "fluid_in_video/completion/shape_prediction.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <message_filters/subscriber.h>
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
#include <visualization_msgs/MarkerArray.h>

#include <memory>
#include <mutex>
#include <string>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;

struct CompletionNodeParams {
  fiv::completion::ShapePredictionParams core;
  std::string input = "scene_flow";  // scene_flow | visible_mesh | points | implicit
  fiv::completion::ImplicitParams implicit;          // input implicit
  std::string implicit_topic = "/fiv/object_field";  // input implicit: VoxelGrid topic
  int queue_size = 10;               // synchroniser queue (frames)
  double max_frame_gap = 2.0;        // s: a larger stamp gap (or a backwards jump) restarts from stereo only
  int marker_stride = 20;            // every n-th vertex gets a velocity arrow
  double marker_scale = 0.2;         // s: arrow length = velocity * scale (m)
  double marker_max_speed = 1.0;     // m/s (unused by the visibility colouring; kept for kSpeed)
  std::string validate() const {
    const std::string e = core.validate();
    if (!e.empty()) return e;
    if (input != "scene_flow" && input != "visible_mesh" && input != "points" && input != "implicit")
      return "input must be scene_flow, visible_mesh, points or implicit";
    const std::string ie = implicit.validate();
    if (!ie.empty()) return "implicit: " + ie;
    if (queue_size < 1) return "queue_size must be >= 1";
    if (!(max_frame_gap > 0)) return "max_frame_gap must be > 0 s";
    if (marker_stride < 1) return "marker_stride must be >= 1";
    return "";
  }
};

// The only place that reads this stage's parameters (defaults = the structs' defaults).
CompletionNodeParams loadCompletionParams(const ros::NodeHandle& pnh) {
  CompletionNodeParams p;
  fiv::completion::ShapePredictionParams& c = p.core;
  pnh.param("input", p.input, p.input);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("max_frame_gap", p.max_frame_gap, p.max_frame_gap);
  pnh.param("marker_stride", p.marker_stride, p.marker_stride);
  pnh.param("marker_scale", p.marker_scale, p.marker_scale);
  // Surface completion (screened Poisson).
  pnh.param("resolution", c.poisson.resolution, c.poisson.resolution);
  pnh.param("padding", c.poisson.padding, c.poisson.padding);
  pnh.param("hidden_depth", c.poisson.hidden_depth, c.poisson.hidden_depth);
  pnh.param("screening", c.poisson.screening, c.poisson.screening);
  pnh.param("cg_tolerance", c.poisson.cg_tolerance, c.poisson.cg_tolerance);
  pnh.param("cg_max_iterations", c.poisson.cg_max_iterations, c.poisson.cg_max_iterations);
  pnh.param("coarse_levels", c.poisson.coarse_levels, c.poisson.coarse_levels);
  int min_points = static_cast<int>(c.poisson.min_points);
  pnh.param("min_points", min_points, min_points);
  c.poisson.min_points = static_cast<std::size_t>(std::max(0, min_points));
  // Viewing-line points.
  pnh.param("viewing_line_step", c.viewing_lines.contour_step, c.viewing_lines.contour_step);
  pnh.param("viewing_line_depth_fraction", c.viewing_lines.depth_fraction, c.viewing_lines.depth_fraction);
  pnh.param("viewing_line_max_samples", c.viewing_lines.max_samples, c.viewing_lines.max_samples);
  pnh.param("viewing_line_weight", c.viewing_lines.weight, c.viewing_lines.weight);
  pnh.param("viewing_lines_every_frame", c.viewing_lines_every_frame, c.viewing_lines_every_frame);
  // Shape prediction.
  pnh.param("use_prediction", c.use_prediction, c.use_prediction);
  pnh.param("carve", c.carve, c.carve);
  pnh.param("predicted_weight", c.predicted_weight, c.predicted_weight);
  pnh.param("stereo_override_depth", c.stereo_override_depth, c.stereo_override_depth);
  pnh.param("stereo_override_px", c.stereo_override_px, c.stereo_override_px);
  pnh.param("visible_radius", c.visible_radius, c.visible_radius);
  int min_stereo = static_cast<int>(c.min_stereo_points);
  pnh.param("min_stereo_points", min_stereo, min_stereo);
  c.min_stereo_points = static_cast<std::size_t>(std::max(0, min_stereo));
  pnh.param("max_prediction_distance", c.max_prediction_distance, c.max_prediction_distance);
  int min_comp = static_cast<int>(c.min_component_vertices);
  pnh.param("min_component_vertices", min_comp, min_comp);
  c.min_component_vertices = static_cast<std::size_t>(std::max(0, min_comp));
  pnh.param("preserve_volume", c.preserve_volume, c.preserve_volume);
  pnh.param("volume_tolerance", c.volume_tolerance, c.volume_tolerance);
  // Velocity completion.
  pnh.param("velocity_match_radius", c.velocity_match_radius, c.velocity_match_radius);
  pnh.param("velocity_laplacian_weight", c.velocity.laplacian_weight, c.velocity.laplacian_weight);
  pnh.param("velocity_tolerance", c.velocity.tolerance, c.velocity.tolerance);
  pnh.param("velocity_max_iterations", c.velocity.max_iterations, c.velocity.max_iterations);
  // Crease prior of the viewing lines.
  pnh.param("crease_prior", c.viewing_lines.crease_prior, c.viewing_lines.crease_prior);
  pnh.param("crease_probe_fraction", c.viewing_lines.crease_probe_fraction, c.viewing_lines.crease_probe_fraction);
  pnh.param("crease_max_bend_deg", c.viewing_lines.crease_max_bend_deg, c.viewing_lines.crease_max_bend_deg);
  pnh.param("crease_min_angle_deg", c.viewing_lines.crease_min_angle_deg, c.viewing_lines.crease_min_angle_deg);
  pnh.param("crease_length_factor", c.viewing_lines.crease_length_factor, c.viewing_lines.crease_length_factor);
  pnh.param("symmetry_prior", c.viewing_lines.symmetry_prior, c.viewing_lines.symmetry_prior);
  pnh.param("symmetry_min_iou", c.viewing_lines.symmetry_min_iou, c.viewing_lines.symmetry_min_iou);
  pnh.param("symmetry_weight", c.viewing_lines.symmetry_weight, c.viewing_lines.symmetry_weight);
  pnh.param("symmetry_min_behind", c.viewing_lines.symmetry_min_behind, c.viewing_lines.symmetry_min_behind);
  pnh.param("symmetry_every_frame", c.symmetry_every_frame, c.symmetry_every_frame);
  // Implicit input.
  pnh.param("implicit_topic", p.implicit_topic, p.implicit_topic);
  pnh.param("implicit_convention", p.implicit.convention, p.implicit.convention);
  pnh.param("implicit_iso", p.implicit.iso, p.implicit.iso);
  pnh.param("implicit_icp_iterations", p.implicit.icp_iterations, p.implicit.icp_iterations);
  pnh.param("implicit_max_match_distance", p.implicit.max_match_distance, p.implicit.max_match_distance);
  p.implicit.max_frame_gap = p.max_frame_gap;
  int imin = static_cast<int>(p.implicit.min_component_vertices);
  pnh.param("min_component_vertices", imin, imin);
  p.implicit.min_component_vertices = static_cast<std::size_t>(std::max(0, imin));
  return p;
}

class CompletionNodelet : public nodelet::Nodelet {
 private:
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using MeshPolicy = message_filters::sync_policies::ExactTime<fluid_in_video::Mesh, Image, Image, Info, Info>;
  using CloudPolicy = message_filters::sync_policies::ExactTime<sensor_msgs::PointCloud2, Image, Image, Info, Info>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadCompletionParams(pnh);
    const std::string problem = params_.validate();
    if (!problem.empty()) {
      NODELET_FATAL("completion: invalid parameters: %s; not starting", problem.c_str());
      return;
    }
    predictor_.setParams(params_.core);
    reporter_.init(nh, "completion");
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("/fiv/object_mesh", 5);
    pub_markers_ = nh.advertise<visualization_msgs::MarkerArray>("/fiv/markers/completion", 2);
    if (params_.input == "implicit") {
      implicit_.setParams(params_.implicit);
      sub_field_ = nh.subscribe(params_.implicit_topic, 5, &CompletionNodelet::fieldCallback, this);
      NODELET_INFO("completion: input implicit (%s, convention %s)", params_.implicit_topic.c_str(),
                   params_.implicit.convention.c_str());
      return;
    }
    const uint32_t q = 2;  // the synchroniser's queue is the one that matters
    sub_left_mask_.subscribe(nh, "/fiv/left/mask", q);
    sub_right_mask_.subscribe(nh, "/fiv/right/mask", q);
    sub_left_info_.subscribe(nh, "/stereo/left/camera_info", q);
    sub_right_info_.subscribe(nh, "/stereo/right/camera_info", q);
    if (params_.input == "points") {
      sub_cloud_.subscribe(nh, "/fiv/points", q);
      sub_cloud_.registerCallback(&CompletionNodelet::countGeometry<sensor_msgs::PointCloud2>, this);
      cloud_sync_ = std::make_unique<message_filters::Synchronizer<CloudPolicy>>(
          CloudPolicy(params_.queue_size), sub_cloud_, sub_left_mask_, sub_right_mask_, sub_left_info_, sub_right_info_);
      cloud_sync_->registerCallback(&CompletionNodelet::cloudCallback, this);
    } else {
      const std::string topic = params_.input == "scene_flow" ? "/fiv/scene_flow" : "/fiv/visible_mesh";
      sub_mesh_.subscribe(nh, topic, q);
      sub_mesh_.registerCallback(&CompletionNodelet::countGeometry<fluid_in_video::Mesh>, this);
      mesh_sync_ = std::make_unique<message_filters::Synchronizer<MeshPolicy>>(
          MeshPolicy(params_.queue_size), sub_mesh_, sub_left_mask_, sub_right_mask_, sub_left_info_, sub_right_info_);
      mesh_sync_->registerCallback(&CompletionNodelet::meshCallback, this);
    }
    watchdog_ = nh.createWallTimer(ros::WallDuration(5.0), &CompletionNodelet::watchdogCb, this);
    NODELET_INFO("completion: input %s, grid %d, prediction %s, carving %s, volume preservation %s",
                 params_.input.c_str(), params_.core.poisson.resolution, params_.core.use_prediction ? "on" : "off",
                 params_.core.carve ? "on" : "off", params_.core.preserve_volume ? "on" : "off");
  }

  template <class M>
  void countGeometry(const boost::shared_ptr<const M>&) {
    std::lock_guard<std::mutex> lock(count_mutex_);
    ++geometry_received_;
  }

  // Geometry that never finds its masks / camera_info (mismatched stamps, a missing topic)
  // would vanish silently in the synchroniser: say so.
  void watchdogCb(const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(count_mutex_);
    const long unmatched = static_cast<long>(geometry_received_) - static_cast<long>(synced_);
    if (unmatched > params_.queue_size + 2) {
      NODELET_WARN_THROTTLE(30, "completion: %ld geometry messages without matching masks/camera_info (exact stamps) so far: "
                                "check /fiv/left/mask, /fiv/right/mask and /stereo/*/camera_info", unmatched);
    }
  }

  static cv::Mat toMask(const sensor_msgs::ImageConstPtr& msg, std::string* why) {
    if (msg->encoding != enc::MONO8 && msg->encoding != enc::TYPE_8UC1) {
      *why = "mask encoding " + msg->encoding + " (mono8 expected)";
      return cv::Mat();
    }
    try {
      return cv_bridge::toCvShare(msg)->image.clone();
    } catch (const cv_bridge::Exception& e) {
      *why = e.what();
      return cv::Mat();
    }
  }

  void meshCallback(const fluid_in_video::MeshConstPtr& mesh_msg, const sensor_msgs::ImageConstPtr& lm,
                    const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                    const sensor_msgs::CameraInfoConstPtr& ri) {
    fiv::completion::CompletionFrame frame;
    std::string why;
    fiv::Mesh mesh;
    if (!fiv::msgToMesh(*mesh_msg, &mesh, &why)) {
      why = "invalid geometry mesh: " + why;
    } else {
      if (!mesh.hasNormals()) computeNormalsFromMesh(&mesh);
      frame.stereo.points = mesh.positions;
      frame.stereo.normals = mesh.normals;
      if (mesh.hasVelocities()) frame.scene_flow = mesh;
    }
    process(mesh_msg->header, frame, why, lm, rm, li, ri);
  }

  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& cloud, const sensor_msgs::ImageConstPtr& lm,
                     const sensor_msgs::ImageConstPtr& rm, const sensor_msgs::CameraInfoConstPtr& li,
                     const sensor_msgs::CameraInfoConstPtr& ri) {
    fiv::completion::CompletionFrame frame;
    std::string why;
    bool has_normals = false;
    for (const auto& f : cloud->fields) has_normals |= f.name == "normal_x";
    if (!has_normals) {
      why = "PointCloud2 without normal_x/normal_y/normal_z fields";
    } else {
      try {
        sensor_msgs::PointCloud2ConstIterator<float> x(*cloud, "x"), n(*cloud, "normal_x");
        std::size_t nan_points = 0, nan_normals = 0;
        for (; x != x.end(); ++x, ++n) {
          // Depth sensors mark pixels without a return with NaN (is_dense false); the core
          // rejects a frame with any non-finite point or normal, so such points are dropped here.
          const Eigen::Vector3f p(x[0], x[1], x[2]), nn(n[0], n[1], n[2]);
          if (!p.allFinite()) { ++nan_points; continue; }
          if (!nn.allFinite() || nn.squaredNorm() < 1e-12f) { ++nan_normals; continue; }
          frame.stereo.points.push_back(p);
          frame.stereo.normals.push_back(nn);
        }
        if (nan_points + nan_normals > 0) {
          // One line for the first such cloud, for each new kind, then at most every 10 s: a
          // sensor's clouds usually all carry some.
          const std::size_t total = frame.stereo.points.size() + nan_points + nan_normals;
          const std::string kind = frame.stereo.points.empty() ? "all" : nan_points && nan_normals ? "both"
                                   : nan_points ? "points" : "normals";
          const ros::WallTime now = ros::WallTime::now();
          if (kind != nan_kind_ || (now - nan_logged_).toSec() > 10.0) {
            NODELET_WARN("completion: frame %.3f: /fiv/points has %zu of %zu points with NaN/Inf coordinates and %zu "
                         "with a NaN/Inf or zero normal: dropped, %zu kept", cloud->header.stamp.toSec(), nan_points,
                         total, nan_normals, frame.stereo.points.size());
            nan_kind_ = kind;
            nan_logged_ = now;
          }
        }
      } catch (const std::exception& e) {
        why = std::string("unreadable PointCloud2: ") + e.what();
        frame.stereo = fiv::completion::OrientedPoints();
      }
    }
    process(cloud->header, frame, why, lm, rm, li, ri);
  }

  // Implicit input: the field alone (no masks / camera_info), one mesh per field message.
  void fieldCallback(const fluid_in_video::VoxelGridConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time stamp = msg->header.stamp;
    fiv::VoxelGrid grid;
    std::string why;
    if (!fiv::msgToVoxelGrid(*msg, &grid, &why)) {
      NODELET_ERROR_THROTTLE(10, "completion: field %.3f dropped: invalid VoxelGrid: %s", stamp.toSec(), why.c_str());
      reporter_.dropped(stamp);
      publishEmpty(msg->header);
      return;
    }
    const fiv::completion::ImplicitResult r = implicit_.process(grid, stamp.toSec());
    if (!r.error.empty()) {
      NODELET_ERROR_THROTTLE(10, "completion: field %.3f not completed: %s", stamp.toSec(), r.error.c_str());
      reporter_.dropped(stamp);
      publishEmpty(msg->header);
      return;
    }
    if (!r.note.empty()) NODELET_INFO_THROTTLE(10, "completion: field %.3f: %s", stamp.toSec(), r.note.c_str());
    std_msgs::Header h = msg->header;
    if (h.frame_id.empty()) h.frame_id = "stereo_left_optical";
    auto out = boost::make_shared<fluid_in_video::Mesh>();
    fiv::meshToMsg(r.mesh, out.get());
    out->header = h;
    pub_mesh_.publish(out);
    reporter_.done(stamp);
  }

  // One output per input stamp, also when a frame could not be completed: an empty mesh says
  // "no object this frame" (the reason is in the log), so downstream stages and the lockstep
  // player never wait for a message that will not come.
  void publishEmpty(const std_msgs::Header& header) {
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    msg->header = header;
    if (msg->header.frame_id.empty()) msg->header.frame_id = "stereo_left_optical";
    pub_mesh_.publish(msg);
  }

  // A mesh without normals (a visible mesh from another stereo node): area-weighted ones,
  // oriented towards the camera by the core.
  static void computeNormalsFromMesh(fiv::Mesh* mesh) { fiv::computeVertexNormals(mesh); }

  void process(const std_msgs::Header& header, fiv::completion::CompletionFrame& frame, std::string why,
               const sensor_msgs::ImageConstPtr& lm, const sensor_msgs::ImageConstPtr& rm,
               const sensor_msgs::CameraInfoConstPtr& li, const sensor_msgs::CameraInfoConstPtr& ri) {
    std::lock_guard<std::mutex> lock(mutex_);
    {
      std::lock_guard<std::mutex> lock2(count_mutex_);
      ++synced_;
    }
    reporter_.begin();
    const ros::Time stamp = header.stamp;
    std::string cam_why;
    if (!fiv::cameraInfoToStereoCamera(*li, *ri, &frame.camera, &cam_why)) {
      NODELET_ERROR_THROTTLE(10, "completion: frame %.3f dropped: camera_info unusable: %s", stamp.toSec(), cam_why.c_str());
      reporter_.dropped(stamp);
      publishEmpty(header);
      return;
    }
    if (!why.empty()) {
      // Geometry unusable: the core sees no stereo points and publishes the prediction if any.
      NODELET_ERROR_THROTTLE(10, "completion: frame %.3f: %s", stamp.toSec(), why.c_str());
      frame.stereo = fiv::completion::OrientedPoints();
      frame.scene_flow = fiv::Mesh();
    }
    std::string mask_why;
    frame.left_mask = toMask(lm, &mask_why);
    if (!mask_why.empty()) NODELET_ERROR_THROTTLE(10, "completion: left %s", mask_why.c_str());
    mask_why.clear();
    frame.right_mask = toMask(rm, &mask_why);
    if (!mask_why.empty()) NODELET_ERROR_THROTTLE(10, "completion: right %s", mask_why.c_str());
    if (have_last_ && (stamp < last_stamp_ || (stamp - last_stamp_).toSec() > params_.max_frame_gap)) {
      NODELET_WARN("completion: stamp jump %.3f -> %.3f s: restarting from stereo only", last_stamp_.toSec(), stamp.toSec());
      predictor_.reset();
    }
    frame.stamp = stamp.toSec();
    const fiv::completion::CompletionOutput out = predictor_.process(frame);
    if (!out.error.empty()) {
      NODELET_ERROR_THROTTLE(5, "completion: frame %.3f not completed: %s%s%s", stamp.toSec(), out.error.c_str(),
                             out.note.empty() ? "" : "; ", out.note.c_str());
      reporter_.dropped(stamp);
      publishEmpty(header);
      return;
    }
    if (out.predicted_only) {
      // The first frame of a run without usable stereo, or of a new reason in such a run
      // (e.g. "stereo far from the prediction", then "stereo missing": the object left), is
      // always named; the rest are throttled.
      const std::string reason = out.note.substr(0, out.note.find('('));
      if (reason != predicting_reason_) NODELET_WARN("completion: frame %.3f: %s", stamp.toSec(), out.note.c_str());
      else NODELET_WARN_THROTTLE(5, "completion: frame %.3f: %s", stamp.toSec(), out.note.c_str());
      predicting_reason_ = reason;
    } else {
      if (!out.note.empty()) NODELET_DEBUG("completion: frame %.3f: %s", stamp.toSec(), out.note.c_str());
      predicting_reason_.clear();
    }
    have_last_ = true;
    last_stamp_ = stamp;

    std_msgs::Header h = header;
    if (h.frame_id.empty()) h.frame_id = "stereo_left_optical";
    auto msg = boost::make_shared<fluid_in_video::Mesh>();
    fiv::meshToMsg(out.mesh, msg.get());
    msg->header = h;
    pub_mesh_.publish(msg);
    if (pub_markers_.getNumSubscribers() > 0) {
      visualization_msgs::MarkerArray arr;
      visualization_msgs::Marker surface, arrows;
      fiv::meshToMarker(out.mesh, fiv::MeshColoring::kVisibility, 1, 1, 1, 0.9f, params_.marker_max_speed, &surface);
      surface.header = h;
      surface.ns = "object_mesh";
      surface.id = 0;
      fiv::velocitiesToMarker(out.mesh, params_.marker_stride, static_cast<float>(params_.marker_scale), &arrows);
      arrows.header = h;
      arrows.ns = "object_velocity";
      arrows.id = 1;
      arr.markers.push_back(surface);
      arr.markers.push_back(arrows);
      pub_markers_.publish(arr);
    }
    NODELET_DEBUG("completion: %.3f: %zu vertices, %zu stereo + %zu viewing-line + %zu predicted points, %ld carved, "
                  "%.1f L, %zu measured velocities, %.0f ms", stamp.toSec(), out.mesh.numVertices(), out.stereo_points,
                  out.viewing_line_points, out.predicted_points, out.carved_nodes, 1e3 * out.volume,
                  out.measured_vertices, out.ms_total);
    reporter_.done(stamp);
  }

  CompletionNodeParams params_;
  fiv::completion::ShapePredictor predictor_;
  fiv::completion::ImplicitCompleter implicit_;
  ros::Subscriber sub_field_;
  fiv::StageReporter reporter_;
  ros::Publisher pub_mesh_, pub_markers_;
  message_filters::Subscriber<fluid_in_video::Mesh> sub_mesh_;
  message_filters::Subscriber<sensor_msgs::PointCloud2> sub_cloud_;
  message_filters::Subscriber<Image> sub_left_mask_, sub_right_mask_;
  message_filters::Subscriber<Info> sub_left_info_, sub_right_info_;
  std::unique_ptr<message_filters::Synchronizer<MeshPolicy>> mesh_sync_;
  std::unique_ptr<message_filters::Synchronizer<CloudPolicy>> cloud_sync_;
  ros::WallTimer watchdog_;
  std::mutex mutex_, count_mutex_;
  unsigned long geometry_received_ = 0, synced_ = 0;
  std::string predicting_reason_;  // why the last frame had no usable stereo ("" = it had)
  std::string nan_kind_;           // which NaNs the last logged cloud had (points, normals, both, all)
  ros::WallTime nan_logged_;       // when
  bool have_last_ = false;
  ros::Time last_stamp_;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::CompletionNodelet, nodelet::Nodelet)
