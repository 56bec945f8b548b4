// Measures surface completion on exact fixtures (docs/completion.md figures):
//   fiv_completion_eval ellipsoid [key=value ...]
// keys: res, vl (viewing-line depth_fraction)
//   fiv_completion_eval sequence [scene=0|1] [frames=N] [predict=0|1] [volume=0|1] [res=R] [csv=path]
// runs the completion stage's ShapePredictor over a synthetic scene (0 walker, 1 two_objects)
// with ground-truth stereo points (left depth inside the mask, normals from the depth map) and
// ground-truth scene flow, scoring each frame against the true closed object mesh.
//   fiv_completion_eval parts [scene=0|1] [frames=N] [cameras=1|2] [join=R] [vlap=L] [solver=0..4]
// velocity completion alone on the true closed meshes, hidden-vertex error per part (runParts).
//   fiv_completion_eval points --points P.ply --left L.png [--right R.png] --camera C.txt [--truth T.ply] [--out M.ply]
// one first frame of the completion stage (the core's defaults, config/completion.yaml's; no prediction) on
// oriented points and masks from files (C.txt: fx fy cx cy cx_right baseline width height):
// the volume (per connected component too), and with a truth mesh its volume; keys crease, sym
// (the priors on / off) and vl (the viewing lines' depth_fraction).
#include "../../../test/core/completion/completion_fixtures.h"
#include "../../../test/core/completion/depth_points.h"
#include "../../../test/core/completion/velocity_parts.h"
#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/completion/mesh_distance.h"
#include "tools/common/cli.h"
#ifdef FIV_HAVE_CGAL_CHECKS
#include "fluid_in_video/completion/mesh_checks.h"
#endif
#include "fluid_in_video/completion/shape_prediction.h"
#include "fluid_in_video/completion/surface_completion.h"
#ifdef FIV_HAVE_SYNTHETIC
#include "fluid_in_video/synthetic/scene.h"
#endif

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

using namespace fiv;
using namespace fiv::completion;

