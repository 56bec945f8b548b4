// Emitter markers (interactive authoring): one 6-DOF rviz interactive marker per fluid
// emitter of the scene YAML (the `emitters` list the fluid nodelet reads, loaded into this
// nodelet's private namespace), with a context menu entry "enabled" to toggle it.
//   out: fluid/emitters (visualization_msgs/MarkerArray, latched, in `frame`): marker id i =
//        emitter i, ns "fiv_emitters", type ARROW, pose.position = emitter position, pose
//        orientation's x-axis = emitter direction, action ADD = enabled / DELETE = disabled; the
//        whole set after every edit. The fluid nodelet applies it to its running solver.
//        stats (stage "authoring": one frame per published edit, drops = rejected edits).
//   interactive marker server: `server_name` (rviz: InteractiveMarkers display, topic
//        <manager namespace>/<server_name>/update).
#include "fiv_ros/xmlrpc_params.h"
#include "fiv_ros/stage_reporter.h"

#include <interactive_markers/interactive_marker_server.h>
#include <interactive_markers/menu_handler.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <visualization_msgs/InteractiveMarker.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fiv {

namespace {


// Rotation whose x-axis is d (unit), the rest chosen minimally (from x to d).
Eigen::Quaterniond orientationFromDirection(const Eigen::Vector3d& d) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), d.normalized());
}

}  // namespace

class EmitterMarkersNodelet : public nodelet::Nodelet {
 private:
  struct Item {
    Eigen::Vector3d position{0, 0, 1};
    Eigen::Vector3d direction{0, 0, -1};
    double radius = 0.08;  // m
    double speed = 1.0;    // m/s
    bool enabled = true;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("frame", frame_, frame_);
    pnh.param<std::string>("server_name", server_name_, server_name_);
    pnh.param("scale", scale_, scale_);
    pnh.param("clamp_to_domain", clamp_to_domain_, clamp_to_domain_);
    reporter_.init(nh, "authoring");
    have_domain_ = false;
    XmlRpc::XmlRpcValue v;
    if (pnh.getParam("domain_min", v) && readVec3(v, &domain_min_) && pnh.getParam("domain_max", v) &&
        readVec3(v, &domain_max_))
      have_domain_ = true;
    std::string err = loadEmitters(pnh);
    pub_ = nh.advertise<visualization_msgs::MarkerArray>("fluid/emitters", 1, true);
    // Its own spinner thread: feedback does not wait for the manager's queues.
    server_ = std::make_unique<interactive_markers::InteractiveMarkerServer>(server_name_, "", true);
    if (!err.empty()) {
      NODELET_ERROR("authoring: scene emitters unusable: %s; no emitter markers", err.c_str());
      reporter_.dropped(ros::Time::now());
      items_.clear();
    }
    if (items_.empty())
      NODELET_WARN("authoring: the scene has no emitters (param %s/emitters): nothing to edit",
                   pnh.getNamespace().c_str());
    // One menu per marker: a menu entry's check mark is per handler, not per marker.
    menus_.resize(items_.size());
    for (auto& menu : menus_)
      menu_entry_ = menu.insert("enabled", [this](const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) {
        onFeedback(f);
      });
    for (std::size_t i = 0; i < items_.size(); ++i) insertMarker(i);
    server_->applyChanges();
    publish();  // the initial set (latched), equal to the scene: the fluid nodelet's state is unchanged
    NODELET_INFO("authoring: %zu emitter markers in %s on %s", items_.size(), frame_.c_str(),
                 ros::names::resolve(server_name_).c_str());
  }

