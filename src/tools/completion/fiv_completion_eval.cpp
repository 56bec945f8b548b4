// Measures surface completion on exact fixtures (docs/completion.md figures):
//   fiv_completion_eval ellipsoid [key=value ...]
// keys: res, vl (viewing-line depth_fraction), screening, stacks, hidden_depth
#include "../../../test/unit/completion/completion_fixtures.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "fluid_in_video/completion/surface_completion.h"

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

using namespace fiv;
using namespace fiv::completion;

namespace {
std::map<std::string, double> parseArgs(int argc, char** argv, int first) {
  std::map<std::string, double> kv;
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq != std::string::npos) kv[a.substr(0, eq)] = std::stod(a.substr(eq + 1));
  }
  return kv;
}
double get(const std::map<std::string, double>& kv, const std::string& k, double d) {
  const auto it = kv.find(k);
  return it == kv.end() ? d : it->second;
}
}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "ellipsoid";
  const auto kv = parseArgs(argc, argv, 2);
  if (mode == "ellipsoid") {
    const auto s = completion_test::makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f),
                                                       static_cast<int>(get(kv, "stacks", 64)));
    const StereoCamera cam = completion_test::testCamera();
    const auto t0 = std::chrono::steady_clock::now();
    OrientedPoints pts = s.visible;
    ViewingLineParams vp;
    vp.depth_fraction = get(kv, "vl", vp.depth_fraction);
    const OrientedPoints vl = viewingLinePoints(s.left_mask, cam, false, s.visible.points, vp);
    pts.append(vl);
    PoissonParams pp;
    pp.resolution = static_cast<int>(get(kv, "res", pp.resolution));
    pp.screening = get(kv, "screening", pp.screening);
    pp.hidden_depth = get(kv, "hidden_depth", pp.hidden_depth);
    const SurfaceCompletionResult r = completeSurface(pts, Eigen::Vector3f::Zero(), pp);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.error.empty()) { std::printf("error: %s\n", r.error.c_str()); return 1; }
    const MeshTopology topo = analyzeTopology(r.mesh);
    const MeshDistance md(s.truth);
    std::vector<double> vis, hid;
    for (const auto& p : r.mesh.positions) (p.z() < s.centre.z() ? vis : hid).push_back(md.distance(p));
    const MeshDistance mr(r.mesh);
    double back = 0;  // truth -> result, hidden half (catches a missing back)
    for (const auto& p : s.truth.positions) if (p.z() >= s.centre.z()) back = std::max(back, mr.distance(p));
    const DistanceStats dv = distanceStats(vis), dh = distanceStats(hid);
    std::printf("points %zu + %zu viewing-line; grid %dx%dx%d; %d CG its; %.0f ms; %zu vertices; watertight %d\n",
                s.visible.size(), vl.size(), r.poisson.indicator.dims.x(), r.poisson.indicator.dims.y(),
                r.poisson.indicator.dims.z(), r.poisson.iterations, ms, r.mesh.numVertices(), topo.watertight() ? 1 : 0);
    std::printf("visible median %.2f mean %.2f max %.2f mm | hidden median %.2f mean %.2f max %.2f mm | truth->mesh hidden max %.2f mm | volume ratio %.3f\n",
                1e3 * dv.median, 1e3 * dv.mean, 1e3 * dv.max, 1e3 * dh.median, 1e3 * dh.mean, 1e3 * dh.max, 1e3 * back,
                signedVolume(r.mesh) / signedVolume(s.truth));
    return 0;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
