// Parameters of fiv_batch: the YAML files of config/ that the pipeline's launch files load
// (config/<stage>.yaml, then for the fluid config/fluid.yaml, the preset, the scene), read
// with yaml-cpp into the same core Params structs, key by key as the nodelets' load functions.
// Included by batch_main.cpp only.
#pragma once

#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/flow/optical_flow.h"
#include "fluid_in_video/flow/scene_flow.h"
#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/fluid_params.h"
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/segmentation/segmenter.h"
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace fiv {
namespace batch {

struct SegParams {
  std::string backend = "background_cut";
  segmentation::BackgroundCutParams bc;
  segmentation::Mog2Params mog2;
};

struct FluidOptions {
  std::string world_frame = "fiv_world";
  double background_thickness = 0.3;  // m
};

struct Params {
  SegParams seg;
  int seg_background_frames = 5;
  int stereo_background_frames = 5;
  double background_margin = 1.5;  // px
  stereo::GraphCutStereoParams gc;
  stereo::TriangulationParams tri;
  flow::FlowParams flow;
  flow::SceneFlowParams scene;
  double flow_max_frame_gap = 1.0;  // s
  completion::ShapePredictionParams completion;
  double completion_max_frame_gap = 2.0;  // s
  fluid::FluidParams fluid;
  FluidOptions fluid_opt;
  std::vector<fluid::InitialVolume> volumes;
  std::vector<fluid::Emitter> emitters;
  std::vector<fluid::Drain> drains;
  render::CompositorParams render;
  double comp_background_min_disparity = 0.0;
};

// Layers of YAML maps; a later layer overrides an earlier one (rosparam load order).
class Layers {
 public:
  bool add(const std::string& file, std::string* err) {
    try {
      layers_.push_back(YAML::LoadFile(file));
    } catch (const std::exception& e) {
      *err = file + ": " + e.what();
      return false;
    }
    return true;
  }
  YAML::Node find(const std::string& key) const {
    for (auto it = layers_.rbegin(); it != layers_.rend(); ++it)
      if ((*it)[key]) return (*it)[key];
    return YAML::Node(YAML::NodeType::Undefined);  // absent: false in `if (n)` (YAML::Node() is a defined null)
  }
  template <class T>
  void get(const std::string& key, T* v) const {
    const YAML::Node n = find(key);
    if (n) *v = n.as<T>();
  }
  template <class S>
  void vec(const std::string& key, Eigen::Matrix<S, 3, 1>* v) const {
    const YAML::Node n = find(key);
    if (n && n.IsSequence() && n.size() == 3)
      for (int i = 0; i < 3; ++i) (*v)[i] = n[i].as<S>();
  }

 private:
  std::vector<YAML::Node> layers_;
};

inline bool vec3(const YAML::Node& n, Eigen::Vector3d* v) {
  if (!n || !n.IsSequence() || n.size() != 3) return false;
  for (int i = 0; i < 3; ++i) (*v)[i] = n[i].as<double>();
  return true;
}

inline std::string readShape(const YAML::Node& m, fluid::Shape* s) {
  const std::string type = m["shape"] ? m["shape"].as<std::string>() : std::string("box");
  if (type == "box") {
    s->type = fluid::ShapeType::kBox;
    if (!vec3(m["min"], &s->min_corner) || !vec3(m["max"], &s->max_corner))
      return "box needs min: [x, y, z] and max: [x, y, z]";
  } else if (type == "sphere") {
    s->type = fluid::ShapeType::kSphere;
    if (!vec3(m["centre"], &s->centre)) return "sphere needs centre: [x, y, z]";
    s->radius = m["radius"] ? m["radius"].as<double>() : 0.0;
  } else if (type == "mesh") {
    s->type = fluid::ShapeType::kMesh;
    if (!m["ply"]) return "mesh shape needs ply: <file>";
    std::string err;
    if (!readPly(m["ply"].as<std::string>(), &s->mesh, &err)) return "cannot read ply: " + err;
  } else {
    return "unknown shape '" + type + "' (box, sphere, mesh)";
  }
  return s->validate();
}

inline bool loadParams(const std::string& dir, const std::string& preset, const std::string& scene_file, Params* p,
                       std::string* err) {
  try {
    Layers seg, st, sf, co, fl, cp;
    if (!seg.add(dir + "/segmentation.yaml", err) || !st.add(dir + "/stereo.yaml", err) ||
        !sf.add(dir + "/scene_flow.yaml", err) || !co.add(dir + "/completion.yaml", err) ||
        !fl.add(dir + "/fluid.yaml", err) || !fl.add(dir + "/" + preset + ".yaml", err) || !fl.add(scene_file, err) ||
        !cp.add(dir + "/compositor.yaml", err))
      return false;
    // segmentation_nodelet.cpp loadSegmentationParams
    seg.get("backend", &p->seg.backend);
    seg.get("background_frames", &p->seg_background_frames);
    auto& b = p->seg.bc;
    seg.get("bc_gmm_components", &b.background.gmm_components);
    seg.get("bc_gmm_samples", &b.background.gmm_samples);
    seg.get("bc_min_sigma", &b.background.min_sigma);
    seg.get("bc_mix_alpha", &b.mix_alpha);
    seg.get("bc_fg_components", &b.fg_components);
    seg.get("bc_fg_min_pixels", &b.fg_min_pixels);
    seg.get("bc_fg_uniform_weight", &b.fg_uniform_weight);
    seg.get("bc_lambda", &b.lambda);
    seg.get("bc_attenuation_k", &b.attenuation_k);
    seg.get("bc_attenuation_sigma_z", &b.attenuation_sigma_z);
    seg.get("bc_min_blob_area", &b.min_blob_area);
    auto& m = p->seg.mog2;
    seg.get("mog2_history", &m.history);
    seg.get("mog2_var_threshold", &m.var_threshold);
    seg.get("mog2_learning_rate", &m.learning_rate);
    seg.get("mog2_open_size", &m.open_size);
    seg.get("mog2_min_blob_area", &m.min_blob_area);
    if (p->seg.backend != "background_cut" && p->seg.backend != "mog2") return (*err = "segmentation backend", false);
    if (!(*err = b.validate()).empty() || !(*err = m.validate()).empty()) return false;
    // stereo_nodelet.cpp loadStereoParams
    st.get("background_frames", &p->stereo_background_frames);
    st.get("background_margin", &p->background_margin);
    auto& g = p->gc;
    st.get("min_disparity", &g.min_disparity);
    st.get("max_disparity", &g.max_disparity);
    std::string term = stereo::toString(g.data_term);
    st.get("data_term", &term);
    bool ok = true;
    g.data_term = stereo::dataTermFromString(term, &ok);
    if (!ok) return (*err = "stereo data_term '" + term + "'", false);
    st.get("data_truncation", &g.data_truncation);
    st.get("census_window", &g.census_window);
    st.get("census_weight", &g.census_weight);
    st.get("smoothness_lambda", &g.smoothness_lambda);
    st.get("smoothness_truncation", &g.smoothness_truncation);
    st.get("contrast_threshold", &g.contrast_threshold);
    st.get("contrast_factor", &g.contrast_factor);
    st.get("max_cycles", &g.max_cycles);
    st.get("coarse_to_fine", &g.coarse_to_fine);
    st.get("coarse_radius", &g.coarse_radius);
    st.get("coarse_min_labels", &g.coarse_min_labels);
    st.get("coarse_level_min_labels", &g.coarse_level_min_labels);
    st.get("revisit_radius", &g.revisit_radius);
    st.get("refined_max_cycles", &g.refined_max_cycles);
    st.get("candidate_labels", &g.candidate_labels);
    st.get("candidate_margin", &g.candidate_margin);
    st.get("candidate_window", &g.candidate_window);
    st.get("grid_maxflow", &g.grid_maxflow);
    st.get("threads", &g.threads);
    st.get("subpixel", &g.subpixel);
    st.get("filter_iterations", &g.filter_iterations);
    st.get("filter_max_diff", &g.filter_max_diff);
    st.get("max_disparity_jump", &p->tri.max_disparity_jump);
    st.get("min_depth", &p->tri.min_depth);
    st.get("max_depth", &p->tri.max_depth);
    st.get("boundary_erosion", &p->tri.boundary_erosion);
    if (!(*err = g.validate()).empty() || !(*err = p->tri.validate()).empty()) return false;
    // scene_flow_nodelet.cpp loadSceneFlowParams (difference: backward only here)
    sf.get("flow_method", &p->flow.method);
    sf.get("mask_mode", &p->flow.mask_mode);
    sf.get("mask_dilate", &p->flow.mask_dilate);
    sf.get("weight_radius", &p->flow.weight_radius);
    sf.get("fb_sigma", &p->flow.fb_sigma);
    sf.get("fb_max_error", &p->flow.fb_max_error);
    sf.get("vr_iterations", &p->flow.vr_iterations);
    p->flow.forward_backward = true;
    auto& s = p->scene;
    sf.get("use_left", &s.use_left);
    sf.get("use_right", &s.use_right);
    sf.get("depth_tolerance", &s.depth_tolerance);
    sf.get("discontinuity_threshold", &s.discontinuity_threshold);
    sf.get("discontinuity_radius", &s.discontinuity_radius);
    sf.get("depth_fit", &s.depth_fit);
    sf.get("max_outlier_fraction", &s.max_outlier_fraction);
    sf.get("min_confidence", &s.min_confidence);
    sf.get("max_camera_disagreement", &s.max_camera_disagreement);
    sf.get("max_speed", &s.max_speed);
    sf.get("max_frame_gap", &p->flow_max_frame_gap);
    if (!(*err = p->flow.validate()).empty() || !(*err = s.validate()).empty()) return false;
    // completion_nodelet.cpp loadCompletionParams
    auto& c = p->completion;
    co.get("max_frame_gap", &p->completion_max_frame_gap);
    co.get("resolution", &c.poisson.resolution);
    co.get("padding", &c.poisson.padding);
    co.get("hidden_depth", &c.poisson.hidden_depth);
    co.get("screening", &c.poisson.screening);
    co.get("cg_tolerance", &c.poisson.cg_tolerance);
    co.get("cg_max_iterations", &c.poisson.cg_max_iterations);
    co.get("coarse_levels", &c.poisson.coarse_levels);
    co.get("min_points", &c.poisson.min_points);
    co.get("viewing_line_step", &c.viewing_lines.contour_step);
    co.get("viewing_line_depth_fraction", &c.viewing_lines.depth_fraction);
    co.get("viewing_line_max_samples", &c.viewing_lines.max_samples);
    co.get("viewing_line_weight", &c.viewing_lines.weight);
    co.get("viewing_lines_every_frame", &c.viewing_lines_every_frame);
    co.get("use_prediction", &c.use_prediction);
    co.get("carve", &c.carve);
    co.get("predicted_weight", &c.predicted_weight);
    co.get("stereo_override_depth", &c.stereo_override_depth);
    co.get("stereo_override_px", &c.stereo_override_px);
    co.get("visible_radius", &c.visible_radius);
    co.get("min_stereo_points", &c.min_stereo_points);
    co.get("max_prediction_distance", &c.max_prediction_distance);
    co.get("min_component_vertices", &c.min_component_vertices);
    co.get("preserve_volume", &c.preserve_volume);
    co.get("volume_tolerance", &c.volume_tolerance);
    co.get("velocity_match_radius", &c.velocity_match_radius);
    co.get("velocity_laplacian_weight", &c.velocity.laplacian_weight);
    co.get("velocity_tolerance", &c.velocity.tolerance);
    co.get("velocity_max_iterations", &c.velocity.max_iterations);
    if (!(*err = c.validate()).empty()) return false;
    // fluid_nodelet.cpp loadParams + applyScene
    std::string pr = preset;
    fl.get("preset", &pr);
    if (pr == "water") p->fluid = fluid::waterPreset();
    else if (pr == "honey") p->fluid = fluid::honeyPreset();
    else if (pr == "smoke") p->fluid = fluid::smokePreset();
    else return (*err = "preset '" + pr + "'", false);
    std::string kind = p->fluid.kind == fluid::FluidKind::kLiquid ? "liquid" : "smoke";
    fl.get("kind", &kind);
    if (kind == "liquid") p->fluid.kind = fluid::FluidKind::kLiquid;
    else if (kind == "smoke") p->fluid.kind = fluid::FluidKind::kSmoke;
    else return (*err = "kind '" + kind + "'", false);
    auto& f = p->fluid;
    fl.vec("domain_min", &f.domain_min);
    fl.vec("domain_max", &f.domain_max);
    fl.vec("gravity", &f.gravity);
    fl.get("voxel_size", &f.voxel_size);
    fl.get("open_top", &f.open_top);
    fl.get("density", &f.density);
    fl.get("cfl", &f.cfl);
    fl.get("max_substeps", &f.max_substeps);
    fl.get("min_substep", &f.min_substep);
    fl.get("pressure_tolerance", &f.pressure_tolerance);
    fl.get("pressure_max_iterations", &f.pressure_max_iterations);
    std::string solver = "mgpcg";  // as fluid_nodelet.cpp: mgpcg | icpcg
    fl.get("pressure_solver", &solver);
    if (solver == "mgpcg") f.pressure_solver = fluid::PressureSolver::kMultigrid;
    else if (solver == "icpcg") f.pressure_solver = fluid::PressureSolver::kIncompleteCholesky;
    else return (*err = "pressure_solver '" + solver + "' (mgpcg, icpcg)", false);
    fl.get("flip_ratio", &f.flip_ratio);
    fl.get("viscosity", &f.viscosity);
    fl.get("particles_per_axis", &f.particles_per_axis);
    fl.get("seed_jitter", &f.seed_jitter);
    fl.get("density_correction", &f.density_correction);
    fl.get("density_wall_release", &f.density_wall_release);
    fl.get("volume_matched_surface", &f.volume_matched_surface);
    fl.get("max_surface_shift", &f.max_surface_shift);
    fl.get("buoyancy_density", &f.buoyancy_density);
    fl.get("buoyancy_temperature", &f.buoyancy_temperature);
    fl.get("ambient_temperature", &f.ambient_temperature);
    fl.get("vorticity", &f.vorticity);
    fl.get("density_dissipation", &f.density_dissipation);
    fl.get("temperature_dissipation", &f.temperature_dissipation);
    fl.get("maccormack", &f.maccormack);
    fl.get("seed", &f.seed);
    fl.get("world_frame", &p->fluid_opt.world_frame);
    fl.get("background_thickness", &p->fluid_opt.background_thickness);
    if (!(*err = f.validate()).empty()) return false;
    const YAML::Node vols = fl.find("volumes"), ems = fl.find("emitters"), drs = fl.find("drains");
    for (std::size_t i = 0; vols && i < vols.size(); ++i) {
      fluid::InitialVolume v;
      *err = readShape(vols[i], &v.shape);
      if (vols[i]["velocity"] && !vec3(vols[i]["velocity"], &v.velocity)) *err = "velocity: [x, y, z]";
      if (vols[i]["density"]) v.density = vols[i]["density"].as<double>();
      if (vols[i]["temperature"]) v.temperature = vols[i]["temperature"].as<double>();
      if (!err->empty()) return (*err = "volumes[" + std::to_string(i) + "]: " + *err, false);
      p->volumes.push_back(v);
    }
    for (std::size_t i = 0; ems && i < ems.size(); ++i) {
      fluid::Emitter e;
      const YAML::Node n = ems[i];
      vec3(n["position"], &e.position);
      vec3(n["direction"], &e.direction);
      for (auto kv : {std::make_pair("radius", &e.radius), std::make_pair("speed", &e.speed),
                      std::make_pair("rate", &e.rate), std::make_pair("temperature", &e.temperature),
                      std::make_pair("start", &e.start), std::make_pair("duration", &e.duration)})
        if (n[kv.first]) *kv.second = n[kv.first].as<double>();
      p->emitters.push_back(e);
    }
    for (std::size_t i = 0; drs && i < drs.size(); ++i) {
      fluid::Drain d;
      *err = readShape(drs[i], &d.shape);
      if (!err->empty()) return (*err = "drains[" + std::to_string(i) + "]: " + *err, false);
      p->drains.push_back(d);
    }
    err->clear();
    // compositor_nodelet.cpp loadCompositorParams
    auto& r = p->render;
    cp.get("background_min_disparity", &p->comp_background_min_disparity);
    cp.get("ior", &r.ior);
    cp.vec("absorption", &r.absorption);
    cp.get("reflection_scale", &r.reflection_scale);
    cp.get("specular", &r.specular);
    cp.get("shininess", &r.shininess);
    cp.get("max_trace_steps", &r.max_trace_steps);
    cp.get("min_step_voxels", &r.min_step_voxels);
    cp.get("max_internal_bounces", &r.max_internal_bounces);
    cp.get("march_step", &r.march_step);
    cp.get("march_step_px", &r.march_step_px);
    cp.get("max_march_steps", &r.max_march_steps);
    cp.get("bisection_steps", &r.bisection_steps);
    cp.get("discontinuity_bias", &r.discontinuity_bias);
    cp.get("discontinuity_threshold", &r.discontinuity_threshold);
    cp.get("far_side_offset_px", &r.far_side_offset_px);
    cp.get("near_plane", &r.near_plane);
    cp.get("smoke_extinction", &r.smoke_extinction);
    cp.get("smoke_albedo", &r.smoke_albedo);
    cp.vec("smoke_rgb", &r.smoke_rgb);
    cp.get("smoke_ambient", &r.smoke_ambient);
    cp.get("smoke_step_voxels", &r.smoke_step_voxels);
    cp.get("smoke_light_resolution", &r.smoke_light_resolution);
    cp.vec("light_direction", &r.light_direction);
    cp.vec("light_rgb", &r.light_rgb);
    if (!(*err = r.validate()).empty()) return false;
  } catch (const std::exception& e) {
    *err = std::string("YAML: ") + e.what();
    return false;
  }
  return true;
}

}  // namespace batch
}  // namespace fiv
