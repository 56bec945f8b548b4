// fiv_liquid_look: what the rendered liquid looks like on the synthetic hose scene, before and
// after issue 18 (items 2-4). The walker scene's exact object meshes push the fluid solver with
// the hose scene of config/scene_walker_hose.yaml (pool 0.16 m, the hose aimed at the chest);
// at each chosen frame the liquid is composited into the frame (scene depth: the exact depth
// map) twice: "before" = the solver's 4 cm level set with no face continued (the old output),
// "after" = the particles' surface (particle_surface.h) with the domain's sides continued.
// Per frame it prints:
//   jet coverage: along the jet's visible path (the free jet's centre from the nozzle,
//     free_jet.h, until it meets the scene or the jet's front), the share of the pixels across the free jet's image
//     (its rim's extent across the path) that see liquid, pixels the scene hides left out; for
//     "after" also that share in 8 bins across the jet, its top and bottom bins by time along the
//     path, and in brackets the share across 2 x the nozzle's radius (the measure before 18c: a
//     jet as thick as the nozzle all along);
//   open-face pixels: liquid pixels whose surface lies on an open face of the domain (within
//     half a voxel of a side or the top, its normal (from the liquid's depth) within 37 degrees
//     of the face's): a wall of water.
//   jet particles: the particles within 0.2 m of that path above the pool, their offset from it
//     (up, in the vertical plane of the path, and sideways) and speed over the free jet's, as
//     percentiles, and up by time beside the free jet's half thickness: where the simulated jet
//     runs against the one the coverage is taken on.
// --save DIR writes before | after sheets. --pour: instead of the hose, the default scene's pour
// (config/scene_default.yaml: 7 cm, 1.5 m/s straight down, a full column) held where the fluid
// stage places it on walker.bag, 0.4 m above the walker's head at the first object frame; its
// coverage is taken the same way, and also across a coherent stream's width (2 r sqrt(v0 / v):
// the flux pi r^2 v kept while it speeds up), which a falling column narrows to.
//   fiv_liquid_look [--frames 10,16,24] [--save DIR] [--pour] [--droplet-radius 0.02] [--spray-neighbours 6]
//                   [--max-stretch 4]   (the particle surface's parameters, particle_surface.h)
//                   [--cfl 1] [--flip-ratio 0.95] [--density-correction 1]   (the solver's, fluid_params.h)
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/free_jet.h"
#include "fluid_in_video/fluid/particle_surface.h"
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/synthetic/scene.h"
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Eigen::Vector3d;

struct Look {
  double jet_coverage = 0.0;    // 0..1, of the free jet's width (free_jet.h)
  double jet_coverage_stream = 0.0;  // 0..1, of a coherent stream's width (2 r sqrt(v0 / v))
  double jet_coverage_2r = 0.0;  // 0..1, of 2 x the nozzle's radius round the centre's path (the old measure)
  int jet_samples = 0;
  std::array<int, 8> across_covered{}, across_total{};  // by offset across the free jet, top to bottom in 8 bins
  std::array<int, 8> top_covered{}, top_total{}, bottom_covered{}, bottom_total{};  // its top / bottom bin by time
                                                                                      // along the path (0.05 s bins)
  int open_face_pixels = 0;
  int liquid_pixels = 0;
};

// The hose of config/scene_walker_hose.yaml.
fiv::fluid::Emitter hoseEmitter() {
  fiv::fluid::Emitter e;
  e.position = {-1.0, 2.0, 0.95};
  e.direction = Vector3d(1.0, 0.0, 0.3).normalized();
  e.radius = 0.06;
  e.speed = 3.0;
  e.rate = 0.034;
  return e;
}
// The default scene's pour (config/scene_default.yaml) where the fluid stage places it on walker.bag.
fiv::fluid::Emitter pourEmitter() {
  fiv::fluid::Emitter e;
  e.position = {-0.27, 2.01, 1.88};
  e.direction = Vector3d(0.0, 0.0, -1.0);
  e.radius = 0.07;
  e.speed = 1.5;
  e.rate = 0.0231;
  return e;
}
bool g_pour = false;
fiv::fluid::Emitter jetEmitter() { return g_pour ? pourEmitter() : hoseEmitter(); }
const fiv::fluid::FreeJet& jet() {
  static const fiv::fluid::FreeJet j(jetEmitter(), Vector3d(0, 0, -9.81));
  return j;
}

