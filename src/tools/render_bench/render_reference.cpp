// fiv_render_reference: the compositor against the exact reference render (issue 18 item 1), per
// synthetic scene, with the depth-discontinuity bias on and off (paper §6). For each scene: a pool
// round the object's feet and a ball of water (reference_case.h), the scene depth from our
// graph-cut stereo on the noisy pair with the background's planes as the compositor stage makes it
// (--depth stereo: without the planes), the reference ray-traced into the scene's true geometry.
// The compositor's light: the scene's own (--light scene, as the reference's), light_direction
// (configured) or what the compositor stage takes from the background's shading (background).
// Prints a markdown table; --save DIR writes input | reference | composite (bias on) sheets.
//   fiv_render_reference [--scenes walker,two_objects,lamp_walker,hall_objects,creature_box]
//                        [--frame 15] [--depth stereo|stereo_planar|exact|exact_background] [--save DIR] [--egl auto|device|surfaceless]
//                        [--light scene|configured|background]
#include "reference_case.h"
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  std::string scenes = "walker,two_objects,lamp_walker,hall_objects,creature_box", save, egl = "auto";
  int frame = 15;
  std::string depth = "stereo_planar", light = "scene";
  fiv::cli::Parser cli("fiv_render_reference",
                       "usage: fiv_render_reference [--scenes walker,two_objects,lamp_walker,hall_objects,creature_box]\n"
                       "                            [--frame 15] [--depth stereo|stereo_planar|exact|exact_background] [--save DIR] [--egl auto|device|surfaceless]\n"
                       "                            [--light scene|configured|background]");
  cli.add()("scenes", fiv::cli::po::value(&scenes)->default_value(scenes), "synthetic scenes, comma separated")(
      "frame", fiv::cli::po::value(&frame)->default_value(frame), "frame after the background frames")(
      "depth", fiv::cli::po::value(&depth)->default_value(depth), "scene depth: stereo (graph-cut), stereo_planar (with the background's planes), exact, or exact_background (the object's from stereo)")(
      "save", fiv::cli::po::value(&save), "folder for input | reference | composite sheets")(
      "egl", fiv::cli::po::value(&egl)->default_value(egl), "EGL platform: auto, device or surfaceless")(
      "light", fiv::cli::po::value(&light)->default_value(light),
      "the compositor's light: scene (the reference's), configured (light_direction) or background (the stage's estimate)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  using fiv::render_tools::SceneDepthSource;
  SceneDepthSource source = SceneDepthSource::kStereo;
  if (depth == "exact") source = SceneDepthSource::kExact;
  else if (depth == "exact_background") source = SceneDepthSource::kExactBackground;
  else if (depth == "stereo_planar") source = SceneDepthSource::kStereoPlanar;
  else if (depth != "stereo") return cli.usageError("--depth is stereo, stereo_planar, exact or exact_background");
  using fiv::render_tools::LightSource;
  LightSource light_source = LightSource::kScene;
  if (light == "configured") light_source = LightSource::kConfigured;
  else if (light == "background") light_source = LightSource::kBackground;
  else if (light != "scene") return cli.usageError("--light is scene, configured or background");
  fiv::render::EglPlatform platform;
  if (!fiv::render::parseEglPlatform(egl, &platform)) return std::fprintf(stderr, "bad --egl %s\n", egl.c_str()), 2;
  std::string err;
  auto compositor = fiv::render::Compositor::create(&err, platform);
  if (!compositor) return std::fprintf(stderr, "no compositor: %s\n", err.c_str()), 1;
  std::printf("backend: %s; frame %d after the background frames; scene depth: %s\n\n",
              compositor->backend().summary().c_str(), frame,
              source == SceneDepthSource::kExact ? "the scene's exact depth map"
              : source == SceneDepthSource::kExactBackground
                  ? "the exact background, the object's from graph-cut stereo within the ground-truth mask"
              : source == SceneDepthSource::kStereoPlanar
                  ? "graph-cut stereo, the background's planes fitted (planar_depth.h)"
                  : "graph-cut stereo (background: mean of the background pairs; object: ground-truth mask)");
  std::printf("light: %s\n\n", light.c_str());
  std::printf("| scene | liquid px | MAE bias on | SSIM bias on | MAE bias off | SSIM bias off | occluded px | changed there (on / off) | background stereo > 5 %% off | light off the scene's |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::stringstream ss(scenes);
  std::string scene;
  int rc = 0;
  while (std::getline(ss, scene, ',')) {
    fiv::render_tools::ReferenceCase c;
    if (!fiv::render_tools::runReferenceCase(scene, frame, compositor.get(), &c, &err, source, light_source)) {
      std::fprintf(stderr, "%s: %s\n", scene.c_str(), err.c_str());
      rc = 1;
      continue;
    }
    const std::string planes = source == SceneDepthSource::kStereoPlanar
                                   ? " (" + std::to_string(c.background_planes) + " planes, " +
                                         std::to_string(c.background_on_planes) + " px on them)"
                                   : "";
    std::printf("| %s (frame %d) | %d | %.2f | %.3f | %.2f | %.3f | %d | %d / %d | %d%s | %.1f deg |\n", scene.c_str(),
                c.frame, c.bias.fluid_pixels, c.bias.mae, c.bias.ssim, c.nobias.mae, c.nobias.ssim,
                c.bias.occluded_pixels, c.bias.occluded_changed, c.nobias.occluded_changed, c.stereo_background_bad,
                planes.c_str(), c.light_angle_deg);
    if (!c.light_note.empty()) std::printf("|   %s |\n", c.light_note.c_str());
    std::fflush(stdout);
    if (!save.empty()) {
      cv::Mat sheet, bgr;
      cv::hconcat(std::vector<cv::Mat>{c.input, c.reference, c.composite_bias}, sheet);
      cv::cvtColor(sheet, bgr, cv::COLOR_RGB2BGR);
      cv::imwrite(save + "/reference_" + scene + ".png", bgr);
    }
  }
  return rc;
}
