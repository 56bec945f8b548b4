// fiv_select_flow: chooses the optical-flow back end and its parameters leave-one-out, and
// reports the held-out figures (docs/flow.md).
//
//   fiv_select_flow [--data DIR] [--scenes walker,two_objects,...] [--max-flow 30] [--grid small|full]
//                   [--threads 1] [--table] [--only SUBSTRING[,SUBSTRING...]]
//
// Pairs: the Middlebury pairs in DIR (frame10, frame11, flow10.flo; full-frame flow of the grey
// images, as fiv_eval_flow) and synthetic pairs rendered by fiv::synthetic::SceneRenderer, two
// per scene, with the motion sped up so that the 99th percentile of the objects' flow is
// max-flow and max-flow / 2 pixels (the flow as the pipeline computes it: computeFlow with the
// ground-truth masks, mask_mode fill; EPE over the object pixels with a known flow).
// Candidates: the named back ends and a grid of "dis" settings (and four cheaper neighbours of the
// default), and each DIS one again with the temporal prior (" +prior": the synthetic pairs'
// kLargeMotionHistory earlier frames run first, as in the scene-flow stage; the Middlebury pairs have no earlier frame), and each DIS one with and
// without the prior again with the forward-backward fill (" +fill", fill_inconsistent_flow.h; the
// default's also with the fill at half resolution, " +fill half"). Time:
// process CPU time on the Middlebury pairs with OpenCV on `threads` threads, as a ratio to
// DIS-medium's in the same run; a " +fill" candidate, which needs the backward flow, against
// DIS-medium with its backward flow (the scene-flow stage computes both for any back end).
// Leave-one-out: for each pair, the candidate within 10x DIS-medium's time that minimises
// mean Middlebury EPE / 0.25 + mean synthetic EPE / 1.0 over the other pairs is run on the
// held-out pair. The default printed last minimises the same score over every pair.
#include "synthetic_flow_eval.h"
#include "tools/common/cli.h"
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/optical_flow.h"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using fiv::flow::FlowParams;

