#include "fluid_in_video/pipeline/pipeline_config.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

namespace fiv {
namespace pipeline {

namespace {

ParamValue scalar(const YAML::Node& n) {
  const std::string& s = n.Scalar();
  if (n.Tag() == "!") return ParamValue::string(s);  // quoted
  if (s == "true" || s == "True" || s == "TRUE" || s == "yes" || s == "Yes" || s == "on" || s == "On")
    return ParamValue::boolean(true);
  if (s == "false" || s == "False" || s == "FALSE" || s == "no" || s == "No" || s == "off" || s == "Off")
    return ParamValue::boolean(false);
  if (!s.empty()) {
    char* end = nullptr;
    errno = 0;
    const long long i = std::strtoll(s.c_str(), &end, 10);
    if (errno == 0 && end && *end == '\0') return ParamValue::integer(i);
    const double d = std::strtod(s.c_str(), &end);
    if (end && *end == '\0') return ParamValue::real(d);
    if (s == ".inf" || s == ".Inf") return ParamValue::real(INFINITY);
    if (s == "-.inf" || s == "-.Inf") return ParamValue::real(-INFINITY);
    if (s == ".nan" || s == ".NaN") return ParamValue::real(NAN);
  }
  if (s == "~" || s == "null") return ParamValue();
  return ParamValue::string(s);
}

ParamValue convert(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: return scalar(n);
    case YAML::NodeType::Sequence: {
      ParamValue list = ParamValue::list();
      for (const YAML::Node& c : n) list.push(convert(c));
      return list;
    }
    case YAML::NodeType::Map: {
      ParamValue map = ParamValue::map();
      for (const auto& kv : n) map.set(kv.first.as<std::string>(), convert(kv.second));
      return map;
    }
    default: return ParamValue();
  }
}

std::string addFile(const std::string& path, LayeredParamSource* source) {
  ParamValue map;
  const std::string e = readYamlFile(path, &map);
  if (!e.empty()) return e;
  source->add(std::move(map));
  return std::string();
}

// One launch-argument override: key = value, when the value is set.
void overrideKey(LayeredParamSource* source, const std::string& key, const std::string& value) {
  if (value.empty()) return;
  ParamValue map = ParamValue::map();
  map.set(key, ParamValue::string(value));
  source->add(std::move(map));
}

template <class P>
std::string loadStage(const std::string& stage, const LayeredParamSource& source, P* p) {
  ParamList list;
  describe(p, &list);
  std::string e = list.load(source);
  if (e.empty()) e = p->validate();
  return e.empty() ? e : stage + ": " + e;
}

}  // namespace

std::string readYamlFile(const std::string& path, ParamValue* map) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    if (root.IsNull()) {
      *map = ParamValue::map();
      return std::string();
    }
    if (!root.IsMap()) return path + ": not a map of parameters";
    *map = convert(root);
  } catch (const std::exception& e) {
    return path + ": " + e.what();
  }
  return std::string();
}

std::string sceneFile(const PipelineConfig& c) {
  if (!c.scene.empty()) return c.scene;
  return c.config_dir + (c.fluid == "smoke" ? "/scene_default_smoke.yaml" : "/scene_default.yaml");
}

std::string loadPipelineParams(const PipelineConfig& c, PipelineParams* p) {
  const std::string& dir = c.config_dir;
  std::string e;
  LayeredParamSource seg, st, sf, co, fl, cp;
  if (!(e = addFile(dir + "/segmentation.yaml", &seg)).empty() || !(e = addFile(dir + "/stereo.yaml", &st)).empty() ||
      !(e = addFile(dir + "/scene_flow.yaml", &sf)).empty() || !(e = addFile(dir + "/completion.yaml", &co)).empty() ||
      !(e = addFile(dir + "/fluid.yaml", &fl)).empty() || !(e = addFile(dir + "/" + c.fluid + ".yaml", &fl)).empty() ||
      !(e = addFile(sceneFile(c), &fl)).empty() || !(e = addFile(dir + "/compositor.yaml", &cp)).empty())
    return e;
  // A preset's own look (config/compositor_honey.yaml: its colour), where the preset has one.
  const std::string look = dir + "/compositor_" + c.fluid + ".yaml";
  if (std::ifstream(look).good() && !(e = addFile(look, &cp)).empty()) return e;
  ParamValue sgbm;  // config/sgbm.yaml: the stereo stage's sgbm/<key>
  if (!(e = readYamlFile(dir + "/sgbm.yaml", &sgbm)).empty()) return e;
  ParamValue nested = ParamValue::map();
  nested.set("sgbm", sgbm);
  st.add(nested);
  overrideKey(&seg, "backend", c.segmentation);
  overrideKey(&st, "method", c.stereo);
  overrideKey(&sf, "flow_method", c.flow);
  if (!(e = loadStage("segmentation", seg, &p->segmentation)).empty()) return e;
  if (!(e = loadStage("stereo", st, &p->stereo)).empty()) return e;
  if (!(e = loadStage("scene_flow", sf, &p->scene_flow)).empty()) return e;
  if (!(e = loadStage("completion", co, &p->completion)).empty()) return e;
  if (!(e = fluid::loadFluidStageParams(fl, &p->fluid)).empty()) return "fluid: " + e;
  if (!(e = loadStage("compositor", cp, &p->compositor)).empty()) return e;
  return p->validate();
}

}  // namespace pipeline
}  // namespace fiv
