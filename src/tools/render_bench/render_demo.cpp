// fiv_render_demo: composites a liquid (a shallow pool on the floor plus a ball of water behind
// the walker) and a smoke plume into frames of the synthetic walker scene, using the scene's
// exact left depth map as the scene depth, and writes input | water | smoke montages (JPEG).
// An analytic demo of the shaders (exact depth, analytic fluid), not pipeline output: the pictures
// in docs/render/ come from fiv_batch and fiv_render_reference. Usage:
//   fiv_render_demo OUT_DIR [frame indices, default 12 24]
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/synthetic/scene.h"
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

fiv::VoxelGrid worldGrid(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float voxel, const std::string& q,
                         float background) {
  fiv::VoxelGrid g;
  g.origin = lo;
  g.voxel_size = voxel;
  g.quantity = q;
  g.background = background;
  g.resize((((hi - lo) / voxel).array().round() + 1.f).cast<int>(), background);
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string out_dir;
  std::vector<int> frames;
  fiv::cli::Parser cli("fiv_render_demo",
                       "usage: fiv_render_demo OUT_DIR [frame indices, default 12 24]\n"
                       "  input | water | smoke montages of the synthetic walker scene (JPEG) into OUT_DIR.\n");
  cli.add()("out_dir", po::value(&out_dir)->required(), "output folder (first bare word)")(
      "frame", po::value(&frames), "frame index (the bare words after OUT_DIR)");
  cli.positional("out_dir", 1);
  cli.positional("frame");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (frames.empty()) frames = {12, 24};

  fiv::synthetic::SceneParams sp;
  sp.noise_sigma = 0.0;
  fiv::synthetic::SceneRenderer scene(sp);
  const fiv::StereoCamera cam = scene.camera();
  Eigen::Matrix3d Rwc;  // camera -> world
  Eigen::Vector3d twc;
  scene.cameraToWorld(&Rwc, &twc);
  fiv::render::FluidVolume water_fluid, smoke_fluid;
  // Grids live in the world frame (z up): world -> camera.
  const Eigen::Matrix3f R = Rwc.transpose().cast<float>();
  const Eigen::Vector3f t = (-(Rwc.transpose() * twc)).cast<float>();

  const float v = 0.025f;
  fiv::VoxelGrid water = worldGrid({-2.2f, 1.0f, -0.05f}, {2.2f, 3.9f, 0.95f}, v, "level_set", 3 * v);
  const Eigen::Vector3f ball(0.12f, 2.6f, 0.42f);
  for (int z = 0; z < water.dims.z(); ++z)
    for (int y = 0; y < water.dims.y(); ++y)
      for (int x = 0; x < water.dims.x(); ++x) {
        const Eigen::Vector3f p = water.centre(x, y, z);
        const float level = 0.10f + 0.012f * std::sin(7.f * p.x() + 3.f * p.y()) * std::cos(5.f * p.y());
        const float phi = std::min(p.z() - level, (p - ball).norm() - 0.30f);
        water.at(x, y, z) = std::max(-3 * v, std::min(3 * v, phi));
      }
  fiv::VoxelGrid smoke = worldGrid({-1.5f, 1.4f, 0.f}, {0.6f, 3.4f, 1.7f}, v, "density", 0.f);
  for (int z = 0; z < smoke.dims.z(); ++z)
    for (int y = 0; y < smoke.dims.y(); ++y)
      for (int x = 0; x < smoke.dims.x(); ++x) {
        const Eigen::Vector3f p = smoke.centre(x, y, z);
        const float r = 0.12f + 0.25f * p.z();  // a plume widening upwards
        const Eigen::Vector2f c(-0.55f + 0.15f * std::sin(2.5f * p.z()), 2.5f);
        const float d2 = (Eigen::Vector2f(p.x(), p.y()) - c).squaredNorm() / (r * r);
        const float swirl = 0.55f + 0.45f * std::sin(11.f * p.x() + 5.f * p.z()) * std::cos(9.f * p.y() - 4.f * p.z());
        smoke.at(x, y, z) = 9.f * std::exp(-d2) * swirl * std::min(1.f, 3.f * (1.7f - p.z()));
      }
  water_fluid.grid = &water;
  smoke_fluid.grid = &smoke;
  water_fluid.rotation = smoke_fluid.rotation = R;
  water_fluid.translation = smoke_fluid.translation = t;

  std::string err;
  auto compositor = fiv::render::Compositor::create(&err);
  if (!compositor) {
    std::fprintf(stderr, "no compositor: %s\n", err.c_str());
    return 1;
  }
  std::printf("backend: %s\n", compositor->backend().summary().c_str());
  fiv::render::CompositorParams params;
  // Light: the scene's own light direction is up and to the left; in the camera frame:
  params.light_direction = (R * Eigen::Vector3f(-0.35f, -0.55f, 0.76f)).normalized();
  for (int index : frames) {
    const fiv::synthetic::Frame f = scene.render(index);
    cv::Mat with_water, with_smoke;
    const auto t0 = std::chrono::steady_clock::now();
    if (!compositor->render(f.left_rgb, f.left_depth, cam, water_fluid, params, &with_water, &err) ||
        !compositor->render(f.left_rgb, f.left_depth, cam, smoke_fluid, params, &with_smoke, &err)) {
      std::fprintf(stderr, "render failed: %s\n", err.c_str());
      return 1;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    cv::Mat montage, bgr;
    cv::hconcat(std::vector<cv::Mat>{f.left_rgb, with_water, with_smoke}, montage);
    cv::cvtColor(montage, bgr, cv::COLOR_RGB2BGR);
    const std::string path = out_dir + "/walker_" + std::to_string(index) + ".jpg";
    cv::imwrite(path, bgr, {cv::IMWRITE_JPEG_QUALITY, 88});
    std::printf("frame %d: %s (water + smoke %.0f ms)\n", index, path.c_str(), ms);
  }
  return 0;
}