namespace {

struct Pair {
  std::string name;
  bool synthetic = false;
  cv::Mat prev, next, truth;       // Middlebury
  fiv::flow::LargeMotionPair pair;  // synthetic
};

struct Candidate {
  std::string name;
  FlowParams params;
  std::vector<double> epe;  // per pair
  double cpu_ms = 0;        // per Middlebury pair
  int base = -1;            // temporal-prior variant: the candidate it extends (its Middlebury runs are that one's)
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<Candidate> candidates(const std::string& grid) {
  std::vector<Candidate> out;
  for (const std::string& m : {"dis_ultrafast", "dis_fast", "dis_medium", "dis_fine", "dis_vr", "sparse_to_dense", "rlof",
                               "deepflow", "tvl1", "farneback"}) {
    Candidate c;
    c.name = m;
    c.params.method = m;
    c.params.temporal_prior = false;
    out.push_back(c);
  }
  const bool full = grid == "full";
  const std::vector<int> finest = {0, 1}, patch = full ? std::vector<int>{8, 12, 16} : std::vector<int>{8, 12};
  const std::vector<int> stride = {3, 4}, gd = full ? std::vector<int>{25, 50, 100} : std::vector<int>{25, 50};
  const std::vector<int> vr = {5, 10};
  for (int f : finest)
    for (int ps : patch)
      for (int st : stride)
        for (int g : gd)
          for (int v : vr) {
            Candidate c;
            c.params.method = "dis";
            c.params.dis_finest_scale = f;
            c.params.dis_patch_size = ps;
            c.params.dis_patch_stride = st;
            c.params.dis_gradient_iterations = g;
            c.params.dis_refinement_iterations = v;
            c.params.temporal_prior = false;
            char name[128];
            std::snprintf(name, sizeof(name), "dis f%d p%d s%d g%d v%d", f, ps, st, g, v);
            c.name = name;
            out.push_back(c);
          }
  // Cheaper neighbours of the default (f0 p12 s4 g25 v5), whose "+prior +fill" variant is over the
  // time bound: fewer refinement or descent iterations, a wider patch stride.
  for (const std::array<int, 3>& sgv : {std::array<int, 3>{4, 25, 3}, std::array<int, 3>{4, 25, 4},
                                       std::array<int, 3>{4, 16, 5}, std::array<int, 3>{5, 25, 5}}) {
    Candidate c;
    c.params.method = "dis";
    c.params.dis_finest_scale = 0;
    c.params.dis_patch_size = 12;
    c.params.dis_patch_stride = sgv[0];
    c.params.dis_gradient_iterations = sgv[1];
    c.params.dis_refinement_iterations = sgv[2];
    c.params.temporal_prior = false;
    char name[128];
    std::snprintf(name, sizeof(name), "dis f0 p12 s%d g%d v%d", sgv[0], sgv[1], sgv[2]);
    c.name = name;
    out.push_back(c);
  }
  // Each DIS candidate again with the temporal prior (the synthetic pairs run their history first;
  // the Middlebury pairs have none, so they are the base candidate's runs).
  const std::size_t n = out.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (!fiv::flow::isDisMethod(out[k].params.method)) continue;
    Candidate c = out[k];
    c.params.temporal_prior = true;
    c.name += " +prior";
    c.base = static_cast<int>(k);
    out.push_back(c);
  }
  // Each DIS candidate, with and without the prior, again with the forward-backward fill: its own
  // runs on every pair (the fill needs the backward flow).
  const std::size_t n2 = out.size();
  for (std::size_t k = 0; k < n2; ++k) {
    if (!fiv::flow::isDisMethod(out[k].params.method)) continue;
    Candidate c = out[k];
    c.params.fb_fill = true;
    c.name += " +fill";
    c.base = -1;
    out.push_back(c);
  }
  // The default's DIS with the prior and a cheaper fill: its interpolation at half resolution.
  for (std::size_t k = 0; k < out.size(); ++k)
    if (out[k].name == "dis f0 p12 s4 g25 v5 +prior +fill") {
      Candidate c = out[k];
      c.params.fb_fill_scale = 0.5;
      c.name += " half";
      out.push_back(c);
      break;
    }
  return out;
}

double run(const Pair& p, const FlowParams& params) {
  if (p.synthetic) return fiv::flow::largeMotionEpe(p.pair, params);
  FlowParams q = params;  // the full frame; the backward flow only where the fill needs it
  q.mask_mode = "none";
  q.forward_backward = params.fb_fill;
  return fiv::flow::evaluateFlow(fiv::flow::computeFlow(p.prev, p.next, cv::Mat(), cv::Mat(), q).flow, p.truth).epe;
}

// Score of a candidate over the pairs not equal to `skip` (-1: all).
double score(const Candidate& c, const std::vector<Pair>& pairs, int skip, double* mb, double* syn) {
  double s_mb = 0, s_syn = 0;
  int n_mb = 0, n_syn = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (static_cast<int>(i) == skip) continue;
    if (pairs[i].synthetic) { s_syn += c.epe[i]; ++n_syn; }
    else { s_mb += c.epe[i]; ++n_mb; }
  }
  *mb = n_mb ? s_mb / n_mb : 0;
  *syn = n_syn ? s_syn / n_syn : 0;
  return *mb / 0.25 + *syn / 1.0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(FIV_SHARED_DATA_DIR) + "/middlebury_flow", grid = "small";
  std::vector<std::string> scenes = {"walker", "two_objects", "lamp_walker", "hall_objects", "creature_box"};
  double max_flow = 30;
  int threads = 1;
  bool table = false;
  std::string only, scene_list;  // only: keep the candidates whose name contains one of these comma-separated substrings (and DIS-medium, the time reference)
  namespace po = fiv::cli::po;
  fiv::cli::Parser cli("fiv_select_flow", "usage: fiv_select_flow [--data DIR] [--scenes a,b] [--max-flow 30] "
                                          "[--grid small|full] [--threads 1] [--table] [--only S1,S2]");
  cli.add()("data", po::value(&data), "folder of the Middlebury flow pairs")
           ("scenes", po::value(&scene_list), "synthetic scenes, comma-separated")
           ("max-flow", po::value(&max_flow)->default_value(30.0), "99th percentile of the larger synthetic pairs' flow (px)")
           ("grid", po::value(&grid)->default_value("small"), "grid of dis settings: small or full")
           ("threads", po::value(&threads)->default_value(1), "OpenCV threads")
           ("table", po::bool_switch(&table), "print every candidate's EPE per pair")
           ("only", po::value(&only), "keep the candidates whose name contains one of these, comma-separated (and dis_medium)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (grid != "small" && grid != "full") return cli.usageError("--grid must be small or full");
  if (cli.given("scenes")) scenes = split(scene_list);
  cv::setNumThreads(threads);
  std::vector<Pair> pairs;
  if (!fs::is_directory(data)) { std::cerr << "no data folder " << data << '\n'; return 1; }
  std::vector<fs::path> seqs;
  for (const auto& e : fs::directory_iterator(data))
    if (fs::exists(e.path() / "flow10.flo")) seqs.push_back(e.path());
  std::sort(seqs.begin(), seqs.end());
  for (const fs::path& s : seqs) {
    Pair p;
    p.name = s.filename().string();
    p.prev = cv::imread((s / "frame10.png").string(), cv::IMREAD_GRAYSCALE);
    p.next = cv::imread((s / "frame11.png").string(), cv::IMREAD_GRAYSCALE);
    std::string err;
    p.truth = fiv::flow::readFlo((s / "flow10.flo").string(), &err);
    if (p.prev.empty() || p.next.empty() || p.truth.empty()) { std::cerr << p.name << ": " << err << '\n'; return 1; }
    pairs.push_back(p);
  }
  if (pairs.empty()) { std::cerr << "no Middlebury pairs in " << data << '\n'; return 1; }
  for (const std::string& scene : scenes)
    for (double target : {max_flow, 0.5 * max_flow}) {
      Pair p;
      p.synthetic = true;
      p.pair = fiv::flow::largeMotionPair(scene, target);
      p.name = p.pair.name;
      std::fprintf(stderr, "%s: object flow p99 %.1f px, max %.1f px\n", p.name.c_str(), p.pair.p99, p.pair.max_flow);
      pairs.push_back(p);
    }

  std::vector<Candidate> cands = candidates(grid);
  if (!only.empty()) {
    const std::vector<std::string> onlys = split(only);
    std::vector<Candidate> kept;
    std::vector<int> index(cands.size(), -1);
    for (std::size_t k = 0; k < cands.size(); ++k) {
      Candidate c = cands[k];
      bool wanted = c.name == "dis_medium";
      for (const std::string& o : onlys) wanted = wanted || c.name.find(o) != std::string::npos;
      if (!wanted) continue;
      c.base = c.base >= 0 ? index[static_cast<std::size_t>(c.base)] : -1;  // a base not kept: run the pairs
      index[k] = static_cast<int>(kept.size());
      kept.push_back(c);
    }
    cands = kept;
  }
  double medium_ms = 0, medium_fb_ms = 0;
  {  // one untimed DIS-medium pass first: the time reference is the run's first candidate, else timed cold
    FlowParams m;
    m.method = "dis_medium";
    m.temporal_prior = false;
    for (const Pair& p : pairs)
      if (!p.synthetic) run(p, m);
  }
  for (Candidate& c : cands) {
    c.epe.resize(pairs.size());
    double cpu = 0;
    int n_mb = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      if (c.base >= 0 && !pairs[i].synthetic) {  // no history: the base candidate's run
        const Candidate& b = cands[static_cast<std::size_t>(c.base)];
        c.epe[i] = b.epe[i];
        ++n_mb;
        continue;
      }
      const std::clock_t t0 = std::clock();
      c.epe[i] = run(pairs[i], c.params);
      if (!pairs[i].synthetic) {
        cpu += 1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
        ++n_mb;
      }
    }
    c.cpu_ms = c.base >= 0 ? cands[static_cast<std::size_t>(c.base)].cpu_ms : cpu / std::max(1, n_mb);
    if (c.name == "dis_medium") medium_ms = c.cpu_ms;
    double mb = 0, syn = 0;
    score(c, pairs, -1, &mb, &syn);
    std::fprintf(stderr, "%-28s MB %.3f  synthetic %.3f  %.0f ms CPU/pair\n", c.name.c_str(), mb, syn, c.cpu_ms);
  }
  // A candidate that needs the backward flow is timed against DIS-medium with its backward flow:
  // the scene-flow stage computes both for its confidence whatever the back end.
  {
    FlowParams m;
    m.method = "dis_medium";
    m.mask_mode = "none";
    m.forward_backward = true;
    int n = 0;
    const std::clock_t t0 = std::clock();
    for (const Pair& p : pairs)
      if (!p.synthetic) {
        fiv::flow::computeFlow(p.prev, p.next, cv::Mat(), cv::Mat(), m);
        ++n;
      }
    medium_fb_ms = 1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC / std::max(1, n);
  }
  std::fprintf(stderr, "dis_medium with its backward flow: %.0f ms CPU/pair\n", medium_fb_ms);
  auto ratio = [&](const Candidate& c) { return c.cpu_ms / (c.params.fb_fill ? medium_fb_ms : medium_ms); };
  if (table) {
    std::printf("| candidate | time / DIS-medium (the same directions) | Middlebury mean EPE | synthetic mean EPE |");
    for (const Pair& p : pairs) std::printf(" %s |", p.name.c_str());
    std::printf("\n|---|---|---|---|");
    for (std::size_t i = 0; i < pairs.size(); ++i) std::printf("---|");
    std::printf("\n");
    for (const Candidate& c : cands) {
      double mb = 0, syn = 0;
      score(c, pairs, -1, &mb, &syn);
      std::printf("| %s | %.1f | %.3f | %.3f |", c.name.c_str(), ratio(c), mb, syn);
      for (double e : c.epe) std::printf(" %.3f |", e);
      std::printf("\n");
    }
  }

