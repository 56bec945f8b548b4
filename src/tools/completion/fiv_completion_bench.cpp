// Timing and accuracy side by side (docs/completion.md):
//   fiv_completion_bench velocity              velocity completion on 5k / 20k / 80k vertices
//   fiv_completion_bench surface [res=R]       our grid Poisson on 10k / 50k / 200k points
//   fiv_completion_bench cgal                  CGAL's Poisson on the same points (when built with CGAL)
// Points: the camera-facing half of an ellipsoid (+ its viewing-line points); scored against
// the closed ellipsoid.
#include "../../../test/unit/completion/completion_fixtures.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/surface_completion.h"
#include "fluid_in_video/completion/velocity_completion.h"

#include <Eigen/Geometry>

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

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "velocity";
  int res = 72;
  for (int i = 2; i < argc; ++i) if (std::string(argv[i]).rfind("res=", 0) == 0) res = std::atoi(argv[i] + 4);
  if (mode == "velocity") {
    for (int stacks : {50, 100, 200}) {
      const Mesh m = makeEllipsoid(kCentre, kRadii, stacks, 2 * stacks);
      const Eigen::Vector3f w(0.4f, -1.1f, 0.7f), t(0.3f, 0.1f, -0.2f);
      std::vector<Eigen::Vector3f> truth(m.numVertices());
      std::vector<std::uint8_t> measured(m.numVertices());
      for (std::size_t i = 0; i < truth.size(); ++i) {
        truth[i] = w.cross(m.positions[i] - kCentre) + t;
        measured[i] = m.positions[i].z() < kCentre.z();
      }
      const std::vector<Eigen::Vector3f> zero(m.numVertices(), Eigen::Vector3f::Zero());
      for (int variant = 0; variant < 3; ++variant) {
        // 0: Jacobi from zero, 1: incomplete Cholesky from zero, 2: Jacobi from the rigid fit (default use)
        const bool ic = variant == 1;
        VelocityCompletionParams p;
        p.incomplete_cholesky = ic;
        p.max_iterations = 20000;
        const Clock::time_point t0 = Clock::now();
        const VelocityCompletionResult r = completeVelocities(m, measured, truth, variant == 2 ? std::vector<Eigen::Vector3f>() : zero, p);
        const double elapsed = ms(t0);
        double err = 0, peak = 0;
        for (std::size_t i = 0; i < truth.size(); ++i) {
          err = std::max(err, static_cast<double>((r.velocities[i] - truth[i]).norm()));
          peak = std::max(peak, static_cast<double>(truth[i].norm()));
        }
        std::printf("velocity %6zu vertices (%zu unknown)  %-10s %8.0f ms  %5d iterations  residual %.1e  max error %.1e of peak\n",
                    m.numVertices(), static_cast<std::size_t>(std::count(measured.begin(), measured.end(), 0)),
                    variant == 0 ? "Jacobi/0" : (variant == 1 ? "IC/0" : "Jacobi/fit"), elapsed, r.iterations, r.residual, err / peak);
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
