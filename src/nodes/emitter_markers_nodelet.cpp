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
#include "fiv_ros/emitter_messages.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_reporter.h"
#include "fiv_ros/xmlrpc_params.h"
#include "fluid_in_video/fluid/emitter_authoring.h"
#include "fluid_in_video/fluid/fluid_stage.h"

#include <interactive_markers/interactive_marker_server.h>
#include <interactive_markers/menu_handler.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fiv {

class EmitterMarkersNodelet : public nodelet::Nodelet {
  using Feedback = visualization_msgs::InteractiveMarkerFeedback;
  using Change = fluid::EmitterAuthoring::Change;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("frame", frame_, frame_);
    pnh.param<std::string>("server_name", server_name_, server_name_);
    pnh.param("scale", scale_, scale_);
    bool clamp_to_domain = true;
    pnh.param("clamp_to_domain", clamp_to_domain, clamp_to_domain);
    reporter_.init(nh, "authoring");
    // The fluid nodelet's scene format: emitters: [ {position, direction, radius, speed, ...}, ... ].
    ParamValue list;
    RosParamSource(pnh).lookup("emitters", &list);
    fluid::FluidScene scene;
    const std::string err = fluid::readFluidScene(ParamValue(), list, ParamValue(), &scene);
    authoring_ = fluid::EmitterAuthoring(err.empty() ? scene.emitters : std::vector<fluid::Emitter>());
    XmlRpc::XmlRpcValue v;
    Eigen::Vector3d lo, hi;
    if (clamp_to_domain && pnh.getParam("domain_min", v) && readVec3(v, &lo) && pnh.getParam("domain_max", v) &&
        readVec3(v, &hi))
      authoring_.setDomain(lo, hi);
    pub_ = nh.advertise<visualization_msgs::MarkerArray>("fluid/emitters", 1, true);
    // Its own spinner thread: feedback does not wait for the manager's queues.
    server_ = std::make_unique<interactive_markers::InteractiveMarkerServer>(server_name_, "", true);
    if (!err.empty()) {
      NODELET_ERROR("authoring: scene emitters unusable: %s; no emitter markers", err.c_str());
      reporter_.dropped(ros::Time::now());
    }
    if (authoring_.items().empty())
      NODELET_WARN("authoring: the scene has no emitters (param %s/emitters): nothing to edit",
                   pnh.getNamespace().c_str());
    // One menu per marker: a menu entry's check mark is per handler, not per marker.
    menus_.resize(authoring_.items().size());
    for (auto& menu : menus_)
      menu_entry_ = menu.insert("enabled", [this](const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) {
        onFeedback(f);
      });
    for (std::size_t i = 0; i < authoring_.items().size(); ++i) insertMarker(i);
    server_->applyChanges();
    publish();  // the initial set (latched), equal to the scene: the fluid nodelet's state is unchanged
    NODELET_INFO("authoring: %zu emitter markers in %s on %s", authoring_.items().size(), frame_.c_str(),
                 ros::names::resolve(server_name_).c_str());
  }

  static std::string name(std::size_t i) { return "emitter_" + std::to_string(i); }

  void insertMarker(std::size_t i) {
    const fluid::EmitterAuthoring::Item& it = authoring_.items()[i];
    const visualization_msgs::InteractiveMarker im = emitterInteractiveMarker(
        name(i), frame_, scale_, it.emitter.position, it.emitter.direction, it.emitter.radius, it.enabled);
    server_->insert(im, [this](const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) { onFeedback(f); });
    menus_[i].setCheckState(menu_entry_, it.enabled ? interactive_markers::MenuHandler::CHECKED
                                                    : interactive_markers::MenuHandler::UNCHECKED);
    menus_[i].apply(*server_, im.name);
  }

  void onFeedback(const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time now = ros::Time::now();
    std::size_t i = 0;
    while (i < authoring_.items().size() && f->marker_name != name(i)) ++i;
    std::string why;
    if (i == authoring_.items().size()) {
      why = "feedback for unknown marker '" + f->marker_name + "' ignored";
    } else if (f->event_type == Feedback::MENU_SELECT && f->menu_entry_id == menu_entry_) {
      NODELET_INFO("authoring: %s %s", name(i).c_str(), authoring_.toggle(i) ? "enabled" : "disabled");
      insertMarker(i);  // colour and check mark
      server_->applyChanges();
    } else if (f->event_type != Feedback::POSE_UPDATE && f->event_type != Feedback::MOUSE_UP) {
      return;  // mouse down, button click: nothing changed
    } else if (!f->header.frame_id.empty() && f->header.frame_id != frame_) {
      why = "feedback in frame '" + f->header.frame_id + "', expected '" + frame_ + "' (rviz fixed frame): ignored";
    } else {
      Eigen::Vector3d position, direction;
      if (!poseToEmitter(f->pose, &position, &direction)) why = "non-finite pose for " + name(i) + " ignored";
      const Change c = why.empty() ? authoring_.move(i, position, direction, &why) : Change::kNone;
      if (c == Change::kNone && why.empty()) return;  // no change
      if (c == Change::kClamped) {  // snap the marker back into the fluid domain
        const fluid::Emitter& e = authoring_.items()[i].emitter;
        server_->setPose(name(i), emitterPose(e.position, e.direction));
        server_->applyChanges();
      }
    }
    if (!why.empty()) {
      NODELET_ERROR_THROTTLE(5, "authoring: %s", why.c_str());
      return reporter_.dropped(now);
    }
    publish();
    reporter_.done(now);
  }

  void publish() {
    visualization_msgs::MarkerArray out;
    const ros::Time now = ros::Time::now();
    for (std::size_t i = 0; i < authoring_.items().size(); ++i) {
      const fluid::EmitterAuthoring::Item& it = authoring_.items()[i];
      out.markers.push_back(emitterMarker(int(i), frame_, now, it.emitter.position, it.emitter.direction,
                                          it.emitter.radius, it.emitter.speed, it.enabled));
    }
    pub_.publish(out);
  }

  std::string frame_ = "fiv_world";
  std::string server_name_ = "fiv_emitters";
  double scale_ = 0.3;  // m, size of the marker's handles
  fluid::EmitterAuthoring authoring_;
  std::mutex mutex_;
  std::unique_ptr<interactive_markers::InteractiveMarkerServer> server_;
  std::vector<interactive_markers::MenuHandler> menus_;
  interactive_markers::MenuHandler::EntryHandle menu_entry_ = 0;
  ros::Publisher pub_;
  fiv::StageReporter reporter_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::EmitterMarkersNodelet, nodelet::Nodelet)
