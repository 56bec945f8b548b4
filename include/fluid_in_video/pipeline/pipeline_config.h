// The offline pipeline's parameters from the same YAML files, in the same order, as
// launch/pipeline.launch loads them into the nodelets:
//   segmentation <- config/segmentation.yaml        stereo     <- config/stereo.yaml, sgbm/ <- config/sgbm.yaml
//   scene_flow   <- config/scene_flow.yaml          completion <- config/completion.yaml
//   fluid        <- config/fluid.yaml, config/<fluid>.yaml, the scene (later files override)
//   compositor   <- config/compositor.yaml, config/compositor_<fluid>.yaml where there is one
// then the launch arguments' equivalents (segmentation, stereo, flow). Each stage reads every
// key of its description (param_list.h); the keys only the nodelets use (queue sizes, topics,
// markers) are left to them.
#pragma once

#include "fluid_in_video/common/param_list.h"
#include "fluid_in_video/pipeline/offline_pipeline.h"

#include <string>

namespace fiv {
namespace pipeline {

struct PipelineConfig {
  std::string config_dir;      // folder of the stage YAML files
  std::string fluid = "water"; // preset: config/<fluid>.yaml over config/fluid.yaml
  std::string scene;           // scene YAML; "" = scene_default_smoke.yaml (smoke) or scene_default.yaml (placed in the footage)
  std::string segmentation;    // background_cut | mog2 ("" = the YAML's backend)
  std::string stereo;          // graphcut | sgbm ("" = graphcut)
  std::string flow;            // optical-flow back end ("" = the YAML's flow_method)
};

// A YAML file as a map of values (scalars typed as ROS's YAML loader does: true/false/yes/no/on/off
// booleans, integers, reals, else strings; quoted scalars are strings). Empty, or the problem.
std::string readYamlFile(const std::string& path, ParamValue* map);

// Empty, or the first problem (a file, a key, a value, a stage's validate()).
std::string loadPipelineParams(const PipelineConfig& config, PipelineParams* params);

// The scene file loadPipelineParams uses for `config`.
std::string sceneFile(const PipelineConfig& config);

}  // namespace pipeline
}  // namespace fiv
