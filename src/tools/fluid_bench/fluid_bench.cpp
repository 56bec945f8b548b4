// Benchmark of the fluid solver (a tool, not a test): ms per step and pressure iterations to a
// relative residual at 32^3, 64^3, 128^3 (or the sizes given), for both pressure solvers in the
// same run (MGPCG and the IC-PCG baseline), and a STREAM triad measured in the same run, so that
// the figures are ratios on a loaded machine.
//   fiv_fluid_bench [--sizes 32,64,128] [--steps 5] [--warmup 0] [--tolerance 1e-6] [--kind liquid|smoke]
//                   [--solvers mgpcg,icpcg] [--threads 0] [--stream-mb 256] [--phases] [--narrow-band 0]
// Columns: iterations of the velocity projection per step; pressure_ms = all pressure solves of a
// step (velocity projection + the particles' density projection), assemble_% = the share of
// assembling their systems in it; cg_ms = the CG iterations of the velocity projection alone;
// cells*it/s = unknowns x iterations / cg seconds (an MGPCG iteration is one V-cycle plus CG's
// vector passes); bound = triad bandwidth / bytes per unknown and iteration (the passes the
// iteration makes over the level arrays, counted in multigrid.cpp / pressure.cpp), of_bound =
// cells*it/s / bound; step_cpu_ms = the process's CPU time per step (all threads; less moved by the
// other jobs of a shared machine than step_ms, the wall time).
// Scene: a unit box, liquid filling the lower half (or smoke from a source), a sphere moving
// through it, so that the projection sees free surface and moving-solid faces.
#include "fluid_in_video/common/primitives.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "tools/common/cli.h"
#include "tools/common/cpu_clock.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace fiv;
using namespace fiv::fluid;

namespace {

std::vector<std::string> splitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) out.push_back(tok);
  return out;
}

