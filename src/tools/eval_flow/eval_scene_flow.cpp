// Scene-flow scorer against the synthetic ground truth: velocity error (m/s and relative) of
// the measured visible vertices for the forward (t->t+1) and backward (t->t-1) differences,
// and the left flow's endpoint error near object boundaries for each mask mode.
//
//   fiv_eval_scene_flow [--scene walker|two_objects] [--frames N] [--step N] [--method M]
//                       [--mask-mode none|fill|weight] [--speed S] [--stride N]
//                       [--noise GREY_SIGMA] [--disparity-noise PX] [--depth-fit 0|1] [--radius R]
#include "synthetic_flow_eval.h"
#include "tools/common/cli.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  fiv::flow::SyntheticEvalOptions o;
  fiv::cli::Parser cli("fiv_eval_scene_flow",
                       "usage: fiv_eval_scene_flow [--scene S] [--frames N] [--step N] [--method M] [--mask-mode X]\n"
                       "                           [--speed S] [--stride N] [--noise SIGMA] [--disparity-noise PX]\n"
                       "                           [--depth-fit 0|1] [--radius R] [--max-speed V]\n"
                       "  Scene flow against the synthetic ground truth (see the file's top).\n");
  cli.add()("scene", po::value(&o.scene.scene)->default_value(o.scene.scene), "walker | two_objects")(
      "frames", po::value(&o.scene.frames)->default_value(o.scene.frames), "frames of the scene")(
      "step", po::value(&o.frame_step)->default_value(o.frame_step), "evaluate every n-th object frame")(
      "method", po::value(&o.flow.method)->default_value(o.flow.method), "optical-flow back end")(
      "mask-mode", po::value(&o.flow.mask_mode)->default_value(o.flow.mask_mode), "none | fill | weight")(
      "speed", po::value(&o.scene.speed)->default_value(o.scene.speed), "object speed factor")(
      "stride", po::value(&o.vertex_stride)->default_value(o.vertex_stride), "pixels between visible-mesh vertices")(
      "noise", po::value(&o.scene.noise_sigma)->default_value(o.scene.noise_sigma), "grey noise sigma of the images")(
      "disparity-noise", po::value(&o.disparity_noise)->default_value(o.disparity_noise),
      "px of Gaussian noise on the ground-truth disparities")(
      "depth-fit", po::value(&o.scene_flow.depth_fit)->default_value(o.scene_flow.depth_fit), "0 | 1")(
      "radius", po::value(&o.scene_flow.discontinuity_radius)->default_value(o.scene_flow.discontinuity_radius),
      "discontinuity radius (px)")(
      "max-speed", po::value(&o.scene_flow.max_speed)->default_value(o.scene_flow.max_speed),
      "m/s, faster predictions unmeasured");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  for (const std::string& e : {o.scene.validate(), o.flow.validate(), o.scene_flow.validate()})
    if (!e.empty()) { std::cerr << e << '\n'; return 2; }
  const fiv::flow::SyntheticEvalResult r = fiv::flow::evaluateSyntheticSceneFlow(o);
  std::printf("scene %s, %d frames evaluated, flow %s / mask %s, disparity noise %.2f px, depth fit %d r %d, peak object speed %.3f m/s, "
              "%.1f ms per flow call\n", o.scene.scene.c_str(), r.frames, o.flow.method.c_str(), o.flow.mask_mode.c_str(),
              o.disparity_noise, o.scene_flow.depth_fit ? 1 : 0, o.scene_flow.discontinuity_radius, r.peak_speed, r.flow_ms);
  std::printf("| difference | measured | median err (m/s) | median err / peak speed | mean err (m/s) | median relative err | p99 / max err (m/s) |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [name, s] : {std::make_pair(std::string("forward t->t+1"), r.forward),
                                std::make_pair(std::string("backward t->t-1"), r.backward)})
    std::printf("| %s | %ld / %ld (%.1f %%) | %.4f | %.1f %% | %.4f | %.1f %% | %.2f / %.2f |\n", name.c_str(), s.measured,
                s.vertices, 100 * s.measured_fraction, s.median_error, 100 * s.median_error / r.peak_speed, s.mean_error,
                100 * s.median_relative, s.p99_error, s.max_error);
  std::printf("\n| mask mode | boundary EPE (px, <= %d px inside) | confidence-weighted boundary EPE | interior EPE (px) |\n|---|---|---|---|\n",
              o.boundary_band);
  for (const auto& [mode, e] : r.boundary_epe)
    std::printf("| %s | %.3f | %.3f | %.3f |\n", mode.c_str(), e, r.boundary_epe_weighted.at(mode), r.interior_epe.at(mode));
  return 0;
}
