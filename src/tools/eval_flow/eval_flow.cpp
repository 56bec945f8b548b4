// Middlebury optical-flow scorer: runs every (or the chosen) back end on each sequence folder
// (frame10.png, frame11.png, flow10.flo) and prints mean endpoint error, angular error and time
// per pair as one table (Markdown). Optionally writes the estimated .flo and colour-coded PNGs.
//
//   fiv_eval_flow [--data DIR] [--methods a,b,...] [--out DIR] [--repeat N]
//   fiv_eval_flow --score estimate.flo truth.flo       (scores one file pair)
//   fiv_eval_flow --color in.flo out.png               (colour-codes one file)
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/optical_flow.h"
#include "tools/common/cli.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

static std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

int main(int argc, char** argv) {
  namespace po = fiv::cli::po;
  std::string data = std::string(FIV_SHARED_DATA_DIR) + "/middlebury_flow";
  std::vector<std::string> methods = fiv::flow::flowMethods();
  std::string out_dir, methods_arg;
  int repeat = 1;
  std::vector<std::string> score, color;
  std::string all_methods;
  for (const auto& m : fiv::flow::flowMethods()) all_methods += (all_methods.empty() ? "" : " ") + m;
  fiv::cli::Parser cli("fiv_eval_flow",
                       "usage: fiv_eval_flow [--data DIR] [--methods m1,m2] [--out DIR] [--repeat N]\n"
                       "       fiv_eval_flow --score estimate.flo truth.flo\n"
                       "       fiv_eval_flow --color in.flo out.png\n"
                       "methods: " + all_methods + "\n");
  cli.add()("data", po::value(&data)->default_value(data), "folder of Middlebury sequences (frame10/11.png, flow10.flo)")(
      "methods", po::value(&methods_arg), "comma separated back ends (default: all)")(
      "out", po::value(&out_dir), "write the estimated .flo and colour-coded PNGs here")(
      "repeat", po::value(&repeat)->default_value(repeat), "time each pair this many times (the best counts)")(
      "score", po::value(&score)->multitoken(), "ESTIMATE.flo TRUTH.flo: score one pair and exit")(
      "color", po::value(&color)->multitoken(), "IN.flo OUT.png: colour-code one file and exit");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (!methods_arg.empty()) methods = split(methods_arg);
  repeat = std::max(1, repeat);
  if (!score.empty()) {
    if (score.size() != 2) return cli.usageError("--score needs ESTIMATE.flo TRUTH.flo");
    std::string err;
    const cv::Mat e = fiv::flow::readFlo(score[0], &err), t = fiv::flow::readFlo(score[1], &err);
    if (e.empty() || t.empty()) { std::cerr << err << '\n'; return 1; }
    const fiv::flow::FlowError fe = fiv::flow::evaluateFlow(e, t);
    std::printf("EPE %.4f px  median %.4f px  AE %.3f deg  >3px %.2f %%  (%ld pixels)\n", fe.epe,
                fe.epe_median, fe.angular_deg, 100 * fe.outliers_3px, fe.pixels);
    return fe.pixels > 0 ? 0 : 1;
  }
  if (!color.empty()) {
    if (color.size() != 2) return cli.usageError("--color needs IN.flo OUT.png");
    std::string err;
    const cv::Mat f = fiv::flow::readFlo(color[0], &err);
    if (f.empty()) { std::cerr << err << '\n'; return 1; }
    return cv::imwrite(color[1], fiv::flow::flowToColor(f)) ? 0 : 1;
  }
  std::vector<fs::path> seqs;
  if (!fs::is_directory(data)) { std::cerr << "no data folder " << data << '\n'; return 1; }
  for (const auto& e : fs::directory_iterator(data))
    if (fs::exists(e.path() / "flow10.flo")) seqs.push_back(e.path());
  std::sort(seqs.begin(), seqs.end());
  if (seqs.empty()) { std::cerr << "no sequences in " << data << '\n'; return 1; }
  if (!out_dir.empty()) fs::create_directories(out_dir);

  std::printf("| method | mean EPE (px) | mean AE (deg) | mean ms/pair |");
  for (const auto& s : seqs) std::printf(" %s EPE |", s.filename().c_str());
  std::printf("\n|---|---|---|---|");
  for (size_t i = 0; i < seqs.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const std::string& m : methods) {
    fiv::flow::FlowParams p;
    p.method = m;
    p.mask_mode = "none";
    p.forward_backward = false;
    if (!p.validate().empty()) { std::cerr << p.validate() << '\n'; return 2; }
    double sum_epe = 0, sum_ae = 0, sum_ms = 0;
    std::vector<double> epes;
    for (const auto& s : seqs) {
      const cv::Mat a = cv::imread((s / "frame10.png").string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat b = cv::imread((s / "frame11.png").string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat gt = fiv::flow::readFlo((s / "flow10.flo").string());
      if (a.empty() || b.empty() || gt.empty()) { std::cerr << "cannot read " << s << '\n'; return 1; }
      cv::Mat f;
      double best_ms = 1e30;
      for (int r = 0; r < repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f = fiv::flow::computeRawFlow(a, b, p);
        best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
      const fiv::flow::FlowError fe = fiv::flow::evaluateFlow(f, gt);
      epes.push_back(fe.epe);
      sum_epe += fe.epe; sum_ae += fe.angular_deg; sum_ms += best_ms;
      if (!out_dir.empty()) {
        const std::string stem = out_dir + "/" + s.filename().string() + "_" + m;
        fiv::flow::writeFlo(stem + ".flo", f);
        cv::imwrite(stem + ".png", fiv::flow::flowToColor(f, 0));
      }
    }
    const double n = static_cast<double>(seqs.size());
    std::printf("| %s | %.3f | %.2f | %.1f |", m.c_str(), sum_epe / n, sum_ae / n, sum_ms / n);
    for (double e : epes) std::printf(" %.3f |", e);
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}
