// Timing and accuracy side by side (docs/completion.md):
//   fiv_completion_bench velocity              velocity completion on 5k / 20k / 80k vertices
//   fiv_completion_bench surface [res=R]       our grid Poisson on 10k / 50k / 200k points
//   fiv_completion_bench cgal                  CGAL's Poisson on the same points (when built with CGAL)
//   fiv_completion_bench sequence [scene=walker|two_objects] [frames=N] [repeat=R] [solver=S]
//                                              ShapePredictor::process alone, per frame (CPU and wall ms, phases),
//                                              on the synthetic scene's ground-truth stereo and scene flow
// Points: the camera-facing half of an ellipsoid (+ its viewing-line points); scored against
// the closed ellipsoid.
#include "../../../test/core/completion/completion_fixtures.h"
#include "../../../test/core/completion/depth_points.h"
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/surface_completion.h"
#include "fluid_in_video/completion/velocity_completion.h"
#include "tools/common/cli.h"
#include "tools/common/cpu_clock.h"

#include <Eigen/Geometry>
#ifdef FIV_HAVE_SYNTHETIC
#include "fluid_in_video/synthetic/scene.h"
#endif

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#ifdef FIV_HAVE_CGAL
namespace fiv_bench {
// Defined in cgal_poisson.cpp (CGAL's headers stay in that one file).
bool cgalPoisson(const fiv::completion::OrientedPoints& pts, fiv::Mesh* out, std::string* error);
}
#endif

using namespace fiv;
using namespace fiv::completion;
using Clock = std::chrono::steady_clock;

namespace {
double ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

const Eigen::Vector3f kCentre(0.05f, -0.02f, 1.5f), kRadii(0.25f, 0.18f, 0.2f);

OrientedPoints ellipsoidPoints(int stacks, completion_test::EllipsoidScene* scene) {
  *scene = completion_test::makeEllipsoidScene(kCentre, kRadii, stacks);
  OrientedPoints pts = scene->visible;
  pts.append(viewingLinePoints(scene->left_mask, completion_test::testCamera(), false, scene->visible.points, ViewingLineParams()));
  return pts;
}

void scoreAndPrint(const char* name, std::size_t npts, const Mesh& m, const completion_test::EllipsoidScene& s, double t) {
  const MeshTopology topo = analyzeTopology(m);
  const MeshDistance md(s.truth);
  std::vector<double> vis, hid;
  for (const auto& p : m.positions) (p.z() < s.centre.z() ? vis : hid).push_back(md.distance(p));
  const DistanceStats dv = distanceStats(vis), dh = distanceStats(hid);
  std::printf("%-8s points %7zu  %8.0f ms  vertices %7zu  watertight %d (boundary %zu, non-manifold %zu)  visible median %.2f mm  "
              "hidden median %.1f max %.1f mm  volume ratio %.3f\n", name, npts, t, m.numVertices(), topo.watertight() ? 1 : 0,
              topo.boundary_edges, topo.non_manifold_edges, 1e3 * dv.median, 1e3 * dh.median, 1e3 * dh.max,
              signedVolume(m) / signedVolume(s.truth));
}
}  // namespace

