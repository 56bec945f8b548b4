// fluid_in_video/Exporter: writes each frame of a run for Blender and Houdini into ~export_dir
// (fiv::exporting::FrameExporter, include/fluid_in_video/export/frame_exporter.h): the object
// meshes (PLY with per-vertex velocity), the liquid's level set (.vdb) and surface (PLY), the
// smoke density (.vdb), the camera (JSON: K, image size, world pose) and, with ~images, the
// camera image (PNG), all transformed into ~world_frame (tf).
// Topics (relative; launch/export.launch remaps them):
//   object_mesh (fluid_in_video/Mesh), fluid_surface (Mesh), fluid_volume (VoxelGrid),
//   camera_info (sensor_msgs/CameraInfo), image (sensor_msgs/Image, with ~images),
//   frame_done (std_msgs/Header: a frame's last message, the video writer's ack) ->
//   ~written (std_msgs/Header): that stamp, once everything of it that arrived before is written.
// Every input comes through this nodelet's single-threaded queue in arrival order; in one manager
// the outputs of a frame are published before the writer's ack of it, so ~written is the
// lockstep player's ack when exporting (launch/pipeline.launch export_dir:=).
// Parameters (private): export_dir (required), world_frame ("fiv_world"), images (true),
//   vdb_half_width (3 voxels), queue_size (100), tf_timeout (2.0 s, wall).
#include "fluid_in_video/export/frame_exporter.h"
#include "fiv_ros/camera_conversions.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/stage_reporter.h"
#include "fiv_ros/tf_lookup.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/VoxelGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Header.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <map>
#include <memory>
#include <string>

