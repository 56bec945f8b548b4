// Drives the fluid solver with the synthetic scene's exact object meshes (no vision stages) and
// writes stills: the noise-free left image with the fluid drawn over it (liquid particles or
// smoke cells in front of the scene's depth), plus per-frame figures on stdout.
//   fiv_fluid_synthetic --out DIR [--scene walker] [--setup blob|hose|smoke] [--frames 30]
//                       [--voxel 0.04] [--every 5]
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/synthetic/scene.h"
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <string>

using namespace fiv;
using namespace fiv::fluid;

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string out, scene = "walker", setup = "blob";
  int frames = 30, every = 5;
  double voxel = 0.04;
  fiv::cli::Parser cli("fiv_fluid_synthetic",
                       "usage: fiv_fluid_synthetic --out DIR [--scene walker] [--setup blob|hose|smoke] [--frames 30]\n"
                       "                           [--voxel 0.04] [--every 5]\n"
                       "  The fluid solver driven by the synthetic scene's exact meshes; stills into DIR.\n");
  cli.add()("out", po::value(&out)->required(), "folder for the stills")(
      "scene", po::value(&scene)->default_value(scene), "walker | two_objects")(
      "setup", po::value(&setup)->default_value(setup), "blob | hose | smoke")(
      "frames", po::value(&frames)->default_value(frames), "object frames")(
      "every", po::value(&every)->default_value(every), "a still every n-th frame")(
      "voxel", po::value(&voxel)->default_value(voxel), "fluid voxel size (m)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;

  synthetic::SceneParams sp;
  sp.scene = scene;
  sp.frames = frames;
  synthetic::SceneRenderer ren(sp);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  ren.cameraToWorld(&R, &t);
  const StereoCamera cam = ren.camera();

  // Where the figure is at its first frame (world): the blob is dropped on it, the hose aimed at it.
  Eigen::Vector3f lo(0, 0, 0), hi(0, 0, 0);
  for (int i = 0; i < ren.numFrames(); ++i)
    if (ren.hasObject(i)) {
      Mesh m = ren.objectMeshAt(ren.frameTime(i));
      transformMesh(R.cast<float>(), t.cast<float>(), &m);
      boundingBox(m, &lo, &hi);
      break;
    }
  std::printf("figure at the first frame: x %.2f..%.2f y %.2f..%.2f z %.2f..%.2f m (fiv_world)\n", lo.x(), hi.x(), lo.y(),
              hi.y(), lo.z(), hi.z());
  const Eigen::Vector3d fc = (0.5 * (lo + hi)).cast<double>();
  FluidParams p = setup == "smoke" ? smokePreset() : (setup == "honey" ? honeyPreset() : waterPreset());
  p.domain_min = {-1.2, 1.4, 0.0};
  p.domain_max = {1.2, 2.6, setup == "hose" ? 1.28 : 2.0};
  p.voxel_size = voxel;
  FluidSolver s(p);
  if (!s.ok()) return std::fprintf(stderr, "%s\n", s.error().c_str()), 1;
  if (setup == "hose") {
    InitialVolume pool;
    pool.shape.min_corner = {-1.2, 1.4, 0.0};
    pool.shape.max_corner = {1.2, 2.6, 0.12};
    s.addVolume(pool);
    Emitter e;
    e.position = {-1.1, fc.y(), 0.62 * hi.z() + 0.1};
    e.direction = {1.0, 0.0, 0.3};
    e.radius = 0.06;
    e.speed = 3.5;
    e.rate = 0.008;
    s.addEmitter(e);
  } else if (setup == "smoke") {
    Emitter e;
    e.position = {fc.x() + 0.35, fc.y(), 0.06};
    e.direction = {0, 0, 1};
    e.radius = 0.12;
    e.speed = 0.5;
    e.rate = 0.03;
    s.addEmitter(e);
  } else {
    InitialVolume blob;
    blob.shape.type = ShapeType::kSphere;
    blob.shape.centre = {fc.x() + 0.1, fc.y(), std::min(double(hi.z()) + 0.27, p.domain_max.z() - 0.23)};
    blob.shape.radius = 0.22;
    s.addVolume(blob);
  }
  const auto toWorld = [&](Mesh m) {
    transformMesh(R.cast<float>(), t.cast<float>(), &m);
    return m;
  };
  bool static_set = false;
  double t0 = -1;
  for (int i = 0; i < ren.numFrames(); ++i) {
    if (!ren.hasObject(i)) continue;
    const synthetic::Frame f = ren.render(i, false);
    if (!static_set) {
      const std::string e = s.setStaticSolid(toWorld(f.background_mesh));
      if (!e.empty()) std::fprintf(stderr, "background: %s\n", e.c_str());
      static_set = true;
    }
    if (t0 < 0) t0 = f.time;
    const double ts = f.time - t0;
    const auto c0 = std::chrono::steady_clock::now();
    const std::string e = s.addMovingSolidKeyframe(toWorld(f.object_mesh), ts);
    if (!e.empty()) std::fprintf(stderr, "frame %d: %s\n", i, e.c_str());
    const StepReport r = s.advanceTo(ts);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
    std::printf("frame %2d t=%.3f s: %2d sub-steps, %3d PCG it max, %.0f ms (pressure %.0f ms), %zu particles, "
                "liquid %.4f m^3, inside object %.2e m^3, smoke %.4f, rel div %.1e\n",
                i, ts, r.substeps, r.pressure_iterations_max, ms, r.pressure_ms, r.particles, s.liquidVolume(),
                s.liquidVolumeInsideSolid(0.5 * voxel), s.totalSmoke(), r.max_relative_divergence);
    std::fflush(stdout);
    if ((i - ren.params().background_frames) % every != 0 && i != ren.numFrames() - 1) continue;
    cv::Mat img;
    cv::cvtColor(f.left_rgb, img, cv::COLOR_RGB2BGR);
    cv::Mat overlay = img.clone();
    const Eigen::Matrix3d Rt = R.transpose();
    const auto draw = [&](const Eigen::Vector3d& pw, const cv::Scalar& col, int rad) {
      const Eigen::Vector3d pc = Rt * (pw - t);
      if (pc.z() <= 0.05) return;
      const Eigen::Vector2d uv = cam.project(pc);
      const int u = int(uv.x()), v = int(uv.y());
      if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) return;
      if (pc.z() > f.left_depth.at<float>(v, u) + 0.02) return;  // hidden by the scene
      cv::circle(overlay, {u, v}, rad, col, -1);
    };
    if (p.kind == FluidKind::kLiquid) {
      for (const auto& q : s.particlePositions()) draw(q, cv::Scalar(255, 120, 30), 1);
    } else {
      const auto& d = s.density();
      const auto& g = s.grid();
      for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
          for (int ii = 0; ii < d.nx; ++ii)
            if (d(ii, j, k) > 0.1f) draw(g.origin + g.dx * Eigen::Vector3d(ii + 0.5, j + 0.5, k + 0.5), cv::Scalar(235, 235, 235), 2);
    }
    cv::addWeighted(overlay, 0.7, img, 0.3, 0, img);
    char name[256];
    std::snprintf(name, sizeof(name), "%s/fluid_%s_%02d.png", out.c_str(), setup.c_str(), i);
    cv::imwrite(name, img);
  }
  return 0;
}
