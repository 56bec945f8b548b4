// One description per Params (common/param_list.h) and the files that repeat it agree:
//  - config/<stage>.yaml: every key is described (the stage's or the nodelet's options), every
//    described key is in the file, and its value is the struct's default;
//  - config/{water,honey,smoke}.yaml: the values of the presets (fluid_params.h);
//  - config/<Stage>.cfg (the generated Config): every live key is the stage's, with its default and
//    range; config/sgbm.yaml's keys have stereo_image_proc's Disparity.cfg ranges.
#include "fiv_ros/node_options.h"
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/completion/visual_hull_stage.h"
#include "fluid_in_video/pipeline/offline_pipeline.h"
#include "fluid_in_video/pipeline/pipeline_config.h"

#include <dynamic_reconfigure/Config.h>
#include <fluid_in_video/CompositorConfig.h>
#include <fluid_in_video/FluidConfig.h>
#include <fluid_in_video/SceneFlowConfig.h>
#include <fluid_in_video/SegmentationConfig.h>
#include <fluid_in_video/StereoConfig.h>
#include <stereo_image_proc/DisparityConfig.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace {

using fiv::ParamInfo;
using fiv::ParamList;
using fiv::ParamValue;

const std::string kConfig = FIV_SOURCE_DIR "/config/";

ParamValue yaml(const std::string& file) {
  ParamValue v;
  const std::string e = fiv::pipeline::readYamlFile(kConfig + file, &v);
  EXPECT_EQ(e, "");
  return v;
}

// Equal as the loader would read them: floats of the struct compared at float precision.
bool sameValue(const ParamValue& file, const ParamValue& def) {
  if (def.kind() == ParamValue::Kind::kDouble) {
    if (!file.isNumber()) return false;
    const double a = file.asDouble(), b = def.asDouble();
    return a == b || std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b));
  }
  if (def.kind() == ParamValue::Kind::kList) {
    if (file.kind() != ParamValue::Kind::kList || file.items().size() != def.items().size()) return false;
    for (std::size_t i = 0; i < def.items().size(); ++i)
      if (!sameValue(file.items()[i], def.items()[i])) return false;
    return true;
  }
  if (def.kind() != file.kind()) return false;
  switch (def.kind()) {
    case ParamValue::Kind::kBool: return file.asBool() == def.asBool();
    case ParamValue::Kind::kInt: return file.asInt() == def.asInt();
    case ParamValue::Kind::kString: return file.asString() == def.asString();
    default: return false;
  }
}

// Flattens nested maps to "a/b" keys (the scene lists stay lists).
void flatten(const ParamValue& map, const std::string& prefix, std::map<std::string, ParamValue>* out) {
  for (const auto& kv : map.members()) {
    if (kv.second.kind() == ParamValue::Kind::kMap) flatten(kv.second, prefix + kv.first + "/", out);
    else (*out)[prefix + kv.first] = kv.second;
  }
}

// The YAML file against the stage's list and the nodelet's options.
// Keys starting with `elsewhere` live in another file.
void checkYaml(const std::string& file, const ParamList& stage, const ParamList& node,
               const std::string& elsewhere = "") {
  std::map<std::string, ParamValue> keys;
  flatten(yaml(file), "", &keys);
  for (const auto& kv : keys) {
    const ParamInfo* info = stage.find(kv.first);
    if (!info) info = node.find(kv.first);
    if (!info) {
      ADD_FAILURE() << file << ": key " << kv.first << " is not described (no front end reads it)";
      continue;
    }
    EXPECT_TRUE(sameValue(kv.second, info->default_value))
        << file << ": " << kv.first << " is " << kv.second.str() << ", the struct's default " << info->default_value.str();
  }
  for (const ParamList* l : {&stage, &node})
    for (const ParamInfo& e : l->entries())
      EXPECT_TRUE(keys.count(e.name) || (!elsewhere.empty() && e.name.rfind(elsewhere, 0) == 0)) << file << ": described key " << e.name << " is missing (default "
                                      << e.default_value.str() << ")";
}