// STREAM triad a = b + s c over arrays of `mb` MiB each on `threads` threads (one contiguous block
// per thread, first touch by its thread); best of 5, counted as 24 bytes per element (STREAM's
// convention, no write-allocate). GB/s.
double streamTriad(int threads, std::size_t mb) {
  const std::size_t n = mb * (std::size_t(1) << 20) / sizeof(double);
  std::unique_ptr<double[]> a(new double[n]), b(new double[n]), c(new double[n]);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  const auto blocks = [&](auto&& f) {
    tbb::parallel_for(tbb::blocked_range<int>(0, threads, 1), [&](const tbb::blocked_range<int>& r) {
      for (int t = r.begin(); t != r.end(); ++t) f(n * t / threads, n * (t + 1) / threads);
    }, tbb::simple_partitioner());
  };
  blocks([&](std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) {
      a[i] = 0.0;
      b[i] = 1.0;
      c[i] = 2.0;
    }
  });
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    blocks([&](std::size_t lo, std::size_t hi) {
      double* __restrict pa = a.get();
      const double* __restrict pb = b.get();
      const double* __restrict pc = c.get();
      for (std::size_t i = lo; i < hi; ++i) pa[i] = pb[i] + 3.0 * pc[i];
    });
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return 24.0 * double(n) / best / 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes_arg = "32,64,128", kind = "liquid", solvers_arg = "mgpcg,icpcg";
  int steps = 5, threads = 0, warmup = 0, narrow_band = 0;
  bool phases = false;
  double tol = 1e-6;
  std::size_t stream_mb = 256;
  cli::Parser cli("fiv_fluid_bench",
                  "usage: fiv_fluid_bench [--sizes 32,64,128] [--steps 5] [--warmup 0] [--tolerance 1e-6] [--kind liquid|smoke]\n"
                  "                       [--solvers mgpcg,icpcg] [--threads 0] [--stream-mb 256] [--phases] [--narrow-band 0]");
  cli.add()("sizes", cli::po::value(&sizes_arg)->default_value(sizes_arg), "grid sizes n (n^3 cells), comma separated")(
      "steps", cli::po::value(&steps)->default_value(steps), "steps per size and solver")(
      "warmup", cli::po::value(&warmup)->default_value(warmup), "steps before those (not timed; the first sorts the particles)")(
      "tolerance", cli::po::value(&tol)->default_value(tol), "relative residual of the pressure solve")(
      "kind", cli::po::value(&kind)->default_value(kind), "liquid or smoke")(
      "solvers", cli::po::value(&solvers_arg)->default_value(solvers_arg), "mgpcg, icpcg (comma separated)")(
      "threads", cli::po::value(&threads)->default_value(threads), "worker threads (0: every core)")(
      "stream-mb", cli::po::value(&stream_mb)->default_value(stream_mb), "MiB per STREAM triad array (0: no triad)")(
      "phases", cli::po::bool_switch(&phases), "also print the liquid step's phases (ms per step)")(
      "narrow-band", cli::po::value(&narrow_band)->default_value(narrow_band),
      "liquid: narrow_band_cells (0: particles everywhere)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (kind != "liquid" && kind != "smoke") return cli.usageError("--kind must be liquid or smoke");
  std::vector<int> sizes;
  for (const std::string& t : splitCommas(sizes_arg)) {
    const int n = std::atoi(t.c_str());
    if (n < 4) return cli.usageError("--sizes: '" + t + "' is not a grid size >= 4");
    sizes.push_back(n);
  }
  const std::vector<std::string> solvers = splitCommas(solvers_arg);
  for (const std::string& s : solvers)
    if (s != "mgpcg" && s != "icpcg") return cli.usageError("unknown solver '" + s + "' (mgpcg, icpcg)");
  if (steps < 1 || warmup < 0) return cli.usageError("--steps must be >= 1 and --warmup >= 0");
  if (threads <= 0) threads = tbb::info::default_concurrency();

  double triad = 0;
  if (stream_mb > 0) {
    const double triad1 = streamTriad(1, stream_mb);
    triad = threads > 1 ? streamTriad(threads, stream_mb) : triad1;
    std::printf("STREAM triad (%zu MiB arrays): %.1f GB/s on 1 thread, %.1f GB/s on %d\n", stream_mb, triad1, triad,
                threads);
  }
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  std::printf("threads %d\n", threads);
  std::printf("%-5s %-7s %-6s %6s %10s %9s %11s %10s %9s %9s %12s %10s %9s %10s %11s\n", "n", "kind", "solver", "levels",
              "unknowns", "pcg_iters", "pressure_ms", "assemble_%", "cg_ms", "step_ms", "cells*it/s", "bound",
              "of_bound", "rel_div", "step_cpu_ms");
  for (int n : sizes)
    for (const std::string& solver : solvers) {
      FluidParams p = kind == "smoke" ? smokePreset() : waterPreset();
      p.domain_min = {0, 0, 0};
      p.domain_max = {1, 1, 1};
      p.voxel_size = 1.0 / n;
      p.pressure_tolerance = tol;
      p.pressure_max_iterations = 5000;
      p.pressure_solver = solver == "mgpcg" ? PressureSolver::kMultigrid : PressureSolver::kIncompleteCholesky;
      p.narrow_band_cells = narrow_band;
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
      double step_ms = 0, step_cpu_ms = 0, pressure_ms = 0, assemble_ms = 0, cg_ms = 0, rel = 0, cells_it = 0, bytes = 0;
      StepReport::Phases ph;
      long iters = 0, unknowns = 0;
      int levels = 0;
      for (int k = -warmup; k < steps; ++k) {
        const double x = 0.3 + 0.02 * k;
        Mesh m = makeEllipsoid({float(x), 0.5f, 0.45f}, {0.15f, 0.15f, 0.15f});
        m.velocities.assign(m.numVertices(), Eigen::Vector3f(2.f, 0, 0));
        s.addMovingSolidKeyframe(m, s.time() + dt);
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cli::processCpuSeconds();
        const StepReport r = s.step(dt);
        if (k < 0) continue;
        step_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        step_cpu_ms += 1000.0 * (cli::processCpuSeconds() - c0);
        pressure_ms += r.pressure_ms;
        assemble_ms += r.pressure_assemble_ms;
        cg_ms += r.pressure_cg_ms;
        iters += r.pressure_iterations_max;
        rel = std::max(rel, r.max_relative_divergence);
        cells_it += double(r.pressure_unknowns) * r.pressure_iterations_max;
        bytes += r.pressure_iteration_bytes * r.pressure_iterations_max;
        unknowns += r.pressure_unknowns;
        levels = r.pressure_levels;
        ph.solid += r.phase_ms.solid;
        ph.sort += r.phase_ms.sort;
        ph.p2g += r.phase_ms.p2g;
        ph.surface += r.phase_ms.surface;
        ph.pressure += r.phase_ms.pressure;
        ph.extrapolate += r.phase_ms.extrapolate;
        ph.advect += r.phase_ms.advect;
        ph.density += r.phase_ms.density;
        ph.rest += r.phase_ms.rest;
      }
      const double cells_it_per_s = cg_ms > 0 ? cells_it / (cg_ms / 1000.0) : 0.0;
      // Unknowns x iterations per second if every byte moved at the triad bandwidth.
      const double bound = bytes > 0 && triad > 0 ? triad * 1e9 * cells_it / bytes : 0.0;
      std::printf("%-5d %-7s %-6s %6d %10ld %9.1f %11.1f %10.1f %9.1f %9.1f %12.3g %10.3g %9.2f %10.2e %11.1f\n", n,
                  kind.c_str(), solver.c_str(), levels, unknowns / steps, double(iters) / steps, pressure_ms / steps,
                  pressure_ms > 0 ? 100.0 * assemble_ms / pressure_ms : 0.0, cg_ms / steps, step_ms / steps,
                  cells_it_per_s, bound, bound > 0 ? cells_it_per_s / bound : 0.0, rel, step_cpu_ms / steps);
      if (phases && kind == "liquid")
        std::printf("      phases, ms/step: solid %.1f  sort %.1f  p2g %.1f  surface %.1f  pressure %.1f  extrapolate %.1f  "
                    "advect %.1f  density %.1f  rest %.1f; particles %zu, interior cells %zu\n",
                    ph.solid / steps, ph.sort / steps, ph.p2g / steps, ph.surface / steps, ph.pressure / steps,
                    ph.extrapolate / steps, ph.advect / steps, ph.density / steps, ph.rest / steps, s.particleCount(),
                    s.interiorCellCount());
      std::fflush(stdout);
    }
  return 0;
}
