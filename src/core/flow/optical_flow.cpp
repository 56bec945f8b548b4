// Optical flow back ends (OpenCV video / opencv_contrib optflow), foreground restriction and
// forward-backward confidence.
#include "fluid_in_video/flow/optical_flow.h"

#include "fluid_in_video/flow/extrapolate_flow.h"
#include "fluid_in_video/flow/fill_inconsistent_flow.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/optflow.hpp>
#include <opencv2/optflow/rlofflow.hpp>
#include <opencv2/video/tracking.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fiv {
namespace flow {

std::vector<std::string> flowMethods() {
  return {"dis_ultrafast", "dis_fast", "dis_medium", "dis_fine", "dis_vr", "dis", "sparse_to_dense", "rlof",
          "deepflow", "tvl1", "farneback"};
}

bool isDisMethod(const std::string& m) { return m.rfind("dis", 0) == 0; }

std::string FlowParams::validate() const {
  bool known = false;
  for (const std::string& m : flowMethods()) known = known || m == method;
  if (!known) return "unknown flow method '" + method + "'";
  if (mask_mode != "none" && mask_mode != "fill" && mask_mode != "weight")
    return "mask_mode must be none, fill or weight (got '" + mask_mode + "')";
  if (mask_dilate < 0 || mask_dilate > 50) return "mask_dilate must be in [0, 50] pixels";
  if (weight_radius < 1 || weight_radius > 100) return "weight_radius must be in [1, 100] pixels";
  if (!(fb_sigma > 0)) return "fb_sigma must be > 0 pixels";
  if (!(fb_max_error > 0)) return "fb_max_error must be > 0 pixels";
  if (vr_iterations < 0 || vr_iterations > 100) return "vr_iterations must be in [0, 100]";
  if (!(fb_fill_min_fraction >= 0 && fb_fill_min_fraction <= 1)) return "fb_fill_min_fraction must be in [0, 1]";
  if (!(fb_fill_scale > 0 && fb_fill_scale <= 1)) return "fb_fill_scale must be in (0, 1]";
  if (dis_finest_scale < 0 || dis_finest_scale > 4) return "dis_finest_scale must be in [0, 4]";
  if (dis_patch_size < 4 || dis_patch_size > 32) return "dis_patch_size must be in [4, 32] px";
  if (dis_patch_stride < 1 || dis_patch_stride > dis_patch_size) return "dis_patch_stride must be in [1, dis_patch_size] px";
  if (dis_gradient_iterations < 1 || dis_gradient_iterations > 500) return "dis_gradient_iterations must be in [1, 500]";
  if (dis_refinement_iterations < 0 || dis_refinement_iterations > 100) return "dis_refinement_iterations must be in [0, 100]";
  return "";
}

namespace {

cv::Mat toGray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  if (image.type() == CV_8UC3) {
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);  // channel order only changes the weights slightly
    return gray;
  }
  throw std::invalid_argument("computeFlow: images must be CV_8UC1 or CV_8UC3");
}

cv::Ptr<cv::DISOpticalFlow> makeDis(int preset) {
  return cv::DISOpticalFlow::create(preset);
}

// Background of `image` replaced by the mean colour of its foreground.
cv::Mat fillBackground(const cv::Mat& gray, const cv::Mat& fg) {
  cv::Mat out = gray.clone();
  if (cv::countNonZero(fg) == 0) {
    out.setTo(cv::Scalar(0));
    return out;
  }
  const cv::Scalar mean = cv::mean(gray, fg);
  cv::Mat bg;
  cv::bitwise_not(fg, bg);
  out.setTo(mean, bg);
  return out;
}

// DIS with the "dis" settings of p from `flow` (same size, the initial flow) on prev -> next.
void runDis(const cv::Mat& prev_gray, const cv::Mat& next_gray, const FlowParams& p, cv::Mat* flow) {
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  dis->setFinestScale(p.dis_finest_scale);
  dis->setPatchSize(p.dis_patch_size);
  dis->setPatchStride(p.dis_patch_stride);
  dis->setGradientDescentIterations(p.dis_gradient_iterations);
  dis->setVariationalRefinementIterations(p.dis_refinement_iterations);
  dis->calc(prev_gray, next_gray, *flow);
}

}  // namespace