// The generated Config (from config/<Stage>.cfg) against the stage's list.
template <class Config>
void checkCfg(const std::string& cfg, const ParamList& stage) {
  dynamic_reconfigure::Config def, min, max;
  Config::__getDefault__().__toMessage__(def);
  Config::__getMin__().__toMessage__(min);
  Config::__getMax__().__toMessage__(max);
  auto number = [](const dynamic_reconfigure::Config& m, const std::string& name, double* v) {
    for (const auto& p : m.ints)
      if (p.name == name) return *v = p.value, true;
    for (const auto& p : m.doubles)
      if (p.name == name) return *v = p.value, true;
    return false;
  };
  std::size_t n = 0;
  for (const auto& d : Config::__getParamDescriptions__()) {
    ++n;
    const ParamInfo* info = stage.find(d->name);
    if (!info) {
      ADD_FAILURE() << cfg << ": live key " << d->name << " is not the stage's";
      continue;
    }
    if (d->type == "bool") {
      for (const auto& p : def.bools)
        if (p.name == d->name) {
          EXPECT_EQ(bool(p.value), info->default_value.asBool()) << cfg << ": default of " << d->name;
        }
    } else if (d->type == "str") {
      for (const auto& p : def.strs)
        if (p.name == d->name) {
          EXPECT_EQ(p.value, info->default_value.asString()) << cfg << ": default of " << d->name;
        }
    } else {
      double dv = 0, lo = 0, hi = 0;
      ASSERT_TRUE(number(def, d->name, &dv) && number(min, d->name, &lo) && number(max, d->name, &hi));
      EXPECT_TRUE(sameValue(ParamValue::real(dv), ParamValue::real(info->default_value.asDouble())))
          << cfg << ": default of " << d->name << " is " << dv << ", the struct's " << info->default_value.str();
      EXPECT_DOUBLE_EQ(lo, info->min) << cfg << ": minimum of " << d->name;
      EXPECT_DOUBLE_EQ(hi, info->max) << cfg << ": maximum of " << d->name;
    }
  }
  EXPECT_GT(n, 0u) << cfg;
}

template <class P, class O>
void lists(P* p, O* o, ParamList* stage, ParamList* node) {
  describe(p, stage);
  describe(o, node);
}

TEST(ParamAgreement, Segmentation) {
  fiv::segmentation::SegmentationStageParams p;
  fiv::SegmentationNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("segmentation.yaml", stage, node);
  checkCfg<fluid_in_video::SegmentationConfig>("Segmentation.cfg", stage);
}

TEST(ParamAgreement, Stereo) {
  fiv::stereo::StereoStageParams p;
  fiv::StereoNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("stereo.yaml", stage, node, "sgbm/");  // sgbm/*: config/sgbm.yaml (below)
  checkCfg<fluid_in_video::StereoConfig>("Stereo.cfg", stage);
}