  // The fluid nodelet's scene format: emitters: [ {position, direction, radius, speed, ...}, ... ].
  std::string loadEmitters(ros::NodeHandle& pnh) {
    XmlRpc::XmlRpcValue list;
    if (!pnh.getParam("emitters", list)) return "";
    if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) return "emitters must be a list";
    for (int i = 0; i < list.size(); ++i) {
      if (list[i].getType() != XmlRpc::XmlRpcValue::TypeStruct) return "emitters[" + std::to_string(i) + "] is not a dict";
      Item it;
      if (list[i].hasMember("position") && !readVec3(list[i]["position"], &it.position))
        return "emitters[" + std::to_string(i) + "].position must be [x, y, z]";
      if (list[i].hasMember("direction") && !readVec3(list[i]["direction"], &it.direction))
        return "emitters[" + std::to_string(i) + "].direction must be [x, y, z]";
      if (!it.position.allFinite() || !(it.direction.norm() > 1e-9) || !it.direction.allFinite())
        return "emitters[" + std::to_string(i) + "]: position must be finite and direction non-zero";
      it.direction.normalize();
      it.radius = readNum(list[i], "radius", it.radius);
      it.speed = readNum(list[i], "speed", it.speed);
      items_.push_back(it);
    }
    return "";
  }

  static std::string name(std::size_t i) { return "emitter_" + std::to_string(i); }

  void insertMarker(std::size_t i) {
    const Item& it = items_[i];
    visualization_msgs::InteractiveMarker im;
    im.header.frame_id = frame_;
    im.name = name(i);
    im.description = name(i) + (it.enabled ? "" : " (off)");
    im.scale = float(scale_);
    setPose(it, &im.pose);

    // The emitter itself: an arrow along its direction and its disc, green (on) or grey (off).
    visualization_msgs::InteractiveMarkerControl body;
    body.name = "body";
    body.always_visible = true;
    body.interaction_mode = visualization_msgs::InteractiveMarkerControl::MENU;
    visualization_msgs::Marker arrow;
    arrow.type = visualization_msgs::Marker::ARROW;
    arrow.scale.x = std::max(0.1, 0.6 * scale_);
    arrow.scale.y = arrow.scale.z = std::max(0.02, 0.5 * it.radius);
    arrow.pose.orientation.w = 1.0;
    visualization_msgs::Marker disc;
    disc.type = visualization_msgs::Marker::CYLINDER;  // axis z -> turned onto x
    disc.scale.x = disc.scale.y = 2 * it.radius;
    disc.scale.z = 0.01;
    disc.pose.orientation.y = std::sqrt(0.5);
    disc.pose.orientation.w = std::sqrt(0.5);
    for (visualization_msgs::Marker* m : {&arrow, &disc}) {
      m->color.r = it.enabled ? 0.1f : 0.5f;
      m->color.g = it.enabled ? 0.8f : 0.5f;
      m->color.b = it.enabled ? 0.3f : 0.5f;
      m->color.a = it.enabled ? 1.0f : 0.5f;
    }
    body.markers.push_back(arrow);
    body.markers.push_back(disc);
    im.controls.push_back(body);

    // 6-DOF: move along and rotate about each axis of the marker's frame.
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      visualization_msgs::InteractiveMarkerControl c;
      // A control acts along / about its own x-axis: identity, or x turned onto z (y) or y (z).
      c.orientation.w = std::sqrt(0.5);
      c.orientation.x = a == 0 ? std::sqrt(0.5) : 0.0;
      c.orientation.y = a == 2 ? std::sqrt(0.5) : 0.0;
      c.orientation.z = a == 1 ? std::sqrt(0.5) : 0.0;
      c.name = std::string("move_") + axes[a];
      c.interaction_mode = visualization_msgs::InteractiveMarkerControl::MOVE_AXIS;
      im.controls.push_back(c);
      c.name = std::string("rotate_") + axes[a];
      c.interaction_mode = visualization_msgs::InteractiveMarkerControl::ROTATE_AXIS;
      im.controls.push_back(c);
    }
    server_->insert(im, [this](const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) { onFeedback(f); });
    menus_[i].setCheckState(menu_entry_, it.enabled ? interactive_markers::MenuHandler::CHECKED
                                                    : interactive_markers::MenuHandler::UNCHECKED);
    menus_[i].apply(*server_, im.name);
  }

  void setPose(const Item& it, geometry_msgs::Pose* pose) const {
    pose->position.x = it.position.x();
    pose->position.y = it.position.y();
    pose->position.z = it.position.z();
    const Eigen::Quaterniond q = orientationFromDirection(it.direction);
    pose->orientation.x = q.x();
    pose->orientation.y = q.y();
    pose->orientation.z = q.z();
    pose->orientation.w = q.w();
  }

  void onFeedback(const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time now = ros::Time::now();
    std::size_t i = items_.size();
    for (std::size_t k = 0; k < items_.size(); ++k)
      if (f->marker_name == name(k)) i = k;
    if (i == items_.size()) {
      NODELET_ERROR_THROTTLE(5, "authoring: feedback for unknown marker '%s' ignored", f->marker_name.c_str());
      reporter_.dropped(now);
      return;
    }
    Item& it = items_[i];
    if (f->event_type == visualization_msgs::InteractiveMarkerFeedback::MENU_SELECT && f->menu_entry_id == menu_entry_) {
      it.enabled = !it.enabled;
      NODELET_INFO("authoring: %s %s", name(i).c_str(), it.enabled ? "enabled" : "disabled");
      insertMarker(i);  // colour and check mark
      server_->applyChanges();
    } else if (f->event_type == visualization_msgs::InteractiveMarkerFeedback::POSE_UPDATE ||
               f->event_type == visualization_msgs::InteractiveMarkerFeedback::MOUSE_UP) {
      if (!f->header.frame_id.empty() && f->header.frame_id != frame_) {
        NODELET_ERROR_THROTTLE(5, "authoring: feedback in frame '%s', expected '%s' (rviz fixed frame): ignored",
                               f->header.frame_id.c_str(), frame_.c_str());
        reporter_.dropped(now);
        return;
      }
      const auto& p = f->pose;
      Eigen::Vector3d pos(p.position.x, p.position.y, p.position.z);
      Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
      if (!pos.allFinite() || !(q.norm() > 1e-9)) {
        NODELET_ERROR_THROTTLE(5, "authoring: non-finite pose for %s ignored", name(i).c_str());
        reporter_.dropped(now);
        return;
      }
      bool clamped = false;
      if (clamp_to_domain_ && have_domain_) {
        const Eigen::Vector3d c = pos.cwiseMax(domain_min_).cwiseMin(domain_max_);
        clamped = (c - pos).norm() > 0;
        pos = c;
      }
      const Eigen::Vector3d dir = q.normalized() * Eigen::Vector3d::UnitX();
      if ((pos - it.position).norm() < 1e-9 && (dir - it.direction).norm() < 1e-9) return;  // no change
      it.position = pos;
      it.direction = dir;
      if (clamped) {  // snap the marker back into the fluid domain
        geometry_msgs::Pose snapped;
        setPose(it, &snapped);
        server_->setPose(name(i), snapped);
        server_->applyChanges();
      }
    } else {
      return;  // mouse down, button click: nothing changed
    }
    publish();
    reporter_.done(now);
  }

  void publish() {
    visualization_msgs::MarkerArray out;
    const ros::Time now = ros::Time::now();
    for (std::size_t i = 0; i < items_.size(); ++i) {
      const Item& it = items_[i];
      visualization_msgs::Marker m;
      m.header.frame_id = frame_;
      m.header.stamp = now;
      m.ns = "fiv_emitters";
      m.id = int(i);
      m.type = visualization_msgs::Marker::ARROW;
      m.action = it.enabled ? visualization_msgs::Marker::ADD : visualization_msgs::Marker::DELETE;
      setPose(it, &m.pose);
      m.scale.x = std::max(0.05, 0.2 * it.speed);  // arrow length ~ distance travelled in 0.2 s
      m.scale.y = m.scale.z = std::max(0.01, it.radius);
      m.color.r = 0.1f;
      m.color.g = 0.5f;
      m.color.b = 1.0f;
      m.color.a = 0.8f;
      out.markers.push_back(m);
    }
    pub_.publish(out);
  }

  std::string frame_ = "fiv_world";
  std::string server_name_ = "fiv_emitters";
  double scale_ = 0.3;  // m, size of the marker's handles
  bool clamp_to_domain_ = true;
  bool have_domain_ = false;
  Eigen::Vector3d domain_min_, domain_max_;
  std::vector<Item> items_;
  std::mutex mutex_;
  std::unique_ptr<interactive_markers::InteractiveMarkerServer> server_;
  std::vector<interactive_markers::MenuHandler> menus_;
  interactive_markers::MenuHandler::EntryHandle menu_entry_ = 0;
  ros::Publisher pub_;
  fiv::StageReporter reporter_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::EmitterMarkersNodelet, nodelet::Nodelet)
