#include "fluid_in_video/stereo/triangulate.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <sstream>

namespace fiv {
namespace stereo {

std::string TriangulationParams::validate() const {
  std::ostringstream s;
  if (!(max_disparity_jump > 0)) s << "max_disparity_jump must be > 0";
  else if (!(min_depth > 0)) s << "min_depth must be > 0";
  else if (!(max_depth > min_depth)) s << "max_depth must be > min_depth";
  else if (boundary_erosion < 0 || boundary_erosion > 100) s << "boundary_erosion must be in [0, 100]";
  return s.str();
}

cv::Mat1f disparityToDepth(const cv::Mat1f& disparity, const StereoCamera& camera, const TriangulationParams& params) {
  cv::Mat1f depth(disparity.size(), std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity(y, x);
      if (!std::isfinite(d)) continue;
      const double z = camera.depthFromDisparity(d);
      if (std::isfinite(z) && z >= params.min_depth && z <= params.max_depth) depth(y, x) = static_cast<float>(z);
    }
  }
  return depth;
}

Mesh disparityToMesh(const cv::Mat1f& disparity, const StereoCamera& camera, const TriangulationParams& params,
                     std::vector<cv::Point>* pixel_of_vertex, cv::Mat1i* vertex_of_pixel) {
  Mesh mesh;
  cv::Mat1f depth = disparityToDepth(disparity, camera, params);
  if (params.boundary_erosion > 0 && !depth.empty()) {
    // Outside the image counts as valid: the image border is not a silhouette.
    const cv::Mat1b valid = depth == depth;
    cv::Mat1b inner;
    cv::erode(valid, inner, cv::Mat(), cv::Point(-1, -1), params.boundary_erosion, cv::BORDER_CONSTANT, cv::Scalar(255));
    depth.setTo(std::numeric_limits<float>::quiet_NaN(), inner == 0);
  }
  cv::Mat1i index(disparity.size(), -1);
  if (pixel_of_vertex) pixel_of_vertex->clear();
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      const float z = depth(y, x);
      if (!std::isfinite(z)) continue;
      index(y, x) = static_cast<int>(mesh.positions.size());
      mesh.positions.push_back(camera.unproject(x, y, z).cast<float>());
      if (pixel_of_vertex) pixel_of_vertex->emplace_back(x, y);
    }
  }
  const float jump = static_cast<float>(params.max_disparity_jump);
  auto linked = [&](cv::Point a, cv::Point b) { return std::abs(disparity(a) - disparity(b)) < jump; };
  auto tryTriangle = [&](cv::Point a, cv::Point b, cv::Point c) {
    if (index(a) < 0 || index(b) < 0 || index(c) < 0) return false;
    if (!linked(a, b) || !linked(b, c) || !linked(a, c)) return false;
    mesh.triangles.emplace_back(index(a), index(b), index(c));
    return true;
  };
  for (int y = 0; y + 1 < depth.rows; ++y) {
    for (int x = 0; x + 1 < depth.cols; ++x) {
      const cv::Point p00(x, y), p10(x + 1, y), p01(x, y + 1), p11(x + 1, y + 1);
      // Counter-clockwise seen from the camera (x right, y down, z forward): normal towards -z.
      const std::size_t before = mesh.triangles.size();
      const bool a = tryTriangle(p00, p01, p10);
      const bool b = tryTriangle(p10, p01, p11);
      if (!a && !b) {
        mesh.triangles.resize(before);
        tryTriangle(p00, p01, p11);  // the other diagonal
        tryTriangle(p00, p11, p10);
      }
    }
  }
  computeVertexNormals(&mesh);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (mesh.normals[i].squaredNorm() == 0.f) mesh.normals[i] = -mesh.positions[i].normalized();
  }
  mesh.visible.assign(mesh.positions.size(), 1);
  if (vertex_of_pixel) *vertex_of_pixel = index;
  return mesh;
}

cv::Mat1f maskDisparity(const cv::Mat1f& disparity, const cv::Mat& mask) {
  cv::Mat1f out(disparity.size(), std::numeric_limits<float>::quiet_NaN());
  if (mask.empty() || mask.size() != disparity.size() || mask.type() != CV_8UC1) return out;
  disparity.copyTo(out, mask);
  return out;
}

}  // namespace stereo
}  // namespace fiv
