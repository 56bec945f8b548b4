#include "fluid_in_video/render/light_estimate.h"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

namespace fiv {
namespace render {

std::string LightEstimateParams::validate() const {
  if (directions < 8) return "directions must be >= 8";
  for (double d : lamp_distances)
    if (!(d > 0)) return "lamp_distances must be > 0";
  if (sample_step < 1 || normal_step < 1) return "sample_step and normal_step must be >= 1";
  if (!(max_depth_jump > 0)) return "max_depth_jump must be > 0";
  if (min_pixels < 3) return "min_pixels must be >= 3";
  return "";
}

namespace {

struct Sample {
  Eigen::Vector3d x, n;
  double grey;
};

// a + b s by least squares over the samples (s from shading(i)); false when b <= 0.
template <typename Shading>
bool fitShading(const std::vector<Sample>& samples, Shading shading, double* a, double* b, double* sse) {
  double s1 = 0, s2 = 0, i1 = 0, i2 = 0, si = 0;
  const double n = double(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double s = shading(samples[k]), g = samples[k].grey;
    s1 += s, s2 += s * s, i1 += g, i2 += g * g, si += s * g;
  }
  const double var = s2 - s1 * s1 / n;
  if (!(var > 1e-12)) return false;
  *b = (si - s1 * i1 / n) / var;
  if (!(*b > 0)) return false;
  *a = (i1 - *b * s1) / n;
  *sse = i2 - *a * i1 - *b * si;  // the normal equations' residual
  return true;
}

}  // namespace

LightEstimate estimateLight(const cv::Mat& image, const cv::Mat1f& depth, double fx, double fy, double cx, double cy,
                            const LightEstimateParams& params) {
  LightEstimate res;
  res.error = params.validate();
  if (res.error.empty() && (image.size() != depth.size() || (image.type() != CV_8UC3 && image.type() != CV_8UC1)))
    res.error = "image must be CV_8UC3 or CV_8UC1 of the depth's size";
  if (res.error.empty() && !(fx > 0 && fy > 0)) res.error = "fx and fy must be > 0";
  if (!res.error.empty()) return res;
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  else grey = image;
  const int s = params.normal_step;
  const auto point = [&](int u, int v) {
    const double z = depth(v, u);
    return Eigen::Vector3d(z * (u - cx) / fx, z * (v - cy) / fy, z);
  };
  const auto usable = [&](int u, int v) {
    const float z = depth(v, u);
    return std::isfinite(z) && z > 0;
  };
  // Planar within max_depth_jump along a line: 1/z is linear in the pixel on a plane.
  const auto flat = [&](double za, double z, double zb) {
    return std::abs(1 / za + 1 / zb - 2 / z) <= params.max_depth_jump / z;
  };
  std::vector<Sample> samples;
  for (int v = s; v + s < depth.rows; v += params.sample_step)
    for (int u = s; u + s < depth.cols; u += params.sample_step) {
      if (!usable(u, v) || !usable(u - s, v) || !usable(u + s, v) || !usable(u, v - s) || !usable(u, v + s)) continue;
      const double z = depth(v, u);
      if (!flat(depth(v, u - s), z, depth(v, u + s)) || !flat(depth(v - s, u), z, depth(v + s, u))) continue;
      const double g = grey.at<std::uint8_t>(v, u);
      if (g >= 250) continue;  // saturated: no shading left to read
      const Eigen::Vector3d x = point(u, v);
      Eigen::Vector3d n = (point(u + s, v) - point(u - s, v)).cross(point(u, v + s) - point(u, v - s));
      if (!(n.norm() > 0)) continue;
      n.normalize();
      if (n.dot(x) > 0) n = -n;  // towards the camera
      samples.push_back({x, n, g});
    }
  res.pixels = int(samples.size());
  if (res.pixels < params.min_pixels) {
    res.error = "too few pixels with a normal (" + std::to_string(res.pixels) + ")";
    return res;
  }
  for (const Sample& q : samples) res.centroid += q.x;
  res.centroid /= double(samples.size());

  double best = std::numeric_limits<double>::infinity();
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < params.directions; ++k) {
    const double y = 1.0 - 2.0 * (k + 0.5) / params.directions, r = std::sqrt(1.0 - y * y), phi = golden * k;
    const Eigen::Vector3d d(r * std::cos(phi), y, r * std::sin(phi));
    double a, b, sse;
    if (fitShading(samples, [&](const Sample& q) { return std::max(0.0, q.n.dot(d)); }, &a, &b, &sse) && sse < best) {
      best = sse;
      res.ok = true, res.point = false, res.direction = d, res.ambient = a, res.gain = b;
    }
    for (double dist : params.lamp_distances) {
      const Eigen::Vector3d p = res.centroid + dist * d;
      const auto lamp = [&](const Sample& q) {
        const Eigen::Vector3d l = p - q.x;
        const double r2 = l.squaredNorm();
        return std::max(0.0, q.n.dot(l)) / (r2 * std::sqrt(r2));
      };
      if (fitShading(samples, lamp, &a, &b, &sse) && sse < best) {
        best = sse;
        res.ok = true, res.point = true, res.direction = d, res.position = p, res.ambient = a, res.gain = b;
      }
    }
  }
  if (!res.ok) {
    res.error = "no light fits the shading with a positive gain";
    return res;
  }
  // Refinement: pattern search from the best candidate (the lamp's position, or the direction in
  // its tangent plane), halving the step down to 1 cm / 0.3 deg.
  const auto trial = [&](const Eigen::Vector3d& c) {
    double a, b, sse;
    bool ok;
    if (res.point) {
      ok = fitShading(samples, [&](const Sample& q) {
        const Eigen::Vector3d l = c - q.x;
        const double r2 = l.squaredNorm();
        return std::max(0.0, q.n.dot(l)) / (r2 * std::sqrt(r2));
      }, &a, &b, &sse);
    } else {
      const Eigen::Vector3d d = c.normalized();
      ok = fitShading(samples, [&](const Sample& q) { return std::max(0.0, q.n.dot(d)); }, &a, &b, &sse);
    }
    if (ok && sse < best) {
      best = sse;
      res.ambient = a, res.gain = b;
      if (res.point) res.position = c, res.direction = (c - res.centroid).normalized();
      else res.direction = c.normalized();
      return true;
    }
    return false;
  };
  for (double step = res.point ? 0.25 : 0.08; step >= (res.point ? 0.01 : 0.005); step *= 0.5) {
    bool moved = true;
    for (int it = 0; moved && it < 20; ++it) {
      moved = false;
      const Eigen::Vector3d c = res.point ? res.position : res.direction;
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
          Eigen::Vector3d t = c;
          t[axis] += sign * step;
          moved = trial(t) || moved;
        }
    }
  }
  res.rms = std::sqrt(std::max(0.0, best) / double(samples.size()));
  return res;
}

}  // namespace render
}  // namespace fiv