#ifdef FIV_HAVE_SYNTHETIC
// The completion stage alone over a synthetic sequence: frames rendered first, then each
// repetition runs a fresh ShapePredictor over all of them (the first frame has no prediction).
// Keys of the sequence mode: scene, frames (0: 10), repeat, solver / multigrid / threads (-1: default).
int runSequence(const std::string& scene_name, int object_frames, int repeat, int solver, int multigrid, int threads) {
  synthetic::SceneParams sp;
  if (!scene_name.empty()) sp.scene = scene_name;
  sp.frames = object_frames > 0 ? object_frames : 10;
  const synthetic::SceneRenderer scene(sp);
  std::vector<CompletionFrame> frames;
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const synthetic::Frame f = scene.render(i);
    frames.push_back(completion_test::truthCompletionFrame(f, scene.camera()));
  }
  ShapePredictionParams pp;
  if (solver >= 0) pp.velocity.solver = static_cast<VelocitySolver>(solver);
  if (multigrid >= 0) pp.poisson.multigrid = multigrid != 0;
  if (threads >= 0) pp.poisson.threads = threads;
  std::vector<double> best_wall(frames.size(), 1e30), best_cpu(frames.size(), 1e30);
  std::vector<CompletionOutput> last(frames.size());
  for (int r = 0; r < repeat; ++r) {
    ShapePredictor predictor(pp);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const Clock::time_point t0 = Clock::now();
      const double c0 = 1e3 * fiv::cli::processCpuSeconds();
      last[k] = predictor.process(frames[k]);
      best_wall[k] = std::min(best_wall[k], ms(t0));
      best_cpu[k] = std::min(best_cpu[k], 1e3 * fiv::cli::processCpuSeconds() - c0);
    }
  }
  double sum_wall = 0, sum_cpu = 0;
  std::size_t later = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const CompletionOutput& o = last[k];
    std::printf("frame %2zu  %5zu points  %5zu vertices  wall %6.1f ms  cpu %6.1f ms  (poisson %6.1f, velocity %6.1f ms wall; "
                "%d poisson its, %d velocity its, volume %.4f m^3)%s%s\n", k, o.stereo_points, o.mesh.numVertices(), best_wall[k],
                best_cpu[k], o.ms_poisson, o.ms_velocity, o.poisson_iterations, o.velocity.iterations, o.volume,
                o.error.empty() ? "" : "  error: ", o.error.c_str());
    if (k > 0) {  // frames with a prediction: the steady state
      sum_wall += best_wall[k];
      sum_cpu += best_cpu[k];
      ++later;
    }
  }
  if (later) std::printf("mean over frames 1..%zu (best of %d): wall %.1f ms, cpu %.1f ms\n", later, repeat, sum_wall / later, sum_cpu / later);
  return 0;
}
#endif

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string mode = "velocity";
  int res = 72;
  // velocity mode (see below): max=V, old320k=0|1, only=NAME, sl=N, al=N.
  int max_vertices = 330000, old320k = 0;
  std::string only;
  int smoothed_levels = VelocityCompletionParams().amg_smoothed_levels;
  int aggressive_levels = 0;
  // sequence mode: scene=, frames=, repeat=, solver=, multigrid=, threads=.
  std::string seq_scene;
  int seq_frames = 0, repeat = 3, solver = -1, multigrid = -1, threads = -1;
  fiv::cli::Parser cli("fiv_completion_bench",
                       "usage: fiv_completion_bench velocity [max=V] [old320k=0|1] [only=NAME] [sl=N] [al=N]\n"
                       "       fiv_completion_bench surface [res=R]\n"
                       "       fiv_completion_bench cgal [res=R]\n"
                       "       fiv_completion_bench sequence [scene=S] [frames=N] [repeat=3] [solver=K] [multigrid=0|1] [threads=N]\n"
                       "  Completion timings and accuracy side by side (see the file's top; key=value or --key value).\n");
  cli.add()("mode", po::value(&mode)->default_value(mode), "velocity | surface | cgal | sequence")(
      "res", po::value(&res)->default_value(res), "Poisson grid cells along the longest side")(
      "max", po::value(&max_vertices)->default_value(max_vertices), "velocity: largest mesh (vertices)")(
      "old320k", po::value(&old320k)->default_value(old320k), "velocity: 1 = the old solvers above 80k vertices too")(
      "only", po::value(&only), "velocity: only the variants whose name starts with this")(
      "sl", po::value(&smoothed_levels)->default_value(smoothed_levels), "velocity: AMG smoothed levels")(
      "al", po::value(&aggressive_levels)->default_value(aggressive_levels), "velocity: AMG aggressive levels")(
      "scene", po::value(&seq_scene), "sequence: synthetic scene")(
      "frames", po::value(&seq_frames)->default_value(seq_frames), "sequence: object frames (0: 10)")(
      "repeat", po::value(&repeat)->default_value(repeat), "sequence: repetitions (the best counts)")(
      "solver", po::value(&solver)->default_value(solver), "sequence: VelocitySolver (-1: default)")(
      "multigrid", po::value(&multigrid)->default_value(multigrid), "sequence: Poisson multigrid 0 | 1 (-1: default)")(
      "threads", po::value(&threads)->default_value(threads), "sequence: Poisson threads (-1: default)");
  cli.positional("mode", 1);
  cli.allowKeyValue();
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
#ifdef FIV_HAVE_SYNTHETIC
  if (mode == "sequence") return runSequence(seq_scene, seq_frames, repeat, solver, multigrid, threads);