TEST(ParamAgreement, SgbmFollowsStereoImageProc) {
  fiv::stereo::StereoStageParams p;
  ParamList stage;
  describe(&p, &stage);
  fiv::SgbmNodeOptions o;
  ParamList node;
  describe(&o, &node);
  std::map<std::string, ParamValue> keys;
  flatten(yaml("sgbm.yaml"), "", &keys);
  std::set<std::string> described;
  for (const auto& kv : keys) {
    const ParamInfo* info = stage.find("sgbm/" + kv.first);
    if (!info) info = node.find(kv.first);
    ASSERT_TRUE(info) << "sgbm.yaml: key " << kv.first << " is not described";
    EXPECT_TRUE(sameValue(kv.second, info->default_value)) << "sgbm.yaml: " << kv.first;
    described.insert(kv.first);
  }
  dynamic_reconfigure::Config min, max;
  stereo_image_proc::DisparityConfig::__getMin__().__toMessage__(min);
  stereo_image_proc::DisparityConfig::__getMax__().__toMessage__(max);
  int checked = 0;
  for (const ParamInfo& e : stage.entries()) {
    if (e.name.rfind("sgbm/", 0) != 0) continue;
    const std::string name = e.name.substr(5);
    EXPECT_TRUE(described.count(name)) << "sgbm.yaml: " << name << " missing";
    if (e.type == ParamInfo::Type::kBool) continue;
    bool found = false;
    for (const auto* m : {&min, &max}) {
      for (const auto& q : m->ints)
        if (q.name == name) {
          found = true;
          EXPECT_DOUBLE_EQ(q.value, m == &min ? e.min : e.max) << name;
        }
      for (const auto& q : m->doubles)
        if (q.name == name) {
          found = true;
          EXPECT_DOUBLE_EQ(q.value, m == &min ? e.min : e.max) << name;
        }
    }
    EXPECT_TRUE(found) << name << " is not a stereo_image_proc/disparity parameter";
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(ParamAgreement, SceneFlow) {
  fiv::flow::SceneFlowStageParams p;
  fiv::SceneFlowNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("scene_flow.yaml", stage, node);
  checkCfg<fluid_in_video::SceneFlowConfig>("SceneFlow.cfg", stage);
}

TEST(ParamAgreement, VisualHull) {
  fiv::completion::VisualHullStageParams p;
  fiv::VisualHullNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("visual_hull.yaml", stage, node);
}

TEST(ParamAgreement, Completion) {
  fiv::completion::CompletionStageParams p;
  fiv::CompletionNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("completion.yaml", stage, node);
}

TEST(ParamAgreement, Fluid) {
  fiv::fluid::FluidStageParams p;
  fiv::FluidNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("fluid.yaml", stage, node);
  checkCfg<fluid_in_video::FluidConfig>("Fluid.cfg", stage);
  // The preset files hold the presets' values.
  for (const std::string preset : {"water", "honey", "smoke"}) {
    fiv::fluid::FluidStageParams q;
    q.preset = preset;
    q.fluid = fiv::fluid::presetParams(preset);
    ParamList l;
    describe(&q, &l);
    std::map<std::string, ParamValue> keys;
    flatten(yaml(preset + ".yaml"), "", &keys);
    EXPECT_GE(keys.size(), 3u) << preset;
    for (const auto& kv : keys) {
      const ParamInfo* info = l.find(kv.first);
      ASSERT_TRUE(info) << preset << ".yaml: " << kv.first << " is not described";
      EXPECT_TRUE(sameValue(kv.second, info->default_value))
          << preset << ".yaml: " << kv.first << " is " << kv.second.str() << ", the preset's " << info->default_value.str();
    }
  }
}

TEST(ParamAgreement, Compositor) {
  fiv::render::CompositorStageParams p;
  fiv::CompositorNodeOptions o;
  ParamList stage, node;
  lists(&p, &o, &stage, &node);
  checkYaml("compositor.yaml", stage, node);
  checkCfg<fluid_in_video::CompositorConfig>("Compositor.cfg", stage);
}

// Every scene file of config/ loads into the fluid stage (domain, volumes, emitters, drains).
TEST(ParamAgreement, ScenesLoad) {
  for (const std::string scene :
       {"scene_walker_hose", "scene_walker_blob", "scene_walker_smoke", "scene_default", "scene_default_smoke"}) {
    fiv::pipeline::PipelineConfig c;
    c.config_dir = kConfig;
    c.scene = kConfig + scene + ".yaml";
    c.fluid = scene == "scene_walker_smoke" || scene == "scene_default_smoke" ? "smoke" : "water";
    fiv::pipeline::PipelineParams p;
    EXPECT_EQ(fiv::pipeline::loadPipelineParams(c, &p), "") << scene;
    // The default scenes are placed in the footage; the walker's are in world coordinates.
    EXPECT_EQ(p.fluid.anchored.anchored(), scene.rfind("scene_default", 0) == 0) << scene;
  }
}

}  // namespace