  // Leave-one-out.
  auto best = [&](int skip) {
    int b = -1;
    double bs = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < cands.size(); ++k) {
      if (ratio(cands[k]) > 10.0) continue;
      double mb = 0, syn = 0;
      const double s = score(cands[k], pairs, skip, &mb, &syn);
      if (s < bs) { bs = s; b = static_cast<int>(k); }
    }
    return b;
  };
  double held_mb = 0, held_syn = 0;
  int n_mb = 0, n_syn = 0;
  std::printf("\nleave-one-out (candidates within 10x DIS-medium's %.0f ms CPU per Middlebury pair, %.0f ms with its backward flow, "
              "%d thread(s)):\n", medium_ms, medium_fb_ms, threads);
  std::printf("| held-out pair | chosen on the others | held-out EPE (px) | DIS-medium EPE (px) |\n|---|---|---|---|\n");
  int medium_index = 0;
  for (std::size_t k = 0; k < cands.size(); ++k) if (cands[k].name == "dis_medium") medium_index = static_cast<int>(k);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const int b = best(static_cast<int>(i));
    const double e = cands[static_cast<std::size_t>(b)].epe[i];
    std::printf("| %s | %s | %.3f | %.3f |\n", pairs[i].name.c_str(), cands[static_cast<std::size_t>(b)].name.c_str(), e,
                cands[static_cast<std::size_t>(medium_index)].epe[i]);
    if (pairs[i].synthetic) { held_syn += e; ++n_syn; }
    else { held_mb += e; ++n_mb; }
  }
  std::printf("held-out mean EPE: Middlebury %.3f px (%d pairs), synthetic %.3f px (%d pairs)\n", held_mb / std::max(1, n_mb), n_mb,
              held_syn / std::max(1, n_syn), n_syn);
  const int d = best(-1);
  double mb = 0, syn = 0;
  score(cands[static_cast<std::size_t>(d)], pairs, -1, &mb, &syn);
  std::printf("default (all pairs): %s: Middlebury %.3f px, synthetic %.3f px, %.1fx DIS-medium's time\n",
              cands[static_cast<std::size_t>(d)].name.c_str(), mb, syn, ratio(cands[static_cast<std::size_t>(d)]));
  return 0;
}
