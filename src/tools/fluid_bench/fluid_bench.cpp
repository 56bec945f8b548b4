// Benchmark of the fluid solver (a tool, not a test): ms per step and pressure iterations to a
// relative residual at 32^3, 64^3, 128^3 (or the sizes given), on one core.
//   fiv_fluid_bench [--sizes 32,64,128] [--steps 5] [--tolerance 1e-6] [--kind liquid|smoke]
// Scene: a unit box, liquid filling the lower half (or smoke from a source), a sphere moving
// through it, so that the projection sees free surface and moving-solid faces.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/fluid_solver.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

using namespace fiv;
using namespace fiv::fluid;

int main(int argc, char** argv) {
  std::vector<int> sizes = {32, 64, 128};
  int steps = 5;
  double tol = 1e-6;
  std::string kind = "liquid";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) sizes.push_back(std::atoi(tok.c_str()));
    } else if (a == "--steps" && i + 1 < argc) {
      steps = std::atoi(argv[++i]);
    } else if (a == "--tolerance" && i + 1 < argc) {
      tol = std::atof(argv[++i]);
    } else if (a == "--kind" && i + 1 < argc) {
      kind = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--sizes 32,64,128] [--steps 5] [--tolerance 1e-6] [--kind liquid|smoke]\n", argv[0]);
      return 2;
    }
  }
  std::printf("%-6s %-8s %10s %10s %12s %10s %14s %12s\n", "n", "kind", "unknowns", "pcg_iters", "pressure_ms",
              "step_ms", "cells*it/s", "rel_div");
  for (int n : sizes) {
    FluidParams p = kind == "smoke" ? smokePreset() : waterPreset();
    p.domain_min = {0, 0, 0};
    p.domain_max = {1, 1, 1};
    p.voxel_size = 1.0 / n;
    p.pressure_tolerance = tol;
    p.pressure_max_iterations = 5000;
    FluidSolver s(p);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.error().c_str());
      return 1;
    }
    if (kind == "smoke") {
      Emitter e;
      e.position = {0.5, 0.5, 0.05};
      e.direction = {0, 0, 1};
      e.radius = 0.1;
      e.speed = 0.5;
      e.rate = 1.0;
      s.addEmitter(e);
    } else {
      InitialVolume v;
      v.shape.min_corner = {0, 0, 0};
      v.shape.max_corner = {1, 1, 0.5};
      s.addVolume(v);
    }
    const double dt = 0.01;
    double step_ms = 0, pressure_ms = 0, rel = 0;
    long iters = 0;
    long unknown_cells = 0;
    for (int k = 0; k < steps; ++k) {
      const double x = 0.3 + 0.02 * k;
      Mesh m = makeEllipsoid({float(x), 0.5f, 0.45f}, {0.15f, 0.15f, 0.15f});
      m.velocities.assign(m.numVertices(), Eigen::Vector3f(2.f, 0, 0));
      s.addMovingSolidKeyframe(m, s.time() + dt);
      const auto t0 = std::chrono::steady_clock::now();
      const StepReport r = s.step(dt);
      step_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      pressure_ms += r.pressure_ms;
      iters += r.pressure_iterations_max;
      rel = std::max(rel, r.max_relative_divergence);
      unknown_cells += kind == "smoke" ? long(n) * n * n : long(n) * n * n / 2;
    }
    const double cells_it_per_s = double(unknown_cells) / steps * double(iters) / steps / (pressure_ms / steps / 1000.0);
    std::printf("%-6d %-8s %10ld %10.1f %12.1f %10.1f %14.3g %12.2e\n", n, kind.c_str(), unknown_cells / steps,
                double(iters) / steps, pressure_ms / steps, step_ms / steps, cells_it_per_s, rel);
    std::fflush(stdout);
  }
  return 0;
}
