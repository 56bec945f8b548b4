// dynamic_reconfigure <-> a ParamList (common/param_list.h), by key: the one mapping every
// nodelet uses (stereo_image_proc's configCb shape: fix up, then apply through one mapping).
// The .cfg files list the live keys with the same names, defaults and ranges as the
// descriptions (test/unit/ros/test_param_agreement.cpp checks it).
#pragma once

#include "fluid_in_video/common/param_list.h"

#include <dynamic_reconfigure/Config.h>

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

}  // namespace fiv