cv::Mat computeRawFlow(const cv::Mat& prev_gray, const cv::Mat& next_gray, const FlowParams& p,
                       const cv::Mat& initial) {
  if (!initial.empty() && (initial.type() != CV_32FC2 || initial.size() != prev_gray.size()))
    throw std::invalid_argument("computeRawFlow: the initial flow must be CV_32FC2 of the image size");
  if (!initial.empty() && !isDisMethod(p.method))
    throw std::invalid_argument("computeRawFlow: only the DIS back ends take an initial flow");
  // DIS takes a flow of the image size as its initial flow (zero: none).
  cv::Mat flow = initial.empty() ? cv::Mat(prev_gray.size(), CV_32FC2, cv::Scalar(0, 0)) : initial.clone();
  if (p.method == "dis_ultrafast" || p.method == "dis_fast" || p.method == "dis_medium") {
    const int preset = p.method == "dis_ultrafast" ? cv::DISOpticalFlow::PRESET_ULTRAFAST
                       : p.method == "dis_fast"    ? cv::DISOpticalFlow::PRESET_FAST
                                                   : cv::DISOpticalFlow::PRESET_MEDIUM;
    makeDis(preset)->calc(prev_gray, next_gray, flow);
  } else if (p.method == "dis_fine" || p.method == "dis_vr") {
    // DIS-medium down to the full resolution (finest scale 0 instead of 1; its built-in
    // variational refinement then runs at full resolution too); dis_vr adds a separate
    // cv::VariationalRefinement pass with vr_iterations fixed-point iterations.
    cv::Ptr<cv::DISOpticalFlow> dis = makeDis(cv::DISOpticalFlow::PRESET_MEDIUM);
    dis->setFinestScale(0);
    dis->calc(prev_gray, next_gray, flow);
    if (p.method == "dis_vr" && p.vr_iterations > 0) {
      cv::Ptr<cv::VariationalRefinement> vr = cv::VariationalRefinement::create();
      vr->setFixedPointIterations(p.vr_iterations);
      vr->setSorIterations(5);
      vr->calc(prev_gray, next_gray, flow);
    }
  } else if (p.method == "dis") {
    runDis(prev_gray, next_gray, p, &flow);
  } else if (p.method == "sparse_to_dense") {
    cv::optflow::calcOpticalFlowSparseToDense(prev_gray, next_gray, flow);
  } else if (p.method == "rlof") {
    cv::Mat a, b;  // RLOF wants colour images
    cv::cvtColor(prev_gray, a, cv::COLOR_GRAY2BGR);
    cv::cvtColor(next_gray, b, cv::COLOR_GRAY2BGR);
    cv::optflow::calcOpticalFlowDenseRLOF(a, b, flow);
  } else if (p.method == "deepflow") {
    cv::optflow::createOptFlow_DeepFlow()->calc(prev_gray, next_gray, flow);
  } else if (p.method == "tvl1") {
    cv::optflow::DualTVL1OpticalFlow::create()->calc(prev_gray, next_gray, flow);
  } else if (p.method == "farneback") {
    cv::FarnebackOpticalFlow::create(5, 0.5, false, 13, 10, 5, 1.1)->calc(prev_gray, next_gray, flow);
  } else {
    throw std::invalid_argument("computeRawFlow: unknown method " + p.method);
  }
  return flow;
}

