#include "fluid_in_video/completion/visual_hull.h"

#include "fluid_in_video/completion/surface_completion.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <sstream>

namespace fiv {
namespace completion {

Eigen::Vector3d CalibratedCamera::centre() const {
  const cv::Vec3d c = -(R.t() * t);
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

bool readCameraConfig(const std::string& path, double translation_scale, int width, int height,
                      CalibratedCamera* camera, std::string* error) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) { if (error) *error = "cannot open " + path; return false; }
    cv::Mat K, dist, rvec, tvec;
    fs["CameraMatrix"] >> K;
    fs["DistortionCoeffs"] >> dist;
    fs["Rotation"] >> rvec;
    fs["Translation"] >> tvec;
    if (K.size() != cv::Size(3, 3) || rvec.total() != 3 || tvec.total() != 3) {
      if (error) *error = path + ": CameraMatrix, Rotation or Translation missing";
      return false;
    }
    K.convertTo(K, CV_64F);
    rvec.convertTo(rvec, CV_64F);
    tvec.convertTo(tvec, CV_64F);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    camera->K = cv::Matx33d(K);
    camera->R = cv::Matx33d(R);
    camera->t = cv::Vec3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)) / translation_scale;
    if (!dist.empty()) dist.convertTo(camera->distortion, CV_64F);
    camera->width = width;
    camera->height = height;
  } catch (const cv::Exception& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
  return true;
}

std::string VisualHullParams::validate() const {
  std::ostringstream err;
  if (!(voxel_size > 0)) err << "voxel_size must be > 0";
  else if (!((max_corner - min_corner).minCoeff() > 2 * voxel_size)) err << "bounds must span more than two voxels";
  else if (((max_corner - min_corner) / voxel_size).prod() > 5e7) err << "more than 5e7 voxels: raise voxel_size";
  else if (min_views < 0) err << "min_views must be >= 0";
  else if (max_misses < 0) err << "max_misses must be >= 0";
  else if (smoothing_passes < 0) err << "smoothing_passes must be >= 0";
  return err.str();
}

VisualHullResult visualHull(const std::vector<CalibratedCamera>& cameras, const std::vector<cv::Mat>& silhouettes,
                            const VisualHullParams& params) {
  VisualHullResult res;
  std::ostringstream err;
  const std::string pe = params.validate();
  if (!pe.empty()) err << "bad parameters: " << pe;
  else if (cameras.empty() || cameras.size() != silhouettes.size()) err << cameras.size() << " cameras for " << silhouettes.size() << " silhouettes";
  else {
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const cv::Mat& s = silhouettes[c];
      if (s.empty() || s.type() != CV_8UC1 || s.cols != cameras[c].width || s.rows != cameras[c].height) {
        err << "silhouette " << c << " is empty, not mono8 or not " << cameras[c].width << "x" << cameras[c].height;
        break;
      }
      if (cv::countNonZero(s) == 0) { err << "silhouette " << c << " has no foreground"; break; }
    }
  }
  if (!err.str().empty()) { res.error = err.str(); return res; }

  VoxelGrid& g = res.occupancy;
  g.origin = params.min_corner;
  g.voxel_size = params.voxel_size;
  g.quantity = "occupancy";
  g.resize((((params.max_corner - params.min_corner) / params.voxel_size).array().ceil().cast<int>() + 1).matrix(), 0.f);
  const std::size_t n = g.size();
  std::vector<cv::Point3f> centres(n);
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        const Eigen::Vector3f p = g.centre(i, j, k);
        centres[g.index(i, j, k)] = cv::Point3f(p.x(), p.y(), p.z());
      }
  std::vector<int> views(n, 0);
  std::vector<int> carved(n, 0);
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const CalibratedCamera& cam = cameras[c];
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(cam.R), rvec);
    std::vector<cv::Point2f> px;
    cv::projectPoints(centres, rvec, cv::Mat(cam.t), cv::Mat(cam.K), cam.distortion, px);
    for (std::size_t v = 0; v < n; ++v) {
      const cv::Vec3d pc = cam.R * cv::Vec3d(centres[v].x, centres[v].y, centres[v].z) + cam.t;
      if (pc[2] <= 0) continue;
      const int u = static_cast<int>(std::lround(px[v].x)), w = static_cast<int>(std::lround(px[v].y));
      if (u < 0 || w < 0 || u >= cam.width || w >= cam.height) continue;
      ++views[v];
      if (!silhouettes[c].at<std::uint8_t>(w, u)) ++carved[v];
    }
  }
  const int need = params.min_views > 0 ? params.min_views : static_cast<int>(cameras.size());
  for (std::size_t v = 0; v < n; ++v) {
    if (carved[v] <= params.max_misses && views[v] >= need) { g.data[v] = 1.f; ++res.occupied_voxels; }
  }
  if (res.occupied_voxels == 0) { res.error = "no voxel inside every silhouette (calibration or bounds wrong?)"; return res; }
  for (int pass = 0; pass < params.smoothing_passes; ++pass) {
    std::vector<float> out(n, 0.f);
    for (int k = 1; k + 1 < g.dims.z(); ++k)
      for (int j = 1; j + 1 < g.dims.y(); ++j)
        for (int i = 1; i + 1 < g.dims.x(); ++i) {
          float s = 0.f;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) s += g.at(i + dx, j + dy, k + dz);
          out[g.index(i, j, k)] = s / 27.f;
        }
    g.data.swap(out);
  }
  res.mesh = extractIsoSurface(g, 0.5f);
  if (params.keep_largest && !res.mesh.empty()) {
    std::vector<int> label;
    const int nc = vertexComponents(res.mesh, &label);
    std::vector<int> count(nc, 0);
    for (int l : label) ++count[l];
    const int best = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
    Mesh m;
    std::vector<int> remap(res.mesh.numVertices(), -1);
    for (std::size_t i = 0; i < res.mesh.numVertices(); ++i) {
      if (label[i] != best) continue;
      remap[i] = static_cast<int>(m.positions.size());
      m.positions.push_back(res.mesh.positions[i]);
      m.normals.push_back(res.mesh.normals[i]);
    }
    for (const auto& t : res.mesh.triangles) if (remap[t[0]] >= 0) m.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
    res.mesh = std::move(m);
  }
  if (res.mesh.empty()) res.error = "the hull is thinner than a voxel everywhere";
  return res;
}

}  // namespace completion
}  // namespace fiv