namespace fiv {

struct ExportNodeletParams {
  exporting::ExportParams core;
  bool images = true;
  int queue_size = 100;
  double tf_timeout = 2.0;  // s (wall) to wait for a transform before the message is dropped
  std::string validate() const {
    const std::string e = core.validate();
    if (!e.empty()) return e == "export dir is empty" ? "~export_dir is not set" : e;
    if (queue_size < 1) return "~queue_size must be >= 1";
    if (tf_timeout < 0) return "~tf_timeout must be >= 0 s";
    return "";
  }
};

ExportNodeletParams loadExportParams(const ros::NodeHandle& pnh) {
  ExportNodeletParams p;
  pnh.param("export_dir", p.core.dir, p.core.dir);
  pnh.param("world_frame", p.core.world_frame, p.core.world_frame);
  double hw = p.core.vdb_half_width;
  pnh.param("vdb_half_width", hw, hw);
  p.core.vdb_half_width = static_cast<float>(hw);
  pnh.param("images", p.images, p.images);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("tf_timeout", p.tf_timeout, p.tf_timeout);
  return p;
}

class ExportNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    p_ = loadExportParams(pnh);
    reporter_.init(nh, "export");
    // The acks go through even when nothing can be exported, so that the run does not stall.
    written_pub_ = pnh.advertise<std_msgs::Header>("written", 100);
    subs_.push_back(nh.subscribe("frame_done", p_.queue_size > 0 ? p_.queue_size : 100, &ExportNodelet::onFrameDone, this));
    std::string invalid = p_.validate();
    if (invalid.empty()) {
      exporter_ = std::make_unique<exporting::FrameExporter>(p_.core);
      invalid = exporter_->error();
    }
    if (!invalid.empty()) {
      NODELET_FATAL("export: %s; not exporting (frames are acked all the same)", invalid.c_str());
      exporter_.reset();
      return;
    }
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    const int q = p_.queue_size;
    subs_.push_back(nh.subscribe("object_mesh", q, &ExportNodelet::onObjects, this));
    subs_.push_back(nh.subscribe("fluid_surface", q, &ExportNodelet::onSurface, this));
    subs_.push_back(nh.subscribe("fluid_volume", q, &ExportNodelet::onVolume, this));
    subs_.push_back(nh.subscribe("camera_info", q, &ExportNodelet::onCameraInfo, this));
    if (p_.images) subs_.push_back(nh.subscribe("image", q, &ExportNodelet::onImage, this));
    NODELET_INFO("export: every frame into %s (%s frame%s)", p_.core.dir.c_str(), p_.core.world_frame.c_str(),
                 p_.images ? ", with images" : "");
  }

  // world <- frame (a frame without a name is taken as the world's).
  bool worldFrom(const std::string& frame, const ros::Time& stamp, Eigen::Isometry3d* world_from, std::string* error) {
    if (frame.empty()) return (world_from->setIdentity(), true);
    return lookupPose(*tf_buffer_, p_.core.world_frame, frame, stamp, p_.tf_timeout, world_from, error);
  }

  // A mesh in the world frame; false (logged, counted with `reason`) when it cannot be had.
  bool worldMesh(const fluid_in_video::Mesh& msg, const char* what, Mesh* mesh) {
    std::string error;
    Eigen::Isometry3d world_from;
    if (!msgToMesh(msg, mesh, &error)) {
      fail(msg.header.stamp, std::string("invalid ") + what, error);
      return false;
    }
    if (!worldFrom(msg.header.frame_id, msg.header.stamp, &world_from, &error)) {
      fail(msg.header.stamp, "no transform to the world frame", error);
      return false;
    }
    transformMesh(world_from.linear().cast<float>(), world_from.translation().cast<float>(), mesh);
    return true;
  }

  void fail(const ros::Time& stamp, const std::string& reason, const std::string& detail) {
    NODELET_ERROR_THROTTLE(5.0, "export: frame %.6f: %s: %s", stamp.toSec(), reason.c_str(), detail.c_str());
    reporter_.dropped(stamp, reason);
  }
  void check(const ros::Time& stamp, const std::string& error) {
    if (!error.empty()) fail(stamp, "write failed", error);
  }
  // Write time per frame, reported with the frame's ack.
  struct Timer {
    Timer(ExportNodelet* n, const ros::Time& s) : node(n), stamp(s), t0(ros::WallTime::now()) {}
    ~Timer() { node->busy_ms_[stamp] += (ros::WallTime::now() - t0).toSec() * 1e3; }
    ExportNodelet* node;
    ros::Time stamp;
    ros::WallTime t0;
  };

  void onObjects(const fluid_in_video::Mesh::ConstPtr& msg) {
    Timer timer(this, msg->header.stamp);
    Mesh mesh;
    if (worldMesh(*msg, "object mesh", &mesh)) check(msg->header.stamp, exporter_->writeObjects(msg->header.stamp.toSec(), mesh));
  }

  void onSurface(const fluid_in_video::Mesh::ConstPtr& msg) {
    Timer timer(this, msg->header.stamp);
    Mesh mesh;
    if (worldMesh(*msg, "liquid surface", &mesh))
      check(msg->header.stamp, exporter_->writeLiquidSurface(msg->header.stamp.toSec(), mesh));
  }

  void onVolume(const fluid_in_video::VoxelGrid::ConstPtr& msg) {
    Timer timer(this, msg->header.stamp);
    VoxelGrid grid;
    std::string error;
    if (!msgToVoxelGrid(*msg, &grid, &error)) return fail(msg->header.stamp, "invalid fluid grid", error);
    if (!msg->header.frame_id.empty() && msg->header.frame_id != p_.core.world_frame)
      return fail(msg->header.stamp, "fluid grid not in the world frame",
                  msg->header.frame_id + " (an axis-aligned grid is exported in " + p_.core.world_frame + " only)");
    check(msg->header.stamp, exporter_->writeFluidGrid(msg->header.stamp.toSec(), grid));
  }

  void onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
    Timer timer(this, msg->header.stamp);
    exporting::CameraExport c;
    StereoCamera cam;  // the rectified image's intrinsics (P) when given, as the compositor projects with them
    cameraInfoToLeftCamera(*msg, &cam);
    c.width = cam.width;
    c.height = cam.height;
    c.K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
    c.camera_frame = msg->header.frame_id;
    std::string error;
    if (!worldFrom(msg->header.frame_id, msg->header.stamp, &c.world_from_camera, &error))
      return fail(msg->header.stamp, "no transform to the world frame", error);
    check(msg->header.stamp, exporter_->writeCamera(msg->header.stamp.toSec(), c));
  }

  void onImage(const sensor_msgs::Image::ConstPtr& msg) {
    Timer timer(this, msg->header.stamp);
    cv_bridge::CvImageConstPtr img;
    try {
      img = cv_bridge::toCvShare(msg, msg->encoding == sensor_msgs::image_encodings::MONO8
                                          ? sensor_msgs::image_encodings::MONO8
                                          : sensor_msgs::image_encodings::RGB8);
    } catch (const cv_bridge::Exception& e) {
      return fail(msg->header.stamp, "image not convertible", e.what());
    }
    check(msg->header.stamp, exporter_->writeImage(msg->header.stamp.toSec(), img->image));
  }

  void onFrameDone(const std_msgs::Header::ConstPtr& msg) {
    auto it = busy_ms_.find(msg->stamp);
    reporter_.done(msg->stamp, it == busy_ms_.end() ? 0.0 : it->second);
    busy_ms_.erase(busy_ms_.begin(), it == busy_ms_.end() ? busy_ms_.lower_bound(msg->stamp) : std::next(it));
    written_pub_.publish(*msg);
  }

  ExportNodeletParams p_;
  std::unique_ptr<exporting::FrameExporter> exporter_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher written_pub_;
  std::map<ros::Time, double> busy_ms_;  // stamp -> ms spent writing it
  StageReporter reporter_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::ExportNodelet, nodelet::Nodelet)
