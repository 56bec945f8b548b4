// fiv_render_bench: milliseconds per composited frame of the compositor, liquid and smoke, for
// 320x240 and 640x480 frames and 64^3 and 128^3 grids, on whatever EGL gives (Mesa llvmpipe on a
// CPU machine, the GPU through the EGL device platform on an NVIDIA host). Timing only, no
// assertions. Usage:
//   fiv_render_bench [--frames N] [--egl auto|device|surfaceless] [--sizes 320x240,640x480]
//                    [--grids 64,128] [--save DIR]
// The scene: a textured wall at 3 m with a near box (a depth discontinuity), a liquid blob
// resting in a pool (level set), or a smoke plume (density), both in a 1.6 m cube in front of
// the camera, upload of frame, depth and grid included in every frame's time. Liquid rows also
// time the fixed 2-px march (hierarchical_march false, the path before the min-depth pyramid),
// its frames interleaved with the default's: "ratio" = fixed / default, a same-run ratio (wall and
// process CPU time).
#include "fluid_in_video/render/compositor.h"
#include "tools/common/cli.h"
#include "tools/common/cpu_clock.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace {

using fiv::StereoCamera;
using fiv::VoxelGrid;

std::vector<int> parseList(const std::string& s, char sep) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) v.push_back(std::atoi(item.c_str()));
  return v;
}

cv::Mat checkerFrame(int w, int h) {
  cv::Mat f(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool c = ((x * 16 / w) + (y * 12 / h)) % 2;
      f.at<cv::Vec3b>(y, x) = c ? cv::Vec3b(230, 200, 120) : cv::Vec3b(60, 90, 150);
    }
  cv::rectangle(f, cv::Rect(w * 5 / 8, h / 4, w / 5, h / 2), cv::Scalar(200, 40, 40), cv::FILLED);
  return f;
}

cv::Mat1f sceneDepth(int w, int h) {
  cv::Mat1f d(h, w, 3.f);
  d(cv::Rect(w * 5 / 8, h / 4, w / 5, h / 2)).setTo(1.6f);
  return d;
}