#endif
  if (mode == "velocity") {
    // fiv_completion_bench velocity [max=V] [old320k=0|1] [only=NAME]: every solver on the same meshes, in one
    // run (ratios are what count on a loaded machine). Cold = CG from zero, warm = from the rigid
    // fit (what completeVelocities does without a fallback). The old Jacobi/IC solves from zero
    // and the direct LDLT are skipped above 80k vertices unless old320k=1 (minutes there).
    // AMGa = AMG with aggressive coarsening of the finest level (amg_aggressive_levels = 1, the
    // default); AMG = plain aggregation on every level (al=0);
    // AMGt = AMG with translations only as near-null space.
    const bool old_big = old320k != 0;
    struct Variant { const char* name; VelocitySolver solver; bool cold; };
    const Variant variants[] = {
        {"Jacobi/0", VelocitySolver::kJacobiCg, true},          {"IC/0", VelocitySolver::kIncompleteCholeskyCg, true},
        {"Jacobi/fit", VelocitySolver::kJacobiCg, false},       {"AMG/0", VelocitySolver::kMultigridCg, true},
        {"AMG/fit", VelocitySolver::kMultigridCg, false},       {"AMGa/0", VelocitySolver::kMultigridCg, true},
        {"AMGa/fit", VelocitySolver::kMultigridCg, false},      {"AMGt/0", VelocitySolver::kMultigridCg, true},       {"LDLT", VelocitySolver::kDirect, false},
        {"BJacobi/0", VelocitySolver::kBlockJacobiCg, true}};
    for (int stacks : {50, 100, 200, 400}) {
      const Mesh m = makeEllipsoid(kCentre, kRadii, stacks, 2 * stacks);
      if (static_cast<int>(m.numVertices()) > max_vertices) break;
      const Eigen::Vector3f w(0.4f, -1.1f, 0.7f), t(0.3f, 0.1f, -0.2f);
      std::vector<Eigen::Vector3f> truth(m.numVertices());
      std::vector<std::uint8_t> measured(m.numVertices());
      for (std::size_t i = 0; i < truth.size(); ++i) {
        truth[i] = w.cross(m.positions[i] - kCentre) + t;
        measured[i] = m.positions[i].z() < kCentre.z();
      }
      const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
      for (const Variant& v : variants) {
        const bool old = v.solver == VelocitySolver::kJacobiCg || v.solver == VelocitySolver::kIncompleteCholeskyCg;
        if (((old && v.cold) || v.solver == VelocitySolver::kDirect) && m.numVertices() > 100000 && !old_big) continue;
        if (!only.empty() && std::string(v.name).rfind(only, 0) != 0) continue;
        VelocityCompletionParams p;
        p.solver = v.solver;
        p.amg_smoothed_levels = smoothed_levels;
        // AMGa: aggressive coarsening of the finest level (the default); AMG/AMGt: plain aggregation
        // of every level unless al= says otherwise
        p.amg_aggressive_levels = std::string(v.name).rfind("AMGa", 0) == 0 ? 1 : aggressive_levels;
        p.amg_rigid_rotations = std::string(v.name).rfind("AMGt", 0) != 0;  // AMGt: translations-only near-null space
        p.max_iterations = 20000;
        const Clock::time_point t0 = Clock::now();
        const std::clock_t c0 = std::clock();
        const VelocityCompletionResult r = completeVelocities(m, measured, truth, v.cold ? zero : std::vector<Eigen::Vector3f>(), p);
        const double elapsed = ms(t0), cpu = 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        double err = 0, peak = 0;
        for (std::size_t i = 0; i < truth.size(); ++i) {
          err = std::max(err, static_cast<double>((r.velocities[i] - truth[i]).norm()));
          peak = std::max(peak, static_cast<double>(truth[i].norm()));
        }
        std::printf("velocity %6zu vertices (%6d unknowns)  %-10s %8.0f ms wall, %8.0f ms cpu (setup %6.0f, solve %6.0f wall)  %5d iterations  residual %.1e  "
                    "levels %d (complexity %.2f)  max error %.1e of peak%s\n",
                    m.numVertices(), r.unknowns, v.name, elapsed, cpu, r.ms_setup, r.ms_solve, r.iterations, r.residual, r.amg_levels,
                    r.amg_operator_complexity, err / peak, r.error.empty() ? "" : ("  error: " + r.error).c_str());
        std::fflush(stdout);
      }
    }
    return 0;
  }
  const bool cgal = mode == "cgal";
  for (int stacks : {100, 224, 447}) {
    completion_test::EllipsoidScene s;
    const OrientedPoints pts = ellipsoidPoints(stacks, &s);
    if (!cgal) {
      PoissonParams pp;
      pp.resolution = res;
      const Clock::time_point t0 = Clock::now();
      const SurfaceCompletionResult r = completeSurface(pts, Eigen::Vector3f::Zero(), pp);
      const double elapsed = ms(t0);
      if (!r.error.empty()) { std::printf("error %s\n", r.error.c_str()); continue; }
      scoreAndPrint("grid", pts.size(), r.mesh, s, elapsed);
    } else {
#ifdef FIV_HAVE_CGAL
      Mesh m;
      std::string err;
      const Clock::time_point t0 = Clock::now();
      const bool ok = fiv_bench::cgalPoisson(pts, &m, &err);
      const double elapsed = ms(t0);
      if (!ok) { std::printf("cgal error: %s (%.0f ms)\n", err.c_str(), elapsed); continue; }
      scoreAndPrint("cgal", pts.size(), m, s, elapsed);
#else
      std::printf("built without CGAL\n");
      return 1;
#endif
    }
  }
  return 0;
}