Look measure(const cv::Mat1f& liquid_depth, const cv::Mat1f& scene_depth, const fiv::StereoCamera& cam,
             const Eigen::Matrix3d& R_cw, const Eigen::Vector3d& t_cw, const fiv::fluid::GridSpec& domain, double voxel,
             double jet_age) {
  Look look;
  const Eigen::Matrix3d R_wc = R_cw.transpose();
  const Vector3d t_wc = -(R_wc * t_cw);
  const fiv::fluid::FreeJet& kJet = jet();
  const double radius = jetEmitter().radius, speed0 = jetEmitter().speed;
  // Jet: along the centre's path from the nozzle until it meets the scene, the pixels across the
  // free jet's image (its rim's extent across the path's image), those the scene hides left out.
  int covered = 0, total = 0, covered_2r = 0, total_2r = 0, covered_stream = 0, total_stream = 0;
  const auto seen = [&](const Eigen::Vector2d& q, double z, bool* hit) {
    const int x = int(std::lround(q.x())), y = int(std::lround(q.y()));
    if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) return false;
    if (std::isfinite(scene_depth(y, x)) && scene_depth(y, x) < z - 0.05) return false;  // the scene in front
    *hit = std::isfinite(liquid_depth(y, x));
    return true;
  };
  for (double t = 0.0; t < std::min(1.0, jet_age); t += 0.002) {  // the jet's front is jet_age from the nozzle
    const Vector3d pw = kJet.centre(t);
    if (pw.z() < 0.0) break;
    const Vector3d pc = R_wc * pw + t_wc;
    if (pc.z() <= 0.1) continue;
    const Eigen::Vector2d uv = cam.project(pc);
    if (uv.x() < 1 || uv.y() < 1 || uv.x() > cam.width - 2 || uv.y() > cam.height - 2) continue;
    const double zs = scene_depth(int(std::lround(uv.y())), int(std::lround(uv.x())));
    if (std::isfinite(zs) && zs < pc.z() - 0.05) break;  // the jet meets the scene (the walker)
    const Vector3d vel = R_wc * kJet.velocity(t);
    const Eigen::Vector2d along = (cam.project(pc + 0.01 * vel.normalized()) - uv).normalized();
    const Eigen::Vector2d across(-along.y(), along.x());
    double lo = 1e9, hi = -1e9;
    for (int k = 0; k < 64; ++k) {
      const double s = (cam.project(R_wc * kJet.rim(t, 2 * M_PI * k / 64) + t_wc) - uv).dot(across);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    bool hit = false;
    for (double s = lo; s <= hi; s += 0.5) {
      if (!seen(uv + s * across, pc.z(), &hit)) continue;
      const int bin = std::min(7, int((s - lo) / (hi - lo) * 8));
      ++total;
      covered += hit;
      ++look.across_total[bin];
      look.across_covered[bin] += hit;
      const int tb = std::min(7, int(t / 0.05));
      if (bin == 0) ++look.top_total[tb], look.top_covered[tb] += hit;
      if (bin == 7) ++look.bottom_total[tb], look.bottom_covered[tb] += hit;
    }
    const double half = radius * cam.fx / pc.z();
    for (double s = -half; s <= half; s += 0.5)
      if (seen(uv + s * across, pc.z(), &hit)) ++total_2r, covered_2r += hit;
    const double stream = half * std::sqrt(speed0 / kJet.velocity(t).norm());
    for (double s = -stream; s <= stream; s += 0.5)
      if (seen(uv + s * across, pc.z(), &hit)) ++total_stream, covered_stream += hit;
    ++look.jet_samples;
  }
  look.jet_coverage = total ? double(covered) / total : 0.0;
  look.jet_coverage_2r = total_2r ? double(covered_2r) / total_2r : 0.0;
  look.jet_coverage_stream = total_stream ? double(covered_stream) / total_stream : 0.0;
  // Open faces: the sides and the top (the floor is a real surface).
  const Vector3d lo = domain.origin, hi = domain.maxCorner();
  for (int y = 1; y + 1 < cam.height; ++y)
    for (int x = 1; x + 1 < cam.width; ++x) {
      const float z = liquid_depth(y, x);
      if (!std::isfinite(z)) continue;
      ++look.liquid_pixels;
      const auto at = [&](int u, int v) {
        const double zz = liquid_depth(v, u);
        return Vector3d((u - cam.cx) / cam.fx * zz, (v - cam.cy) / cam.fy * zz, zz);
      };
      const Vector3d p = at(x, y);
      const Vector3d dx = at(x + 1, y) - at(x - 1, y), dy = at(x, y + 1) - at(x, y - 1);
      if (!dx.allFinite() || !dy.allFinite()) continue;
      const Vector3d n = R_cw * dx.cross(dy).normalized();
      const Vector3d pw = R_cw * p + t_cw;
      for (int f = 0; f < 6; ++f) {
        if (f == 4) continue;  // the floor
        const int a = f / 2;
        const double plane = f % 2 ? hi[a] : lo[a];
        bool on = std::abs(pw[a] - plane) < 0.5 * voxel && std::abs(n[a]) > 0.8;
        for (int b = 0; b < 3 && on; ++b)
          if (b != a) on = pw[b] > lo[b] - voxel && pw[b] < hi[b] + voxel;
        if (on) {
          ++look.open_face_pixels;
          break;
        }
      }
    }
  return look;
}