namespace {
double get(const std::map<std::string, double>& kv, const std::string& k, double d) {
  const auto it = kv.find(k);
  return it == kv.end() ? d : it->second;
}

#ifdef FIV_HAVE_SYNTHETIC
int runSequence(const std::map<std::string, double>& kv) {
  synthetic::SceneParams sp;
  sp.scene = get(kv, "scene", 0) == 0 ? "walker" : "two_objects";
  sp.frames = static_cast<int>(get(kv, "frames", 12));
  const synthetic::SceneRenderer scene(sp);
  const StereoCamera cam = scene.camera();
  ShapePredictionParams pp;
  pp.use_prediction = get(kv, "predict", 1) != 0;
  pp.preserve_volume = get(kv, "volume", 0) != 0;
  pp.poisson.resolution = static_cast<int>(get(kv, "res", pp.poisson.resolution));
  pp.viewing_lines.crease_prior = get(kv, "crease", 1) != 0;
  pp.viewing_lines.crease_max_bend_deg = get(kv, "bend", pp.viewing_lines.crease_max_bend_deg);
  pp.viewing_lines.crease_probe_fraction = get(kv, "probe", pp.viewing_lines.crease_probe_fraction);
  pp.viewing_lines.crease_length_factor = get(kv, "clen", pp.viewing_lines.crease_length_factor);
  pp.viewing_lines.depth_fraction = get(kv, "vl", pp.viewing_lines.depth_fraction);
  pp.velocity.laplacian_weight = get(kv, "vlap", pp.velocity.laplacian_weight);
  pp.velocity.tolerance = get(kv, "vtol", pp.velocity.tolerance);
  pp.poisson.screening = get(kv, "screening", pp.poisson.screening);
  pp.poisson.hidden_depth = get(kv, "hidden_depth", pp.poisson.hidden_depth);
  pp.predicted_weight = get(kv, "pw", pp.predicted_weight);
  pp.viewing_lines_every_frame = get(kv, "vlall", pp.viewing_lines_every_frame ? 1 : 0) != 0;
  pp.viewing_lines.symmetry_prior = get(kv, "sym", pp.viewing_lines.symmetry_prior ? 1 : 0) != 0;
  pp.viewing_lines.symmetry_min_iou = get(kv, "symiou", pp.viewing_lines.symmetry_min_iou);
  pp.viewing_lines.symmetry_weight = get(kv, "symw", pp.viewing_lines.symmetry_weight);
  pp.symmetry_every_frame = get(kv, "symall", pp.symmetry_every_frame ? 1 : 0) != 0;
  ShapePredictor predictor(pp);
  Mesh prev;
  double prev_t = 0;
  std::printf("frame watertight components visible_med_mm hidden_max_mm truth_to_mesh_max_mm volume_l gt_volume_l "
              "jitter_mm vel_hidden_med_pct vel_hidden_p90_pct points vertices ms ms_poisson ms_velocity cg_its\n");
  std::vector<double> jit, vis_med, hid_max, velerr;
  // Hidden-vertex velocity errors per true part (parts = connected components of the true mesh,
  // in the scene's order: walker torso, head, arm_near, leg_near, arm_far, leg_far; two_objects
  // crate, ball).
  std::map<int, std::vector<double>> part_err;
  int watertight = 0, frames = 0, cgal_ok = 0;
  std::size_t cgal_pairs = 0;
  std::vector<std::array<double, 3>> worst_obj;  // per object: visible median, hidden max, truth->mesh max (of size)
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const synthetic::Frame f = scene.render(i);
    const CompletionFrame in = completion_test::truthCompletionFrame(f, cam);
    const CompletionOutput out = predictor.process(in);
    if (!out.error.empty()) { std::printf("%d error: %s\n", i, out.error.c_str()); continue; }
    ++frames;
    const MeshTopology topo = analyzeTopology(out.mesh);
    watertight += topo.watertight();
    const MeshDistance gt(f.object_mesh), me(out.mesh);
    std::vector<double> dv, dh;
    for (std::size_t k = 0; k < out.mesh.numVertices(); ++k) (out.mesh.visible[k] ? dv : dh).push_back(gt.distance(out.mesh.positions[k]));
    double t2m = 0;
    for (const auto& p : f.object_mesh.positions) t2m = std::max(t2m, me.distance(p));
    // Velocity error of hidden vertices: GT velocity of the nearest GT vertex.
    double peak = 0;
    for (const auto& v : f.object_mesh.velocities) peak = std::max(peak, static_cast<double>(v.norm()));
    std::vector<double> ve;
    std::vector<int> gt_part;
    vertexComponents(f.object_mesh, &gt_part);
    for (std::size_t k = 0; k < out.mesh.numVertices(); ++k) {
      if (out.mesh.visible[k]) continue;
      std::size_t best = 0;
      float bd = 1e30f;
      for (std::size_t g = 0; g < f.object_mesh.numVertices(); ++g) {
        const float d = (f.object_mesh.positions[g] - out.mesh.positions[k]).squaredNorm();
        if (d < bd) { bd = d; best = g; }
      }
      ve.push_back(100.0 * (out.mesh.velocities[k] - f.object_mesh.velocities[best]).norm() / peak);
      part_err[gt_part[best]].push_back(ve.back());
    }
    double jitter = std::nan("");
    if (!prev.empty()) {
      std::vector<double> dj;
      for (std::size_t k = 0; k < prev.numVertices(); ++k) dj.push_back(me.distance(prev.positions[k] + static_cast<float>(f.time - prev_t) * prev.velocities[k]));
      jitter = distanceStats(dj).mean;
      jit.push_back(jitter);
    }
    std::sort(ve.begin(), ve.end());
    const DistanceStats sv = distanceStats(dv), sh = distanceStats(dh);
    vis_med.push_back(sv.median);
    hid_max.push_back(sh.max);
    const double vmed = ve.empty() ? 0 : ve[ve.size() / 2];
    velerr.push_back(vmed);
    std::printf("%d %d %zu %.2f %.1f %.1f %.3f %.3f %.2f %.1f %.1f %zu %zu %.0f %.0f %.0f %d%s%s\n", i, topo.watertight() ? 1 : 0, topo.components,
                1e3 * sv.median, 1e3 * sh.max, 1e3 * t2m, 1e3 * out.volume, 1e3 * signedVolume(f.object_mesh), 1e3 * jitter, vmed,
                ve.empty() ? 0 : ve[ve.size() * 9 / 10], in.stereo.size(), out.mesh.numVertices(), out.ms_total, out.ms_poisson,
                out.ms_velocity, out.velocity.iterations, out.note.empty() ? "" : "  # ",
                out.note.c_str());
    if (get(kv, "ply", 0) != 0) {  // ply=1: frame meshes for inspection (/tmp/fiv_completion_<frame>_{mesh,truth}.ply)
      writePly("/tmp/fiv_completion_" + std::to_string(i) + "_mesh.ply", out.mesh);
      writePly("/tmp/fiv_completion_" + std::to_string(i) + "_truth.ply", f.object_mesh);
      // The first frame's input points: stereo (visible 1) and viewing-line points (visible 0).
      if (i == sp.background_frames) {
        const OrientedPoints vl = viewingLinePoints(in.left_mask, cam, false, in.stereo.points, pp.viewing_lines);
        Mesh pts;
        for (std::size_t k = 0; k < in.stereo.size(); ++k) {
          pts.positions.push_back(in.stereo.points[k]); pts.normals.push_back(in.stereo.normals[k]); pts.visible.push_back(1);
        }
        for (std::size_t k = 0; k < vl.size(); ++k) {
          pts.positions.push_back(vl.points[k]); pts.normals.push_back(vl.normals[k]); pts.visible.push_back(0);
        }
        std::vector<SymmetryInfo> syminfo;
        const OrientedPoints sym = symmetryPoints(in.left_mask, cam, in.stereo, pp.viewing_lines, &syminfo);
        for (const SymmetryInfo& si : syminfo)
          std::printf("  symmetry: contour IoU %.3f centre (%.3f %.3f %.3f) %zu points, rim depth %.3f, bound %.3f, fit %.3f (%zu), creases %.2f\n", si.iou,
                      si.centre.x(), si.centre.y(), si.centre.z(), si.points, si.rim_depth, si.bound_depth, si.fit_depth,
                      si.smooth_fits, si.crease_fraction);
        for (std::size_t k = 0; k < sym.size(); ++k) {
          pts.positions.push_back(sym.points[k]); pts.normals.push_back(sym.normals[k]); pts.visible.push_back(2);
        }
        writePly("/tmp/fiv_completion_" + std::to_string(i) + "_points.ply", pts);
      }
    }
#ifdef FIV_HAVE_CGAL_CHECKS
    {  // CGAL's checks of the published mesh (mesh_checks.h)
      const CgalMeshCheck cg = checkMeshCgal(out.mesh);
      cgal_ok += cg.ok();
      cgal_pairs += cg.intersecting_pairs;
      std::printf("  cgal: %s\n", describe(cg).c_str());
    }
#endif
    // Per object (groups of touching true parts: walker = 1, two_objects = crate, ball).
    const std::vector<ObjectScore> objs = scoreObjects(out.mesh, f.object_mesh);
    if (worst_obj.size() < objs.size()) worst_obj.resize(objs.size(), std::array<double, 3>{0, 0, 0});
    for (std::size_t o = 0; o < objs.size(); ++o) {
      const ObjectScore& s = objs[o];
      std::printf("  object %zu (size %.0f mm, %zu vertices): visible median %.2f mm (%.2f %%), hidden median %.1f mm, "
                  "hidden max %.1f mm (%.1f %%), truth->mesh max %.1f mm (%.1f %%)\n", o, 1e3 * s.size, s.vertices,
                  1e3 * s.visible_median, 100 * s.visible_median / s.size, 1e3 * s.hidden_median, 1e3 * s.hidden_max,
                  100 * s.hidden_max / s.size, 1e3 * s.truth_to_mesh_max, 100 * s.truth_to_mesh_max / s.size);
      worst_obj[o][0] = std::max(worst_obj[o][0], s.visible_median / s.size);
      worst_obj[o][1] = std::max(worst_obj[o][1], s.hidden_max / s.size);
      worst_obj[o][2] = std::max(worst_obj[o][2], s.truth_to_mesh_max / s.size);
    }
    prev = out.mesh;
    prev_t = f.time;
  }
  for (std::size_t o = 0; o < worst_obj.size(); ++o)
    std::printf("object %zu worst over frames: visible median %.2f %%, hidden max (mesh->truth) %.1f %%, truth->mesh max %.1f %% of its size\n",
                o, 100 * worst_obj[o][0], 100 * worst_obj[o][1], 100 * worst_obj[o][2]);
  auto mean = [](const std::vector<double>& v) { double s = 0; for (double x : v) s += x; return v.empty() ? 0 : s / v.size(); };
  for (auto& kv2 : part_err) {
    std::sort(kv2.second.begin(), kv2.second.end());
    std::printf("part %d: hidden velocity error median %.1f %% p90 %.1f %% of peak (%zu vertex-frames)\n", kv2.first,
                kv2.second[kv2.second.size() / 2], kv2.second[kv2.second.size() * 9 / 10], kv2.second.size());
  }
#ifdef FIV_HAVE_CGAL_CHECKS
  std::printf("cgal: %d/%d frames pass (two-manifold, closed, no self-intersection, every component outward, bound a volume); "
              "%zu self-intersecting triangle pairs in all\n", cgal_ok, frames, cgal_pairs);
#endif
  std::printf("summary: %d/%d watertight, visible median %.2f mm, hidden max (mean over frames) %.1f mm, jitter %.2f mm, "
              "hidden velocity error median %.1f %% of peak\n", watertight, frames, 1e3 * mean(vis_med), 1e3 * mean(hid_max),
              1e3 * mean(jit), mean(velerr));
  return 0;
}