bool sampleBilinear(const cv::Mat& image, double x, double y, float* out) {
  if (!(x >= 0 && y >= 0 && x <= image.cols - 1 && y <= image.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
  const double ax = x - x0, ay = y - y0;
  const int ch = image.channels();
  for (int c = 0; c < ch; ++c) {
    const float v00 = image.ptr<float>(y0)[x0 * ch + c], v01 = image.ptr<float>(y0)[x1 * ch + c];
    const float v10 = image.ptr<float>(y1)[x0 * ch + c], v11 = image.ptr<float>(y1)[x1 * ch + c];
    if (!std::isfinite(v00) || !std::isfinite(v01) || !std::isfinite(v10) || !std::isfinite(v11)) return false;
    out[c] = static_cast<float>((1 - ay) * ((1 - ax) * v00 + ax * v01) + ay * ((1 - ax) * v10 + ax * v11));
  }
  return true;
}

cv::Mat forwardBackwardError(const cv::Mat& forward, const cv::Mat& backward) {
  cv::Mat err(forward.size(), CV_32FC1);
  for (int y = 0; y < forward.rows; ++y) {
    const cv::Vec2f* f = forward.ptr<cv::Vec2f>(y);
    float* e = err.ptr<float>(y);
    for (int x = 0; x < forward.cols; ++x) {
      float b[2];
      if (!std::isfinite(f[x][0]) || !std::isfinite(f[x][1]) ||
          !sampleBilinear(backward, x + f[x][0], y + f[x][1], b)) {
        e[x] = std::numeric_limits<float>::infinity();
        continue;
      }
      e[x] = std::hypot(f[x][0] + b[0], f[x][1] + b[1]);
    }
  }
  return err;
}

cv::Mat confidenceFromError(const cv::Mat& fb_error, double sigma, double max_error) {
  cv::Mat conf(fb_error.size(), CV_32FC1);
  const double k = 1.0 / (2.0 * sigma * sigma);
  for (int y = 0; y < fb_error.rows; ++y) {
    const float* e = fb_error.ptr<float>(y);
    float* c = conf.ptr<float>(y);
    for (int x = 0; x < fb_error.cols; ++x)
      c[x] = (std::isfinite(e[x]) && e[x] <= max_error) ? static_cast<float>(std::exp(-e[x] * e[x] * k)) : 0.f;
  }
  return conf;
}

FlowResult computeFlow(const cv::Mat& prev, const cv::Mat& next, const cv::Mat& mask_prev,
                       const cv::Mat& mask_next, const FlowParams& params, const cv::Mat& initial) {
  const std::string problem = params.validate();
  if (!problem.empty()) throw std::invalid_argument("computeFlow: " + problem);
  if (prev.empty() || prev.size() != next.size() || prev.type() != next.type())
    throw std::invalid_argument("computeFlow: prev and next must be non-empty, same size and type");
  for (const cv::Mat* m : {&mask_prev, &mask_next})
    if (!m->empty() && (m->type() != CV_8UC1 || m->size() != prev.size()))
      throw std::invalid_argument("computeFlow: masks must be CV_8UC1 of the image size (or empty)");
  const auto t0 = std::chrono::steady_clock::now();

  cv::Mat g0 = toGray(prev), g1 = toGray(next);
  const bool use_masks = params.mask_mode != "none";
  cv::Mat fg0 = mask_prev.empty() ? cv::Mat(prev.size(), CV_8UC1, cv::Scalar(255)) : (mask_prev != 0);
  cv::Mat fg1 = mask_next.empty() ? cv::Mat(prev.size(), CV_8UC1, cv::Scalar(255)) : (mask_next != 0);
  cv::Mat fg0_raw = fg0.clone();
  if (use_masks && params.mask_dilate > 0) {
    const cv::Mat k = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * params.mask_dilate + 1, 2 * params.mask_dilate + 1));
    cv::dilate(fg0, fg0, k);
    cv::dilate(fg1, fg1, k);
  }

  FlowResult r;
  const bool empty_fill = params.mask_mode == "fill" && cv::countNonZero(fg0) == 0 && cv::countNonZero(fg1) == 0;
  if (empty_fill) {
    r.flow = cv::Mat(prev.size(), CV_32FC2, cv::Scalar(0, 0));
    if (params.forward_backward) r.backward = r.flow.clone();
    r.confidence = cv::Mat(prev.size(), CV_32FC1, cv::Scalar(0));
  } else {
    if (params.mask_mode == "fill") {
      g0 = fillBackground(g0, fg0);
      g1 = fillBackground(g1, fg1);
    }
    r.flow = computeRawFlow(g0, g1, params, initial);
    if (params.forward_backward) {
      // The reverse of the initial flow: each pixel x splatted to x + f(x) with -f(x).
      const cv::Mat initial_backward = initial.empty() ? cv::Mat() : extrapolateFlow(-initial, -1);
      r.backward = computeRawFlow(g1, g0, params, initial_backward);
      const cv::Mat fb_error = forwardBackwardError(r.flow, r.backward);
      r.confidence = confidenceFromError(fb_error, params.fb_sigma, params.fb_max_error);
      if (params.fb_fill)
        r.flow = fillInconsistentFlow(r.flow, fb_error, g0, use_masks ? fg0 : cv::Mat(), params.fb_max_error,
                                      params.fb_fill_min_fraction, params.fb_fill_scale);
    } else {
      r.confidence = cv::Mat(prev.size(), CV_32FC1, cv::Scalar(1));
    }
    if (params.mask_mode == "fill") {
      r.confidence.setTo(cv::Scalar(0), fg0 == 0);
    } else if (params.mask_mode == "weight") {
      cv::Mat dist;
      cv::distanceTransform(fg0_raw, dist, cv::DIST_L2, 3);
      cv::Mat ramp = cv::min(dist / static_cast<double>(params.weight_radius), 1.0);
      cv::multiply(r.confidence, ramp, r.confidence, 1.0, CV_32F);
    }
  }
  r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace flow
}  // namespace fiv