// Percentiles of the jet's particles against the free jet's centre path: overall, and in the
// vertical plane by time along the path (0.05 s bins) beside the free jet's own extent there.
struct JetParticles {
  std::size_t count = 0;
  std::array<double, 3> up{}, side{}, speed{};  // p2 / p50 / p98 (m), p10 / p50 / p90 (ratio)
  std::array<std::array<double, 3>, 8> up_by_t{};  // p2 / p50 / p98 (m)
  std::array<double, 8> free_half{};                // the free jet's half thickness there (m, at the bin's middle)
  std::array<std::size_t, 8> n_by_t{};
};

JetParticles jetParticles(const fiv::fluid::FluidSolver& solver) {
  const fiv::fluid::FreeJet& kJet = jet();
  std::vector<double> up, side, speed;
  std::array<std::vector<double>, 8> ut;
  const auto frame = [&](double t, Vector3d* lateral, Vector3d* normal) {
    const Vector3d vel = kJet.velocity(t);
    // A vertical pour has no plane of its bend: its lateral axis is the world's x.
    const Vector3d l = vel.cross(Vector3d::UnitZ());
    *lateral = l.norm() > 1e-6 * vel.norm() ? l.normalized() : Vector3d::UnitX();
    *normal = lateral->cross(vel).normalized();
  };
  const std::vector<Vector3d> x = solver.particlePositions(), v = solver.particleVelocities();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Vector3d& q = x[i];
    if (q.z() < 0.35 || (!g_pour && q.x() > 0.0)) continue;  // above the pool (the hose: before the walker)
    double best = 1e9, bt = 0;
    for (double t = 0; t < 0.8; t += 0.002) {
      const double d = (q - kJet.centre(t)).norm();
      if (d < best) best = d, bt = t;
    }
    if (best > 0.2) continue;
    Vector3d lateral, normal;
    frame(bt, &lateral, &normal);
    const Vector3d on = kJet.centre(bt);
    up.push_back((q - on).dot(normal));
    side.push_back((q - on).dot(lateral));
    speed.push_back(v[i].norm() / kJet.velocity(bt).norm());
    ut[std::min(7, int(bt / 0.05))].push_back(up.back());
  }
  JetParticles j;
  j.count = up.size();
  const auto pct = [](std::vector<double> v, double a, double b, double c) {
    std::sort(v.begin(), v.end());
    const auto at = [&](double f) { return v.empty() ? 0.0 : v[std::size_t(f * double(v.size() - 1))]; };
    return std::array<double, 3>{at(a), at(b), at(c)};
  };
  j.up = pct(up, 0.02, 0.5, 0.98);
  j.side = pct(side, 0.02, 0.5, 0.98);
  j.speed = pct(speed, 0.1, 0.5, 0.9);
  for (int b = 0; b < 8; ++b) {
    j.up_by_t[b] = pct(ut[b], 0.02, 0.5, 0.98);
    j.n_by_t[b] = ut[b].size();
    const double t = 0.05 * (b + 0.5);
    Vector3d lateral, normal;
    frame(t, &lateral, &normal);
    for (int k = 0; k < 64; ++k)
      j.free_half[b] = std::max(j.free_half[b], (kJet.rim(t, 2 * M_PI * k / 64) - kJet.centre(t)).dot(normal));
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  std::string frames_arg = "10,16,24", save;
  fiv::fluid::ParticleSurfaceParams surface;
  fiv::fluid::FluidParams fp = fiv::fluid::waterPreset();
  fiv::cli::Parser cli("fiv_liquid_look", "usage: fiv_liquid_look [--frames 10,16,24] [--save DIR]");
  cli.add()("frames", fiv::cli::po::value(&frames_arg)->default_value(frames_arg),
            "frames after the background frames, comma separated")(
      "save", fiv::cli::po::value(&save), "folder for the before | after sheets")(
      "pour", fiv::cli::po::bool_switch(&g_pour), "the default scene's pour instead of the hose")(
      "droplet-radius", fiv::cli::po::value(&surface.droplet_radius)->default_value(surface.droplet_radius),
      "m, a spray particle's drop")(
      "spray-neighbours", fiv::cli::po::value(&surface.spray_neighbours)->default_value(surface.spray_neighbours),
      "fewer neighbours: spray")(
      "max-stretch", fiv::cli::po::value(&surface.max_stretch)->default_value(surface.max_stretch),
      "longest / shortest axis of a kernel")(
      "cfl", fiv::cli::po::value(&fp.cfl)->default_value(fp.cfl), "the solver's cells travelled per sub-step")(
      "flip-ratio", fiv::cli::po::value(&fp.flip_ratio)->default_value(fp.flip_ratio), "the solver's FLIP / PIC blend")(
      "density-correction", fiv::cli::po::value(&fp.density_correction)->default_value(fp.density_correction),
      "the solver's density projection (0 = off)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  std::set<int> wanted;
  {
    std::stringstream ss(frames_arg);
    std::string item;
    while (std::getline(ss, item, ',')) wanted.insert(std::atoi(item.c_str()));
  }
  std::string err;
  auto compositor = fiv::render::Compositor::create(&err);
  if (!compositor) return std::fprintf(stderr, "no compositor: %s\n", err.c_str()), 1;

  fiv::synthetic::SceneParams sp;
  sp.frames = *wanted.rbegin() + 1;
  const fiv::synthetic::SceneRenderer ren(sp);
  const fiv::StereoCamera cam = ren.camera();
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d t_cw;
  ren.cameraToWorld(&R_cw, &t_cw);
  fp.domain_min = {-1.2, 1.4, 0.0};
  fp.domain_max = {1.2, 2.6, g_pour ? 2.0 : 1.2};  // the pour starts at 1.88 m
  fp.voxel_size = 0.04;
  fiv::fluid::FluidSolver solver(fp);
  fiv::fluid::InitialVolume pool;
  pool.shape.min_corner = {-1.2, 1.4, 0.0};
  pool.shape.max_corner = {1.2, 2.6, 0.16};
  solver.addVolume(pool);
  if (const std::string e = solver.addEmitter(jetEmitter()); !e.empty())
    return std::fprintf(stderr, "emitter: %s\n", e.c_str()), 1;
  const auto toWorld = [&](fiv::Mesh m) {
    fiv::transformMesh(R_cw.cast<float>(), t_cw.cast<float>(), &m);
    return m;
  };
  const Eigen::Matrix3f R_wc = R_cw.transpose().cast<float>();
  const Eigen::Vector3f t_wc = (-(R_cw.transpose() * t_cw)).cast<float>();

  std::printf("backend: %s\n\n", compositor->backend().summary().c_str());
  std::printf("| frame | jet coverage before | after (of 2 r) | open-face pixels before | after | liquid pixels before | after | particle surface ms |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  const double t0 = ren.frameTime(sp.background_frames);
  for (int i = sp.background_frames; i < ren.numFrames(); ++i) {
    const fiv::synthetic::Frame f = ren.render(i);
    if (i == sp.background_frames) solver.setStaticSolid(toWorld(f.background_mesh));
    solver.addMovingSolidKeyframe(toWorld(f.object_mesh), f.time - t0);
    solver.advanceTo(f.time - t0);
    const int k = i - sp.background_frames;
    if (!wanted.count(k)) continue;
    const auto c0 = std::chrono::steady_clock::now();
    const fiv::VoxelGrid after = fiv::fluid::liquidSurfaceLevelSet(solver, surface);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
    const fiv::VoxelGrid before = solver.liquidLevelSet();
    cv::Mat out[2];
    Look looks[2];
    for (int which = 0; which < 2; ++which) {
      fiv::render::CompositorParams p;
      if (which == 0) p.extend_faces.fill(false);
      fiv::render::FluidVolume vol;
      vol.grid = which == 0 ? &before : &after;
      vol.rotation = R_wc;
      vol.translation = t_wc;
      cv::Mat depth;
      if (!compositor->render(f.left_rgb, f.left_depth, cam, vol, p, &out[which], &depth, &err))
        return std::fprintf(stderr, "render: %s\n", err.c_str()), 1;
      looks[which] = measure(depth, f.left_depth, cam, R_cw, t_cw, solver.grid(), vol.grid->voxel_size,
                             f.time - t0 - jetEmitter().start);
    }
    std::printf("| %d (%.2f s) | %.1f %% | %.1f %% (%.1f %%) | %d | %d | %d | %d | %.0f |\n", i, f.time - t0,
                100 * looks[0].jet_coverage, 100 * looks[1].jet_coverage, 100 * looks[1].jet_coverage_2r,
                looks[0].open_face_pixels, looks[1].open_face_pixels, looks[0].liquid_pixels, looks[1].liquid_pixels, ms);
    const auto shares = [](const std::array<int, 8>& c, const std::array<int, 8>& n) {
      std::string out;
      for (int b = 0; b < 8; ++b)
        out += (b ? " " : "") + (n[b] ? std::to_string(int(std::lround(100.0 * c[b] / n[b]))) : std::string("-"));
      return out;
    };
    const Look& a = looks[1];
    if (g_pour)
      std::printf("|   a coherent stream's width (2 r sqrt(v0 / v)) covered: before %.1f %%, after %.1f %% |\n",
                  100 * looks[0].jet_coverage_stream, 100 * a.jet_coverage_stream);
    std::printf("|   after, across the free jet (top to bottom, 8 bins): %s %%; its top bin by time (0.05 s bins): %s %%, "
                "its bottom bin: %s %% |\n", shares(a.across_covered, a.across_total).c_str(),
                shares(a.top_covered, a.top_total).c_str(), shares(a.bottom_covered, a.bottom_total).c_str());
    const JetParticles j = jetParticles(solver);
    std::printf("|   jet particles %zu: up p2 / p50 / p98 %.3f / %.3f / %.3f m, sideways %.3f / %.3f / %.3f m, "
                "speed / free jet's p10 / p50 / p90 %.2f / %.2f / %.2f |\n",
                j.count, j.up[0], j.up[1], j.up[2], j.side[0], j.side[1], j.side[2], j.speed[0], j.speed[1], j.speed[2]);
    std::printf("|   up p2 / p98 by time (cm; the free jet's half thickness):");
    for (int b = 0; b < 8; ++b)
      if (j.n_by_t[b] >= 20)
        std::printf(" %.1f / %.1f (%.1f)", 100 * j.up_by_t[b][0], 100 * j.up_by_t[b][2], 100 * j.free_half[b]);
    std::printf(" |\n");
    std::fflush(stdout);
    if (!save.empty()) {
      cv::Mat sheet, bgr;
      cv::hconcat(std::vector<cv::Mat>{out[0], out[1]}, sheet);
      cv::cvtColor(sheet, bgr, cv::COLOR_RGB2BGR);
      char name[64];
      std::snprintf(name, sizeof(name), g_pour ? "/look_walker_pour_%02d.png" : "/look_walker_hose_%02d.png", i);
      cv::imwrite(save + name, bgr);
    }
  }
  return 0;
}
