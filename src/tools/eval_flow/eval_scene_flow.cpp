// Scene-flow scorer against the synthetic ground truth: velocity error (m/s and relative) of
// the measured visible vertices for the forward (t->t+1) and backward (t->t-1) differences,
// and the left flow's endpoint error near object boundaries for each mask mode.
//
//   fiv_eval_scene_flow [--scene walker|two_objects] [--frames N] [--step N] [--method M]
//                       [--mask-mode none|fill|weight] [--speed S] [--stride N]
//                       [--noise GREY_SIGMA] [--disparity-noise PX] [--depth-fit 0|1] [--radius R]
#include "synthetic_flow_eval.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  fiv::flow::SyntheticEvalOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const std::string v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--scene") o.scene.scene = v;
    else if (a == "--frames") o.scene.frames = std::atoi(v.c_str());
    else if (a == "--step") o.frame_step = std::atoi(v.c_str());
    else if (a == "--method") o.flow.method = v;
    else if (a == "--mask-mode") o.flow.mask_mode = v;
    else if (a == "--speed") o.scene.speed = std::atof(v.c_str());
    else if (a == "--stride") o.vertex_stride = std::atoi(v.c_str());
    else if (a == "--noise") o.scene.noise_sigma = std::atof(v.c_str());
    else if (a == "--disparity-noise") o.disparity_noise = std::atof(v.c_str());
    else if (a == "--depth-fit") o.scene_flow.depth_fit = v != "0";
    else if (a == "--radius") o.scene_flow.discontinuity_radius = std::atoi(v.c_str());
    else {
      std::cerr << "usage: fiv_eval_scene_flow [--scene S] [--frames N] [--step N] [--method M] [--mask-mode X]"
                   " [--speed S] [--stride N] [--noise SIGMA] [--disparity-noise PX]"
                   " [--depth-fit 0|1] [--radius R]\n";
      return 2;
    }
    ++i;
  }
  for (const std::string& e : {o.scene.validate(), o.flow.validate(), o.scene_flow.validate()})
    if (!e.empty()) { std::cerr << e << '\n'; return 2; }
  const fiv::flow::SyntheticEvalResult r = fiv::flow::evaluateSyntheticSceneFlow(o);
  std::printf("scene %s, %d frames evaluated, flow %s / mask %s, disparity noise %.2f px, depth fit %d r %d, peak object speed %.3f m/s, "
              "%.1f ms per flow call\n", o.scene.scene.c_str(), r.frames, o.flow.method.c_str(), o.flow.mask_mode.c_str(),
              o.disparity_noise, o.scene_flow.depth_fit ? 1 : 0, o.scene_flow.discontinuity_radius, r.peak_speed, r.flow_ms);
  std::printf("| difference | measured | median err (m/s) | median err / peak speed | mean err (m/s) | median relative err |\n|---|---|---|---|---|---|\n");
  for (const auto& [name, s] : {std::make_pair(std::string("forward t->t+1"), r.forward),
                                std::make_pair(std::string("backward t->t-1"), r.backward)})
    std::printf("| %s | %ld / %ld (%.1f %%) | %.4f | %.1f %% | %.4f | %.1f %% |\n", name.c_str(), s.measured, s.vertices,
                100 * s.measured_fraction, s.median_error, 100 * s.median_error / r.peak_speed, s.mean_error,
                100 * s.median_relative);
  std::printf("\n| mask mode | boundary EPE (px, <= %d px inside) | confidence-weighted boundary EPE | interior EPE (px) |\n|---|---|---|---|\n",
              o.boundary_band);
  for (const auto& [mode, e] : r.boundary_epe)
    std::printf("| %s | %.3f | %.3f | %.3f |\n", mode.c_str(), e, r.boundary_epe_weighted.at(mode), r.interior_epe.at(mode));
  return 0;
}
