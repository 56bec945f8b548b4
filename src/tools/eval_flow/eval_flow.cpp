// Middlebury optical-flow scorer: runs every (or the chosen) back end on each sequence folder
// (frame10.png, frame11.png, flow10.flo) and prints mean endpoint error, angular error and time
// per pair as one table (Markdown). Optionally writes the estimated .flo and colour-coded PNGs.
//
//   fiv_eval_flow [--data DIR] [--methods a,b,...] [--out DIR] [--repeat N]
//   fiv_eval_flow --score estimate.flo truth.flo       (scores one file pair)
//   fiv_eval_flow --color in.flo out.png               (colour-codes one file)
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/optical_flow.h"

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

static int usage() {
  std::cerr << "usage: fiv_eval_flow [--data DIR] [--methods m1,m2] [--out DIR] [--repeat N]\n"
               "       fiv_eval_flow --score estimate.flo truth.flo\n"
               "       fiv_eval_flow --color in.flo out.png\n"
               "methods: ";
  for (const auto& m : fiv::flow::flowMethods()) std::cerr << m << ' ';
  std::cerr << '\n';
  return 2;
}

int main(int argc, char** argv) {
  std::string data = std::string(FIV_SHARED_DATA_DIR) + "/middlebury_flow";
  std::vector<std::string> methods = fiv::flow::flowMethods();
  std::string out_dir;
  int repeat = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--data") data = next();
    else if (a == "--methods") methods = split(next());
    else if (a == "--out") out_dir = next();
    else if (a == "--repeat") repeat = std::max(1, std::atoi(next().c_str()));
    else if (a == "--score" && i + 2 < argc) {
      std::string err;
      const cv::Mat e = fiv::flow::readFlo(argv[i + 1], &err), t = fiv::flow::readFlo(argv[i + 2], &err);
      if (e.empty() || t.empty()) { std::cerr << err << '\n'; return 1; }
      const fiv::flow::FlowError fe = fiv::flow::evaluateFlow(e, t);
      std::printf("EPE %.4f px  median %.4f px  AE %.3f deg  >3px %.2f %%  (%ld pixels)\n", fe.epe,
                  fe.epe_median, fe.angular_deg, 100 * fe.outliers_3px, fe.pixels);
      return fe.pixels > 0 ? 0 : 1;
    } else if (a == "--color" && i + 2 < argc) {
      std::string err;
      const cv::Mat f = fiv::flow::readFlo(argv[i + 1], &err);
      if (f.empty()) { std::cerr << err << '\n'; return 1; }
      return cv::imwrite(argv[i + 2], fiv::flow::flowToColor(f)) ? 0 : 1;
    } else return usage();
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
