// The ROS parameter server as a ParamSource (common/param_list.h): one loader for every stage,
// over its one description. A nodelet reads its stage's Params and its own options so:
//   fiv::RosParamSource source(getPrivateNodeHandle());
//   std::string err = loadStageParams(source, &stage_params, &node_options);
#pragma once

#include "fluid_in_video/common/param_list.h"

#include <ros/console.h>
#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <memory>
#include <string>

namespace fiv {

// XmlRpc value (rosparam's types) as a ParamValue.
ParamValue xmlRpcToParamValue(const XmlRpc::XmlRpcValue& v);

class RosParamSource : public ParamSource {
 public:
  explicit RosParamSource(const ros::NodeHandle& nh) : nh_(nh) {}
  bool lookup(const std::string& key, ParamValue* value) const override;

 private:
  ros::NodeHandle nh_;
};

// A stage's Params (describe(Params*, ParamList*) found by argument-dependent lookup) and the
// nodelet's own options, from one source; then the stage's validate(). Empty, or the first
// problem naming the key.
template <class StageParams, class NodeOptions>
std::string loadStageParams(const ParamSource& source, StageParams* params, NodeOptions* options) {
  ParamList list;
  describe(params, &list);
  describe(options, &list);
  std::string e = list.load(source);
  if (e.empty()) e = params->validate();
  return e;
}

// A stage nodelet's start: its stage built from the private handle's parameters and its own
// options (loadStageParams), or null after the FATAL line "<stage>: invalid parameter: why; not
// starting" on the nodelet's logger (its getName()).
//   if (!(stage_ = makeStage<flow::SceneFlowStage>(pnh, getName(), "scene_flow", &params, &options_))) return;
template <class Stage, class StageParams, class NodeOptions>
std::unique_ptr<Stage> makeStage(const ros::NodeHandle& pnh, const std::string& logger, const std::string& stage,
                                 StageParams* params, NodeOptions* options) {
  const std::string err = loadStageParams(RosParamSource(pnh), params, options);
  if (err.empty()) return std::make_unique<Stage>(*params);
  ROS_FATAL_NAMED(logger, "%s: invalid parameter: %s; not starting", stage.c_str(), err.c_str());
  return nullptr;
}

}  // namespace fiv
