// ParamList (common/param_list.h): one description per Params struct, loaded from layered maps.
#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/completion/completion_stage.h"
#include "fluid_in_video/flow/scene_flow_stage.h"
#include "fluid_in_video/fluid/fluid_stage.h"
#include "fluid_in_video/render/compositor_stage.h"
#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "fluid_in_video/stereo/stereo_stage.h"

#include <gtest/gtest.h>

#include <set>

namespace {

using fiv::ParamList;
using fiv::ParamValue;

struct Demo {
  int n = 3;
  double x = 0.5;
  float f = 1.25f;
  bool on = true;
  std::string mode = "a";
  Eigen::Vector3d v{1, 2, 3};
  std::size_t count = 7;
};

void describeDemo(Demo* d, ParamList* l) {
  l->add("n", &d->n, "", ParamList::Range{1, 10}, "an int");
  l->add("x", &d->x, "m", ParamList::Range{0.0, 1.0}, "a real");
  l->add("f", &d->f, "", ParamList::any(), "a float");
  l->add("on", &d->on, "a flag");
  l->add("mode", &d->mode, {"a", "b"}, "a choice");
  l->add("v", &d->v, "m", ParamList::any(), "a vector");
  l->add("nested/count", &d->count, "", ParamList::atLeast(0), "a nested key");
}

ParamValue map(std::initializer_list<std::pair<std::string, ParamValue>> kv) {
  ParamValue m = ParamValue::map();
  for (const auto& p : kv) m.set(p.first, p.second);
  return m;
}

TEST(ParamList, DefaultsAreTheFieldValuesWhenAdded) {
  Demo d;
  ParamList l;
  describeDemo(&d, &l);
  ASSERT_EQ(l.entries().size(), 7u);
  EXPECT_EQ(l.find("n")->default_value.asInt(), 3);
  EXPECT_DOUBLE_EQ(l.find("x")->default_value.asDouble(), 0.5);
  EXPECT_EQ(l.find("x")->unit, "m");
  EXPECT_DOUBLE_EQ(l.find("n")->max, 10.0);
  EXPECT_EQ(l.find("mode")->choices.size(), 2u);
  EXPECT_EQ(l.find("v")->default_value.items().size(), 3u);
}

TEST(ParamList, LaterLayersOverrideAndNestedKeysResolve) {
  Demo d;
  ParamList l;
  describeDemo(&d, &l);
  fiv::LayeredParamSource src;
  src.add(map({{"n", ParamValue::integer(4)}, {"x", ParamValue::real(0.25)}}));
  src.add(map({{"n", ParamValue::integer(9)},
               {"f", ParamValue::integer(2)},  // an int where a real is expected is fine (YAML "2")
               {"nested", map({{"count", ParamValue::integer(11)}})},
               {"v", ParamValue::list({ParamValue::real(4), ParamValue::integer(5), ParamValue::real(6)})}}));
  ASSERT_EQ(l.load(src), "");
  EXPECT_EQ(d.n, 9);
  EXPECT_DOUBLE_EQ(d.x, 0.25);
  EXPECT_FLOAT_EQ(d.f, 2.0f);
  EXPECT_EQ(d.count, 11u);
  EXPECT_EQ(d.v, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(l.get("n").asInt(), 9);
}

TEST(ParamList, BadValuesNameTheKeyAndLeaveTheField) {
  Demo d;
  ParamList l;
  describeDemo(&d, &l);
  EXPECT_NE(l.set("n", ParamValue::integer(11)).find("n: 11 is outside [1, 10]"), std::string::npos);
  EXPECT_EQ(d.n, 3);
  EXPECT_NE(l.set("n", ParamValue::real(2.5)).find("n: expected an integer"), std::string::npos);
  EXPECT_NE(l.set("x", ParamValue::string("far")).find("x: expected a number"), std::string::npos);
  EXPECT_NE(l.set("on", ParamValue::integer(1)).find("on: expected true or false"), std::string::npos);
  EXPECT_NE(l.set("mode", ParamValue::string("c")).find("'c' is not one of a, b"), std::string::npos);
  EXPECT_NE(l.set("v", ParamValue::list({ParamValue::real(1)})).find("v: expected a list of 3"), std::string::npos);
  EXPECT_NE(l.set("nested/count", ParamValue::integer(-1)).find("outside"), std::string::npos);
  EXPECT_NE(l.set("absent", ParamValue::integer(1)).find("unknown parameter"), std::string::npos);
  EXPECT_EQ(d.mode, "a");
  EXPECT_EQ(d.count, 7u);
  // load() stops at the first bad key.
  fiv::LayeredParamSource src(map({{"x", ParamValue::real(2.0)}}));
  EXPECT_NE(l.load(src).find("x:"), std::string::npos);
}

TEST(ParamList, EnumsByName) {
  fiv::stereo::StereoStageParams p;
  ParamList l;
  describe(&p, &l);
  EXPECT_EQ(l.get("data_term").asString(), "bt_census");
  ASSERT_EQ(l.set("data_term", ParamValue::string("census")), "");
  EXPECT_EQ(p.gc.data_term, fiv::stereo::DataTerm::kCensus);
  EXPECT_NE(l.set("data_term", ParamValue::string("sad")).find("not one of bt, census, bt_census"), std::string::npos);
}

// Every stage lists each key once, and each default is inside its own range / choices.
template <class P>
void checkDescription(const char* stage) {
  P p;
  ParamList l;
  describe(&p, &l);
  std::set<std::string> seen;
  for (const fiv::ParamInfo& e : l.entries()) {
    EXPECT_TRUE(seen.insert(e.name).second) << stage << ": " << e.name << " listed twice";
    EXPECT_FALSE(e.doc.empty()) << stage << ": " << e.name << " has no description";
    // Setting the default back must be accepted (range and choices contain it).
    EXPECT_EQ(l.set(e.name, e.default_value), "") << stage << ": default of " << e.name;
  }
  EXPECT_EQ(p.validate(), "") << stage << ": the defaults do not validate";
}

TEST(ParamList, EveryStageDescriptionIsConsistent) {
  checkDescription<fiv::segmentation::SegmentationStageParams>("segmentation");
  checkDescription<fiv::stereo::StereoStageParams>("stereo");
  checkDescription<fiv::flow::SceneFlowStageParams>("scene_flow");
  checkDescription<fiv::completion::CompletionStageParams>("completion");
  checkDescription<fiv::fluid::FluidStageParams>("fluid");
  checkDescription<fiv::render::CompositorStageParams>("compositor");
}

TEST(ParamList, FluidPresetComesFirst) {
  fiv::LayeredParamSource src(map({{"preset", ParamValue::string("honey")}, {"flip_ratio", ParamValue::real(0.7)}}));
  fiv::fluid::FluidStageParams p;
  ASSERT_EQ(fiv::fluid::loadFluidStageParams(src, &p), "");
  EXPECT_DOUBLE_EQ(p.fluid.viscosity, fiv::fluid::honeyPreset().viscosity);  // from the preset
  EXPECT_DOUBLE_EQ(p.fluid.flip_ratio, 0.7);                                // over it
  fiv::LayeredParamSource bad(map({{"preset", ParamValue::string("lava")}}));
  EXPECT_NE(fiv::fluid::loadFluidStageParams(bad, &p).find("lava"), std::string::npos);
}

TEST(ParamList, FluidSceneFromMaps) {
  ParamValue vols = ParamValue::list({map({{"shape", ParamValue::string("sphere")},
                                           {"centre", ParamValue::list({ParamValue::real(0), ParamValue::real(0),
                                                                        ParamValue::real(1)})},
                                           {"radius", ParamValue::real(0.2)}})});
  ParamValue ems = ParamValue::list({map({{"rate", ParamValue::real(0.02)}})});
  fiv::fluid::FluidScene scene;
  ASSERT_EQ(fiv::fluid::readFluidScene(vols, ems, ParamValue(), &scene), "");
  ASSERT_EQ(scene.volumes.size(), 1u);
  EXPECT_EQ(scene.volumes[0].shape.type, fiv::fluid::ShapeType::kSphere);
  EXPECT_DOUBLE_EQ(scene.volumes[0].shape.radius, 0.2);
  ASSERT_EQ(scene.emitters.size(), 1u);
  EXPECT_DOUBLE_EQ(scene.emitters[0].rate, 0.02);
  ParamValue bad = ParamValue::list({map({{"shape", ParamValue::string("box")}})});
  EXPECT_NE(fiv::fluid::readFluidScene(bad, ParamValue(), ParamValue(), &scene).find("volumes[0]: box needs min"),
            std::string::npos);
}

}  // namespace