// fiv_completion_eval parts [scene=0|1] [frames=N] [cameras=1|2] [join=R] [vlap=L] [solver=0..4]
// (solver: 0 auto, 1 multigrid, 2 Jacobi, 3 incomplete Cholesky, 4 direct)
// Velocity completion alone on the true closed meshes: vertices seen by the left (and
// right, cameras=2) camera are measured with their true velocities, the others completed; the
// hidden vertices' error is reported per part (connected component of the true mesh). join=R
// (metres, default 0.03; 0 = off) first joins the parts where they touch (joinParts), so that
// the rigidity term, not the per-component rigid fit, has to separate their motions.
int runParts(const std::map<std::string, double>& kv) {
  synthetic::SceneParams sp;
  sp.scene = get(kv, "scene", 0) == 0 ? "walker" : "two_objects";
  sp.frames = static_cast<int>(get(kv, "frames", 12));
  const synthetic::SceneRenderer scene(sp);
  const StereoCamera cam = scene.camera();
  VelocityCompletionParams vp;
  vp.laplacian_weight = get(kv, "vlap", vp.laplacian_weight);
  vp.solver = static_cast<VelocitySolver>(static_cast<int>(get(kv, "solver", 0)));
  const bool both = get(kv, "cameras", 2) == 2;
  const float join = static_cast<float>(get(kv, "join", 0.03));
  completion_test::PartVelocityEvaluator ev(vp);
  std::printf("frame vertices measured joints components iterations residual ms\n");
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const synthetic::Frame f = scene.render(i);
    const std::vector<std::uint8_t> vis = completion_test::cameraVisible(
        f.object_mesh, cam, f.left_depth, f.left_mask, both ? f.right_depth : cv::Mat(), f.right_mask);
    std::vector<int> part;
    vertexComponents(f.object_mesh, &part);
    std::size_t joints = 0;
    const Mesh joined = join > 0 ? completion_test::joinParts(f.object_mesh, part, join, &joints) : f.object_mesh;
    const auto t0 = std::chrono::steady_clock::now();
    const VelocityCompletionResult r = ev.addFrame(joined, part, vis);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.error.empty()) { std::printf("%d error: %s\n", i, r.error.c_str()); continue; }
    std::printf("%d %zu %zu %zu %d %d %.1e %.0f\n", i, f.object_mesh.numVertices(),
                static_cast<std::size_t>(std::count(vis.begin(), vis.end(), 1)), joints, r.components, r.iterations, r.residual, ms);
  }
  const char* walker[] = {"torso", "head", "arm_near", "leg_near", "arm_far", "leg_far"};
  const char* two[] = {"crate", "ball"};
  for (int p = 0; p < ev.parts(); ++p) {
    const char* name = sp.scene == "walker" ? (p < 6 ? walker[p] : "?") : (p < 2 ? two[p] : "?");
    std::printf("part %d %-8s hidden velocity error median %5.1f %% p90 %5.1f %% of peak  (%zu hidden / %zu measured vertex-frames, "
                "%d frames unmeasured)\n", p, name, ev.median(p), ev.quantile(p, 0.9), ev.hidden(p), ev.measured(p), ev.unmeasuredFrames(p));
  }
  return 0;
}
#endif

