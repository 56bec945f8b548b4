// Benchmark of the fluid solver (a tool, not a test): ms per step and pressure iterations to a
// relative residual at 32^3, 64^3, 128^3 (or the sizes given), on one core, for both pressure
// solvers in the same run (MGPCG and the IC-PCG baseline), so that the ratios are comparable on
// a loaded machine.
//   fiv_fluid_bench [--sizes 32,64,128] [--steps 5] [--tolerance 1e-6] [--kind liquid|smoke]
//                   [--solvers mgpcg,icpcg]
// Columns: iterations of the velocity projection per step; pressure_ms = all pressure solves of
// a step (velocity projection + the particles' density projection, assembly included); cg_ms =
// the CG iterations of the velocity projection alone; cells*it/s = unknowns x iterations / cg
// seconds (one core; an MGPCG iteration costs one V-cycle, so more than an IC-PCG one).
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
  std::vector<std::string> solvers = {"mgpcg", "icpcg"};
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
    } else if (a == "--solvers" && i + 1 < argc) {
      solvers.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) {
        if (tok != "mgpcg" && tok != "icpcg") {
          std::fprintf(stderr, "unknown solver '%s' (mgpcg, icpcg)\n", tok.c_str());
          return 2;
        }
        solvers.push_back(tok);
      }
    } else {
      std::fprintf(stderr, "usage: %s [--sizes 32,64,128] [--steps 5] [--tolerance 1e-6] [--kind liquid|smoke] [--solvers mgpcg,icpcg]\n", argv[0]);
      return 2;
    }
  }
  std::printf("%-6s %-8s %-6s %6s %10s %10s %12s %10s %10s %14s %12s\n", "n", "kind", "solver", "levels", "unknowns",
              "pcg_iters", "pressure_ms", "cg_ms", "step_ms", "cells*it/s", "rel_div");
  for (int n : sizes)
  for (const std::string& solver : solvers) {
    FluidParams p = kind == "smoke" ? smokePreset() : waterPreset();
    p.domain_min = {0, 0, 0};
    p.domain_max = {1, 1, 1};
    p.voxel_size = 1.0 / n;
    p.pressure_tolerance = tol;
    p.pressure_max_iterations = 5000;
    p.pressure_solver = solver == "mgpcg" ? PressureSolver::kMultigrid : PressureSolver::kIncompleteCholesky;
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
    double step_ms = 0, pressure_ms = 0, cg_ms = 0, rel = 0;
    long iters = 0;
    double cells_it = 0;
    int levels = 0;
    long unknowns = 0;
    for (int k = 0; k < steps; ++k) {
      const double x = 0.3 + 0.02 * k;
      Mesh m = makeEllipsoid({float(x), 0.5f, 0.45f}, {0.15f, 0.15f, 0.15f});
      m.velocities.assign(m.numVertices(), Eigen::Vector3f(2.f, 0, 0));
      s.addMovingSolidKeyframe(m, s.time() + dt);
      const auto t0 = std::chrono::steady_clock::now();
      const StepReport r = s.step(dt);
      step_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      pressure_ms += r.pressure_ms;
      cg_ms += r.pressure_cg_ms;
      iters += r.pressure_iterations_max;
      rel = std::max(rel, r.max_relative_divergence);
      cells_it += double(r.pressure_unknowns) * r.pressure_iterations_max;
      unknowns += r.pressure_unknowns;
      levels = r.pressure_levels;
    }
    const double cells_it_per_s = cg_ms > 0 ? cells_it / (cg_ms / 1000.0) : 0.0;
    std::printf("%-6d %-8s %-6s %6d %10ld %10.1f %12.1f %10.1f %10.1f %14.3g %12.2e\n", n, kind.c_str(), solver.c_str(),
                levels, unknowns / steps, double(iters) / steps, pressure_ms / steps, cg_ms / steps, step_ms / steps,
                cells_it_per_s, rel);
    std::fflush(stdout);
  }
  return 0;
}
