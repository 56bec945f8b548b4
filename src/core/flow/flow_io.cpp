// Middlebury .flo I/O (OpenCV's readOpticalFlow / writeOpticalFlow), colour coding (Baker et al. 2011, colour wheel of flowIO / colorcode.cpp)
// and flow error measures.
#include "fluid_in_video/flow/flow_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <new>
#include <vector>

#include <opencv2/video/tracking.hpp>

namespace fiv {
namespace flow {

namespace {
constexpr float kUnknown = 1e9f;

void setError(std::string* error, const std::string& what) {
  if (error) *error = what;
}

bool known(float u, float v) {
  return std::isfinite(u) && std::isfinite(v) && std::fabs(u) < kUnknown && std::fabs(v) < kUnknown;
}

// The 55-entry Middlebury colour wheel (RGB).
std::vector<cv::Vec3f> colorWheel() {
  const int RY = 15, YG = 6, GC = 4, CB = 11, BM = 13, MR = 6;
  std::vector<cv::Vec3f> w;
  for (int i = 0; i < RY; ++i) w.emplace_back(255, 255.f * i / RY, 0);
  for (int i = 0; i < YG; ++i) w.emplace_back(255 - 255.f * i / YG, 255, 0);
  for (int i = 0; i < GC; ++i) w.emplace_back(0, 255, 255.f * i / GC);
  for (int i = 0; i < CB; ++i) w.emplace_back(0, 255 - 255.f * i / CB, 255);
  for (int i = 0; i < BM; ++i) w.emplace_back(255.f * i / BM, 0, 255);
  for (int i = 0; i < MR; ++i) w.emplace_back(255, 0, 255 - 255.f * i / MR);
  return w;
}
}  // namespace

cv::Mat readFlo(const std::string& path, std::string* error) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    setError(error, "cannot open " + path);
    return cv::Mat();
  }
  cv::Mat flow;
  try {
    flow = cv::readOpticalFlow(path);  // empty for a wrong tag or a truncated file
  } catch (const cv::Exception&) {     // a corrupt header's size
    flow.release();
  } catch (const std::bad_alloc&) {
    flow.release();
  }
  if (flow.empty()) setError(error, path + ": not a .flo file (bad tag or size) or truncated");
  return flow;
}

bool writeFlo(const std::string& path, const cv::Mat& flow, std::string* error) {
  if (flow.empty() || flow.type() != CV_32FC2) {
    setError(error, "writeFlo: flow must be a non-empty CV_32FC2");
    return false;
  }
  // NaN is written as the Middlebury "unknown" value.
  cv::Mat out = flow.clone();
  cv::Mat scalar = out.reshape(1);
  cv::patchNaNs(scalar, 1e10);
  if (!cv::writeOpticalFlow(path, out)) {
    setError(error, "cannot write " + path);
    return false;
  }
  return true;
}

cv::Mat flowKnownMask(const cv::Mat& flow) {
  cv::Mat m(flow.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < flow.cols; ++x)
      if (known(f[x][0], f[x][1])) m.at<std::uint8_t>(y, x) = 255;
  }
  return m;
}

cv::Mat flowToColor(const cv::Mat& flow, float max_magnitude) {
  static const std::vector<cv::Vec3f> wheel = colorWheel();
  const int ncols = static_cast<int>(wheel.size());
  if (max_magnitude <= 0) {
    max_magnitude = 0;
    for (int y = 0; y < flow.rows; ++y)
      for (int x = 0; x < flow.cols; ++x) {
        const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
        if (known(f[0], f[1])) max_magnitude = std::max(max_magnitude, std::hypot(f[0], f[1]));
      }
    if (max_magnitude <= 0) max_magnitude = 1;
  }
  cv::Mat out(flow.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      if (!known(f[0], f[1])) continue;
      const float u = f[0] / max_magnitude, v = f[1] / max_magnitude;
      const float rad = std::sqrt(u * u + v * v);
      const float a = std::atan2(-v, -u) / static_cast<float>(M_PI);
      const float fk = (a + 1) / 2 * (ncols - 1);
      const int k0 = static_cast<int>(fk);
      const int k1 = (k0 + 1) % ncols;
      const float t = fk - k0;
      cv::Vec3b& px = out.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        float col = ((1 - t) * wheel[k0][c] + t * wheel[k1][c]) / 255.f;
        col = rad <= 1 ? 1 - rad * (1 - col) : col * 0.75f;  // out of range: darker
        px[2 - c] = static_cast<std::uint8_t>(std::lround(255 * col));  // RGB wheel -> BGR image
      }
    }
  return out;
}

FlowError evaluateFlow(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask) {
  FlowError r;
  if (estimate.empty() || estimate.size() != truth.size() || estimate.type() != CV_32FC2 || truth.type() != CV_32FC2)
    return r;
  std::vector<float> epes;
  double sum_epe = 0, sum_ae = 0;
  long out3 = 0;
  for (int y = 0; y < truth.rows; ++y) {
    const cv::Vec2f* t = truth.ptr<cv::Vec2f>(y);
    const cv::Vec2f* e = estimate.ptr<cv::Vec2f>(y);
    const std::uint8_t* m = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (m && !m[x]) continue;
      if (!known(t[x][0], t[x][1]) || !std::isfinite(e[x][0]) || !std::isfinite(e[x][1])) continue;
      const double du = e[x][0] - t[x][0], dv = e[x][1] - t[x][1];
      const double epe = std::sqrt(du * du + dv * dv);
      const double dot = 1.0 + e[x][0] * t[x][0] + e[x][1] * t[x][1];
      const double ne = std::sqrt(1.0 + e[x][0] * e[x][0] + e[x][1] * e[x][1]);
      const double nt = std::sqrt(1.0 + t[x][0] * t[x][0] + t[x][1] * t[x][1]);
      sum_ae += std::acos(std::max(-1.0, std::min(1.0, dot / (ne * nt))));
      sum_epe += epe;
      epes.push_back(static_cast<float>(epe));
      if (epe > 3.0) ++out3;
    }
  }
  r.pixels = static_cast<long>(epes.size());
  if (r.pixels == 0) return r;
  r.epe = sum_epe / r.pixels;
  r.angular_deg = sum_ae / r.pixels * 180.0 / M_PI;
  r.outliers_3px = static_cast<double>(out3) / r.pixels;
  std::nth_element(epes.begin(), epes.begin() + epes.size() / 2, epes.end());
  r.epe_median = epes[epes.size() / 2];
  return r;
}

}  // namespace flow
}  // namespace fiv
