#include "fluid_in_video/common/input_signature.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace fiv {

std::string calibrationDigest(const std::vector<double>& numbers) {
  std::uint64_t h = 1469598103934665603ull;
  for (double v : numbers) {
    const long long q = std::isfinite(v) ? std::llround(v * 1e6) : 0x7fffffffffffffffll;
    for (int b = 0; b < 8; ++b) {
      h ^= static_cast<std::uint64_t>(q >> (8 * b)) & 0xffu;
      h *= 1099511628211ull;
    }
  }
  char buf[20];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

InputSignature signatureOf(const std::vector<double>& calibration, const cv::Mat& image) {
  InputSignature s;
  if (!calibration.empty()) s.calibration = calibrationDigest(calibration);
  if (!image.empty()) {
    cv::Mat grey;
    if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
    else grey = image;
    cv::Mat small;
    cv::resize(grey, small, cv::Size(kThumbnailCols, kThumbnailRows), 0, 0, cv::INTER_AREA);
    small.convertTo(s.thumbnail, CV_32F);
  }
  return s;
}

std::string SignatureParams::validate() const {
  if (!(tie >= 0)) return "signature tie must be >= 0 grey levels";
  if (!(min_agreement > 0 && min_agreement <= 1)) return "signature min_agreement must be in (0, 1]";
  return std::string();
}

SignatureMatch compareSignatures(const InputSignature& saved, const InputSignature& now,
                                 const SignatureParams& params) {
  SignatureMatch m;
  m.agreement = 1.0;
  if (!saved.calibration.empty() && !now.calibration.empty() && saved.calibration != now.calibration) {
    m.why = "the cameras' calibration differs (" + now.calibration + " vs the saved " + saved.calibration + ")";
    return m;
  }
  if (!saved.thumbnail.empty() && !now.thumbnail.empty()) {
    if (saved.thumbnail.size() != now.thumbnail.size()) {
      m.why = "the saved thumbnail has another size";
      return m;
    }
    const cv::Mat1f& a = saved.thumbnail;
    const cv::Mat1f& b = now.thumbnail;
    int compared = 0, agree = 0;
    const auto pair = [&](float a0, float a1, float b0, float b1) {
      const float da = a1 - a0;
      if (std::fabs(da) < params.tie) return;
      ++compared;
      agree += (da > 0) == (b1 - b0 > 0);
    };
    for (int y = 0; y < a.rows; ++y)
      for (int x = 0; x < a.cols; ++x) {
        if (x + 1 < a.cols) pair(a(y, x), a(y, x + 1), b(y, x), b(y, x + 1));
        if (y + 1 < a.rows) pair(a(y, x), a(y + 1, x), b(y, x), b(y + 1, x));
      }
    m.agreement = compared > 0 ? double(agree) / double(compared) : 1.0;
    if (m.agreement < params.min_agreement) {
      char buf[200];
      std::snprintf(buf, sizeof(buf), "only %.0f %% of the view looks like the saved background (need %.0f %%)",
                    100.0 * m.agreement, 100.0 * params.min_agreement);
      m.why = buf;
      return m;
    }
  }
  m.same = true;
  return m;
}

std::vector<double> thumbnailToList(const cv::Mat1f& thumbnail) {
  std::vector<double> v;
  for (int y = 0; y < thumbnail.rows; ++y)
    for (int x = 0; x < thumbnail.cols; ++x) v.push_back(thumbnail(y, x));
  return v;
}

bool thumbnailFromList(const std::vector<double>& list, cv::Mat1f* thumbnail) {
  if (list.size() != static_cast<std::size_t>(kThumbnailCols * kThumbnailRows)) return false;
  cv::Mat1f t(kThumbnailRows, kThumbnailCols);
  for (int i = 0; i < t.rows * t.cols; ++i) t(i / t.cols, i % t.cols) = static_cast<float>(list[i]);
  *thumbnail = t;
  return true;
}

}  // namespace fiv
