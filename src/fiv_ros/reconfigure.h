// dynamic_reconfigure <-> a ParamList (common/param_list.h), by key: the one mapping every
// nodelet uses (stereo_image_proc's configCb shape: fix up, then apply through one mapping).
// The .cfg files list the live keys with the same names, defaults and ranges as the
// descriptions (test/nodes/test_param_agreement.cpp checks it).
#pragma once

#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/common/param_list.h"

#include <boost/thread/recursive_mutex.hpp>
#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/server.h>
#include <ros/node_handle.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

namespace fiv {

// The list's current values into the Config (keys the list does not have are left as they are).
template <class Config>
void listToConfig(const ParamList& list, Config* config) {
  dynamic_reconfigure::Config msg;
  config->__toMessage__(msg);
  for (auto& p : msg.bools) {
    const ParamValue v = list.get(p.name);
    if (v.kind() == ParamValue::Kind::kBool) p.value = v.asBool();
  }
  for (auto& p : msg.ints) {
    const ParamValue v = list.get(p.name);
    if (v.kind() == ParamValue::Kind::kInt) p.value = static_cast<int>(v.asInt());
  }
  for (auto& p : msg.doubles) {
    const ParamValue v = list.get(p.name);
    if (v.isNumber()) p.value = v.asDouble();
  }
  for (auto& p : msg.strs) {
    const ParamValue v = list.get(p.name);
    if (v.kind() == ParamValue::Kind::kString) p.value = v.asString();
  }
  config->__fromMessage__(msg);
}

// The Config's values into the list's fields. Empty, or the first refused value ("key: why").
template <class Config>
std::string configToList(const Config& config, ParamList* list) {
  dynamic_reconfigure::Config msg;
  config.__toMessage__(msg);
  std::string e;
  for (const auto& p : msg.bools)
    if (!(e = list->set(p.name, ParamValue::boolean(p.value))).empty()) return e;
  for (const auto& p : msg.ints)
    if (!(e = list->set(p.name, ParamValue::integer(p.value))).empty()) return e;
  for (const auto& p : msg.doubles)
    if (!(e = list->set(p.name, ParamValue::real(p.value))).empty()) return e;
  for (const auto& p : msg.strs)
    if (!(e = list->set(p.name, ParamValue::string(p.value))).empty()) return e;
  return e;
}

// A live change of a stage: the Config applied over a copy of the current params, validated,
// then given to apply() (the stage's updateParams); refused values put the Config back.
// Empty, or why refused.
template <class Params, class Config, class Apply>
std::string reconfigure(const Params& current, Config* config, Apply apply) {
  Params next = current;
  ParamList list;
  describe(&next, &list);
  std::string e = configToList(*config, &list);
  if (e.empty()) e = next.validate();
  if (e.empty()) e = apply(next);
  if (!e.empty()) {
    Params back = current;
    ParamList old;
    describe(&back, &old);
    listToConfig(old, config);
  }
  return e;
}

// A stage's live parameters on the private handle's dynamic_reconfigure server: it starts from
// the loaded params, and every change goes through reconfigure() to apply(); a refused change is
// put back and given to refused().
//   live_.start(pnh, params, [this](const Params& p) { lock; return stage_->updateParams(p); },
//               [this](const std::string& why) { NODELET_ERROR(...); });
// A stage nodelet's usual case, apply = the stage's updateParams under the nodelet's mutex and a
// refusal logged by its front end ("<stage>: reconfigure refused: why", the nodelet's logger):
//   live_.start(pnh, params, &mutex_, stage_.get(), &front_);
template <class Config, class Params>
class LiveParams {
 public:
  using Apply = std::function<std::string(const Params&)>;
  using Refused = std::function<void(const std::string&)>;

  void start(const ros::NodeHandle& pnh, const Params& initial, Apply apply, Refused refused) {
    current_ = initial;
    apply_ = std::move(apply);
    refused_ = std::move(refused);
    server_ = std::make_unique<dynamic_reconfigure::Server<Config>>(mutex_, pnh);
    Config config;
    Params p = initial;
    ParamList list;
    describe(&p, &list);
    listToConfig(list, &config);
    server_->updateConfig(config);
    server_->setCallback([this](Config& c, uint32_t) { change(&c); });  // calls back once: ignored
    started_ = true;
  }
  template <class Stage>
  void start(const ros::NodeHandle& pnh, const Params& initial, std::mutex* mutex, Stage* stage, StageFrontEnd* front) {
    start(
        pnh, initial,
        [mutex, stage](const Params& p) {
          std::lock_guard<std::mutex> lock(*mutex);
          return stage->updateParams(p);
        },
        [front](const std::string& e) { front->error("reconfigure refused: " + e); });
  }
  const Params& current() const { return current_; }

 private:
  void change(Config* config) {
    if (!started_) return;
    const std::string e = reconfigure(current_, config, [this](const Params& p) {
      const std::string r = apply_(p);
      if (r.empty()) current_ = p;
      return r;
    });
    if (!e.empty() && refused_) refused_(e);
  }

  boost::recursive_mutex mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> server_;
  Params current_;
  Apply apply_;
  Refused refused_;
  bool started_ = false;
};

}  // namespace fiv