// " (a + b ...)": the volumes (l) of a mesh's connected components (objects), when more than one.
void printComponentVolumes(const Mesh& mesh) {
  std::vector<int> label;
  const int nc = vertexComponents(mesh, &label);
  if (nc < 2) return;
  std::vector<Mesh> parts(nc);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Mesh& m = parts[label[t[0]]];
    const int base = static_cast<int>(m.positions.size());
    for (int k = 0; k < 3; ++k) m.positions.push_back(mesh.positions[t[k]]);
    m.triangles.emplace_back(base, base + 1, base + 2);
  }
  for (int c = 0; c < nc; ++c) std::printf("%s%.2f", c == 0 ? " (" : " + ", 1e3 * signedVolume(parts[c]));
  std::printf(")");
}

int runPoints(const std::string& points, const std::string& left, const std::string& right, const std::string& camera,
              const std::string& truth, const std::string& out_ply, const std::map<std::string, double>& kv) {
  Mesh pm;
  std::string err;
  if (!readPly(points, &pm, &err) || !pm.hasNormals()) { std::fprintf(stderr, "%s: %s\n", points.c_str(), err.empty() ? "no normals" : err.c_str()); return 1; }
  StereoCamera cam;
  std::FILE* cf = std::fopen(camera.c_str(), "r");
  if (!cf || std::fscanf(cf, "%lf %lf %lf %lf %lf %lf %d %d", &cam.fx, &cam.fy, &cam.cx, &cam.cy, &cam.cx_right, &cam.baseline,
                         &cam.width, &cam.height) != 8) { std::fprintf(stderr, "%s: not 8 numbers\n", camera.c_str()); return 1; }
  std::fclose(cf);
  CompletionFrame in;
  in.camera = cam;
  in.left_mask = cv::imread(left, cv::IMREAD_GRAYSCALE);
  if (!right.empty()) in.right_mask = cv::imread(right, cv::IMREAD_GRAYSCALE);
  if (in.left_mask.empty()) { std::fprintf(stderr, "%s: no image\n", left.c_str()); return 1; }
  in.stereo.points = pm.positions;
  in.stereo.normals = pm.normals;
  ShapePredictionParams pp;
  pp.viewing_lines.crease_prior = get(kv, "crease", pp.viewing_lines.crease_prior ? 1 : 0) != 0;
  pp.viewing_lines.symmetry_prior = get(kv, "sym", pp.viewing_lines.symmetry_prior ? 1 : 0) != 0;
  pp.viewing_lines.depth_fraction = get(kv, "vl", pp.viewing_lines.depth_fraction);
  ShapePredictor predictor(pp);
  const CompletionOutput r = predictor.process(in);
  if (!r.error.empty()) { std::printf("error: %s\n", r.error.c_str()); return 1; }
  std::printf("points %zu stereo + %zu viewing-line + %zu symmetry, volume %.2f l", r.stereo_points, r.viewing_line_points,
              r.symmetry_points, 1e3 * r.volume);
  printComponentVolumes(r.mesh);
  if (!truth.empty()) {
    Mesh tm;
    if (!readPly(truth, &tm, &err)) { std::fprintf(stderr, "%s: %s\n", truth.c_str(), err.c_str()); return 1; }
    std::printf(", truth %.2f l", 1e3 * signedVolume(tm));
    printComponentVolumes(tm);
    std::printf(" (%+.1f %%)", 100.0 * (r.volume / signedVolume(tm) - 1.0));
  }
  std::printf("\n");
  if (!out_ply.empty()) writePly(out_ply, r.mesh);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string mode = "ellipsoid";
  // key=value (or --key value), numbers; which keys a mode reads: the file's top and docs/completion.md.
  const char* kKeys[] = {"stacks", "vl", "crease", "res", "screening", "hidden_depth", "scene", "frames", "predict",
                         "volume", "ply", "probe", "cameras", "join", "vlap", "solver", "bend", "clen", "pw", "sym",
                         "symall", "symiou", "symw", "vlall", "vtol"};
  fiv::cli::Parser cli("fiv_completion_eval",
                       "usage: fiv_completion_eval ellipsoid [key=value ...]\n"
                       "       fiv_completion_eval sequence [scene=0|1] [frames=N] [predict=0|1] [volume=0|1] [res=R] ...\n"
                       "       fiv_completion_eval parts [scene=0|1] [frames=N] [cameras=1|2] [join=R] [vlap=L] [solver=0..4]\n"
                       "       fiv_completion_eval points --points P.ply --left L.png [--right R.png] --camera C.txt [--truth T.ply]\n"
                       "                          [--out M.ply] [crease=0|1] [sym=0|1] [vl=F]\n"
                       "  Surface / velocity completion on exact fixtures, or one first frame on files (see the file's top).\n");
  std::string points, left, right, camera, truth, out_ply;
  cli.add()("mode", po::value(&mode)->default_value(mode), "ellipsoid | sequence | parts | points");
  cli.add()("points", po::value(&points), "points: oriented points (PLY with normals)");
  cli.add()("left", po::value(&left), "points: left mask (PNG)");
  cli.add()("right", po::value(&right), "points: right mask (PNG), optional");
  cli.add()("camera", po::value(&camera), "points: fx fy cx cy cx_right baseline width height (text)");
  cli.add()("truth", po::value(&truth), "points: true closed mesh (PLY), optional");
  cli.add()("out", po::value(&out_ply), "points: the completed mesh (PLY), optional");
  for (const char* k : kKeys) cli.add()(k, po::value<double>(), "(key=value, a number)");
  cli.positional("mode", 1);
  cli.allowKeyValue();
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  std::map<std::string, double> kv;
  for (const char* k : kKeys)
    if (cli.given(k)) kv[k] = cli.values()[k].as<double>();
  if (mode == "points") return runPoints(points, left, right, camera, truth, out_ply, kv);
  if (mode == "ellipsoid") {
    const auto s = completion_test::makeEllipsoidScene(Eigen::Vector3f(0.05f, -0.02f, 1.5f), Eigen::Vector3f(0.25f, 0.18f, 0.2f),
                                                       static_cast<int>(get(kv, "stacks", 64)));
    const StereoCamera cam = completion_test::testCamera();
    const auto t0 = std::chrono::steady_clock::now();
    OrientedPoints pts = s.visible;
    ViewingLineParams vp;
    vp.depth_fraction = get(kv, "vl", vp.depth_fraction);
    vp.crease_prior = get(kv, "crease", 1) != 0;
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
#ifdef FIV_HAVE_SYNTHETIC
  if (mode == "sequence") return runSequence(kv);
  if (mode == "parts") return runParts(kv);
#endif
  return cli.usageError("unknown mode " + mode);
}