VoxelGrid makeGrid(int n, bool smoke) {
  VoxelGrid g;
  const float side = 1.6f;
  g.voxel_size = side / n;
  g.origin = Eigen::Vector3f(-side / 2, -side / 2, 1.2f) + Eigen::Vector3f::Constant(g.voxel_size / 2);
  g.quantity = smoke ? "density" : "level_set";
  g.background = smoke ? 0.f : 3.f * g.voxel_size;
  g.resize(Eigen::Vector3i(n, n, n), g.background);
  const Eigen::Vector3f ball(0.1f, 0.1f, 1.9f);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Eigen::Vector3f p = g.centre(x, y, z);
        if (smoke) {
          const float r2 = (p - Eigen::Vector3f(0.f, 0.f, 2.f)).cwiseProduct(Eigen::Vector3f(1.f, 0.5f, 1.f)).squaredNorm();
          g.at(x, y, z) = 6.f * std::exp(-r2 / 0.08f) * (0.6f + 0.4f * std::sin(9.f * p.x() + 7.f * p.y()));
        } else {
          const float pool = 0.35f + 0.03f * std::sin(8.f * p.x()) * std::cos(6.f * p.z()) - p.y();  // y down
          const float blob = (p - ball).norm() - 0.3f;
          g.at(x, y, z) = std::max(-g.background, std::min(g.background, std::min(pool, blob)));
        }
      }
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 5;
  std::string egl = "auto", sizes = "320x240,640x480", grids = "64,128", save;
  fiv::cli::Parser cli("fiv_render_bench",
                       "usage: fiv_render_bench [--frames N] [--egl auto|device|surfaceless] [--sizes 320x240,640x480]\n"
                       "                        [--grids 64,128] [--save DIR]");
  cli.add()("frames", fiv::cli::po::value(&frames)->default_value(frames), "timed frames per case")(
      "egl", fiv::cli::po::value(&egl)->default_value(egl), "EGL platform: auto, device or surfaceless")(
      "sizes", fiv::cli::po::value(&sizes)->default_value(sizes), "frame sizes WxH, comma separated")(
      "grids", fiv::cli::po::value(&grids)->default_value(grids), "grid sizes n (n^3 cells), comma separated")(
      "save", fiv::cli::po::value(&save), "folder for the composited frames");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  frames = std::max(1, frames);
  fiv::render::EglPlatform platform;
  if (!fiv::render::parseEglPlatform(egl, &platform)) {
    std::fprintf(stderr, "--egl must be auto, device or surfaceless\n");
    return 2;
  }
  std::string err;
  auto compositor = fiv::render::Compositor::create(&err, platform);
  if (!compositor) {
    std::fprintf(stderr, "no compositor: %s\n", err.c_str());
    return 1;
  }
  std::printf("backend: %s\n", compositor->backend().summary().c_str());
  std::printf("%-8s %-6s %-6s %10s %10s %10s %16s %6s %10s %6s\n", "size", "grid", "fluid", "ms/frame", "min ms", "cpu ms",
              "fixed march ms", "ratio", "fixed cpu", "ratio");
  fiv::render::CompositorParams params;
  params.extend_faces.fill(false);  // the grid is in the camera frame here: no side of it is a domain side
  fiv::render::CompositorParams fixed_march = params;  // the march before the min-depth pyramid (eb9e92d)
  fixed_march.hierarchical_march = false;
  std::stringstream ss(sizes);
  std::string size;
  while (std::getline(ss, size, ',')) {
    int w = 0, h = 0;
    if (std::sscanf(size.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0) {
      std::fprintf(stderr, "bad size %s\n", size.c_str());
      return 2;
    }
    StereoCamera cam;
    cam.fx = cam.fy = 0.9 * w;
    cam.cx = (w - 1) / 2.0;
    cam.cy = (h - 1) / 2.0;
    cam.cx_right = cam.cx;
    cam.baseline = 0.12;
    cam.width = w;
    cam.height = h;
    const cv::Mat frame = checkerFrame(w, h);
    const cv::Mat1f depth = sceneDepth(w, h);
    for (int n : parseList(grids, ',')) {
      for (bool smoke : {false, true}) {
        const VoxelGrid grid = makeGrid(n, smoke);
        fiv::render::FluidVolume fluid;
        fluid.grid = &grid;
        cv::Mat out;
        if (!compositor->render(frame, depth, cam, fluid, params, &out, &err)) {  // warm-up
          std::fprintf(stderr, "render failed: %s\n", err.c_str());
          return 1;
        }
        // Frames of the two marches interleaved, so that both see the same load.
        double total = 0, best = 1e30, total_fixed = 0, cpu = 0, cpu_fixed = 0;
        for (int f = 0; f < frames; ++f) {
          auto t0 = std::chrono::steady_clock::now();
          double c0 = 1e3 * fiv::cli::processCpuSeconds();
          compositor->render(frame, depth, cam, fluid, params, &out, &err);
          const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          cpu += 1e3 * fiv::cli::processCpuSeconds() - c0;
          total += ms;
          best = std::min(best, ms);
          if (smoke) continue;  // the march is the liquid's
          cv::Mat other;
          t0 = std::chrono::steady_clock::now();
          c0 = 1e3 * fiv::cli::processCpuSeconds();
          compositor->render(frame, depth, cam, fluid, fixed_march, &other, &err);
          total_fixed += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          cpu_fixed += 1e3 * fiv::cli::processCpuSeconds() - c0;
        }
        if (smoke)
          std::printf("%-8s %-6d %-6s %10.1f %10.1f %10.1f %16s %6s %10s %6s\n", size.c_str(), n, "smoke", total / frames,
                      best, cpu / frames, "-", "-", "-", "-");
        else
          std::printf("%-8s %-6d %-6s %10.1f %10.1f %10.1f %16.1f %6.2f %10.1f %6.2f\n", size.c_str(), n, "liquid",
                      total / frames, best, cpu / frames, total_fixed / frames, total_fixed / total, cpu_fixed / frames,
                      cpu_fixed / cpu);
        std::fflush(stdout);
        if (!save.empty()) {
          cv::Mat bgr;
          cv::cvtColor(out, bgr, cv::COLOR_RGB2BGR);
          cv::imwrite(save + "/bench_" + size + "_" + std::to_string(n) + (smoke ? "_smoke" : "_liquid") + ".png", bgr);
        }
      }
    }
  }
  return 0;
}
