#include "fluid_in_video/fluid/floor_plane.h"

#include "../common/planes_in_turn.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

namespace fiv {
namespace fluid {

std::string FloorPlaneParams::validate() const {
  if (!down_hint.allFinite() || down_hint.norm() < 1e-9) return "down_hint must be a non-zero vector";
  if (!(max_angle_deg > 0 && max_angle_deg <= 90)) return "max_angle_deg must be in (0, 90]";
  if (!(distance_threshold > 0)) return "distance_threshold must be > 0";
  if (max_iterations < 10) return "max_iterations must be >= 10";
  if (max_planes < 1) return "max_planes must be >= 1";
  if (!(min_support > 0 && min_support < 1)) return "min_support must be in (0, 1)";
  if (mesh_samples < 100) return "mesh_samples must be >= 100";
  return "";
}

Eigen::Isometry3d worldFromFloor(const Eigen::Vector3d& up_in, double offset) {
  const Eigen::Vector3d z = up_in.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z * z.x();
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitZ() - z * z.z();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_wi;  // rows: world axes in input coordinates
  R_wi.row(0) = x.transpose();
  R_wi.row(1) = y.transpose();
  R_wi.row(2) = z.transpose();
  // The input origin is at height -offset above the plane (up . 0 + offset = signed distance).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_wi;
  T.translation() = Eigen::Vector3d(0, 0, offset / up_in.norm());
  return T;
}

FloorPlaneResult estimateFloorPlane(const std::vector<Eigen::Vector3f>& points, const FloorPlaneParams& params) {
  FloorPlaneResult res;
  res.error = params.validate();
  if (!res.error.empty()) return res;
  const Eigen::Vector3d down = params.down_hint.normalized();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const auto& p : points)
    if (p.allFinite()) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  res.points = int(cloud->size());
  if (cloud->size() < 50) {
    res.error = "too few finite points (" + std::to_string(cloud->size()) + ") for a plane fit";
    return res;
  }
  std::srand(params.seed);  // PCL's RANSAC draws samples with std::rand
  const double cos_max = std::cos(params.max_angle_deg * M_PI / 180.0);
  double best_score = -1;
  std::ostringstream why;
  int plane = 0;  // planes fitted so far
  internal::planesInTurn(
      cloud, params.distance_threshold, params.max_iterations, 50, [&] { return plane < params.max_planes; },
      [&](const Eigen::VectorXf& refined, const std::vector<int>& inliers) {
        ++res.planes_tried;
        Eigen::Vector3d n(refined[0], refined[1], refined[2]);
        double d = refined[3];
        const double nn = n.norm();
        n /= nn;
        d /= nn;
        if (n.dot(down) > 0) {  // normal up: against the hint
          n = -n;
          d = -d;
        }
        const double c = -n.dot(down);
        const double support = double(inliers.size()) / double(cloud->size());
        why << (plane ? "; " : "") << "plane " << plane << ": " << std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI
            << " deg from down, support " << support;
        if (c >= cos_max && support >= params.min_support) {
          const double score = support * c;
          if (score > best_score) {
            best_score = score;
            res.ok = true;
            res.up = n;
            res.offset = d;
            res.inliers = int(inliers.size());
            res.angle_to_hint_deg = std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI;
          }
        }
        ++plane;
        return params.distance_threshold;  // this plane's inliers leave; look for the next one
      });
  if (!res.ok) {
    res.error = "no plane within " + std::to_string(params.max_angle_deg) + " deg of down_hint with support >= " +
                std::to_string(params.min_support) + " (" + why.str() + ")";
    return res;
  }
  res.error.clear();
  res.camera_height = res.offset;  // up . 0 + offset: height of the input origin above the plane
  res.world_from_input = worldFromFloor(res.up, res.offset);
  return res;
}

FloorPlaneResult estimateFloorPlane(const Mesh& mesh, const FloorPlaneParams& params) {
  FloorPlaneResult res;
  res.error = params.validate();
  if (!res.error.empty()) return res;
  // Triangle areas (facing the origin when asked), then a deterministic area-uniform sampling.
  std::vector<double> cum;
  std::vector<int> tri;
  double total = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    if (int(f.maxCoeff()) >= int(mesh.positions.size()) || f.minCoeff() < 0) continue;
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>(), b = mesh.positions[f[1]].cast<double>(),
                          c = mesh.positions[f[2]].cast<double>();
    const Eigen::Vector3d nrm = (b - a).cross(c - a);
    const double area = 0.5 * nrm.norm();
    if (!(area > 0) || !std::isfinite(area)) continue;
    if (params.camera_facing_only && nrm.dot((a + b + c) / 3.0) >= 0) continue;  // faces away from the origin
    total += area;
    cum.push_back(total);
    tri.push_back(int(t));
  }
  if (tri.empty()) {
    res.error = "mesh has no usable (camera-facing) triangles";
    return res;
  }
  std::mt19937 rng(params.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(params.mesh_samples);
  for (int s = 0; s < params.mesh_samples; ++s) {
    const std::size_t q = std::min(std::size_t(std::lower_bound(cum.begin(), cum.end(), U(rng) * total) - cum.begin()),
                                   tri.size() - 1);
    const auto& f = mesh.triangles[tri[q]];
    double r1 = U(rng), r2 = U(rng);
    if (r1 + r2 > 1) {
      r1 = 1 - r1;
      r2 = 1 - r2;
    }
    pts.push_back((mesh.positions[f[0]] + float(r1) * (mesh.positions[f[1]] - mesh.positions[f[0]]) +
                   float(r2) * (mesh.positions[f[2]] - mesh.positions[f[0]])));
  }
  return estimateFloorPlane(pts, params);
}

}  // namespace fluid
}  // namespace fiv
