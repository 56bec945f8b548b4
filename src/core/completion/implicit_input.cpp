#include "fluid_in_video/completion/implicit_input.h"

#include "fluid_in_video/completion/surface_completion.h"
#include "mesh_components.h"
#include "point_index.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fiv {
namespace completion {

std::string ImplicitParams::validate() const {
  std::ostringstream err;
  if (convention != "auto" && convention != "sdf" && convention != "indicator") err << "convention must be auto, sdf or indicator (got " << convention << ")";
  else if (!std::isfinite(iso)) err << "iso must be finite";
  else if (icp_iterations < 0) err << "icp_iterations must be >= 0";
  else if (!(max_match_distance > 0)) err << "max_match_distance must be > 0";
  else if (!(max_frame_gap > 0)) err << "max_frame_gap must be > 0";
  return err.str();
}

std::string implicitConvention(const VoxelGrid& grid, const ImplicitParams& params) {
  if (params.convention != "auto") return params.convention;
  const std::string& q = grid.quantity;
  if (q == "level_set" || q == "sdf" || q == "signed_distance") return "sdf";
  return "indicator";
}

ImplicitResult ImplicitCompleter::process(const VoxelGrid& grid, double stamp) {
  ImplicitResult res;
  std::ostringstream note;
  const std::string pe = params_.validate();
  if (!pe.empty()) { res.error = "bad parameters: " + pe; return res; }
  const std::string ge = grid.validate();
  if (!ge.empty()) { res.error = "bad grid: " + ge; return res; }
  if (grid.dims.minCoeff() < 3) { res.error = "grid smaller than 3 voxels along an axis"; return res; }
  for (float v : grid.data)
    if (!std::isfinite(v)) { res.error = "grid has non-finite values"; return res; }
  // Inside-positive field for the extractor (chi > iso inside).
  const bool sdf = implicitConvention(grid, params_) == "sdf";
  VoxelGrid f = grid;
  float iso = static_cast<float>(params_.iso);
  if (sdf) {
    for (float& v : f.data) v = -v;
    iso = 0.f;
  }
  Mesh mesh = extractIsoSurface(f, iso);
  dropSmallComponents(params_.min_component_vertices, &mesh);
  if (mesh.empty()) {
    res.error = std::string("no ") + (sdf ? "negative (inside) sdf" : "indicator above the iso-value") + " region in the grid";
    return res;
  }
  const std::size_t n = mesh.positions.size();
  mesh.visible.assign(n, 0);
  mesh.velocities.assign(n, Eigen::Vector3f::Zero());
  std::vector<int> label;
  res.components = static_cast<std::size_t>(vertexComponents(mesh, &label));

  const double dt = stamp - previous_stamp_;
  if (!has_previous_) {
    note << "first frame: zero velocities; ";
  } else if (!(dt > 0) || dt > params_.max_frame_gap) {
    note << "stamp gap " << dt << " s outside (0, " << params_.max_frame_gap << "]: zero velocities, restarted; ";
  } else {
    const PointIndex index(previous_.positions, static_cast<float>(params_.max_match_distance));
    double sq_sum = 0.0;
    std::size_t sq_n = 0;
    for (std::size_t comp = 0; comp < res.components; ++comp) {
      std::vector<std::size_t> ids;
      for (std::size_t i = 0; i < n; ++i) if (label[i] == static_cast<int>(comp)) ids.push_back(i);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // this frame -> previous frame
      bool ok = false;
      double rms = 0.0;
      for (int it = 0; it < std::max(1, params_.icp_iterations); ++it) {
        Eigen::Matrix3Xd src(3, ids.size()), dst(3, ids.size());
        int m = 0;
        double s2 = 0.0;
        for (std::size_t i : ids) {
          const Eigen::Vector3f y = (T * mesh.positions[i].cast<double>()).cast<float>();
          float d2 = 0.f;
          const int j = index.nearest(y, &d2);
          if (j < 0) continue;
          src.col(m) = mesh.positions[i].cast<double>();
          dst.col(m) = previous_.positions[j].cast<double>();
          s2 += d2;
          ++m;
        }
        if (m < 4 || m < static_cast<int>(ids.size()) / 4) { ok = false; break; }
        rms = std::sqrt(s2 / m);
        if (params_.icp_iterations == 0) { ok = true; break; }
        T.matrix() = Eigen::umeyama(src.leftCols(m), dst.leftCols(m), false);
        ok = true;
      }
      if (!ok) continue;
      ++res.matched_components;
      sq_sum += rms * rms * ids.size();
      sq_n += ids.size();
      for (std::size_t i : ids) {
        const Eigen::Vector3d x = mesh.positions[i].cast<double>();
        mesh.velocities[i] = ((x - T * x) / dt).cast<float>();
      }
    }
    res.velocities_from_previous = res.matched_components > 0;
    res.icp_rms = sq_n ? std::sqrt(sq_sum / sq_n) : 0.0;
    if (res.matched_components < res.components)
      note << res.components - res.matched_components << " of " << res.components
           << " components without a match in the previous mesh: zero velocities there; ";
  }
  res.volume = signedVolume(mesh);
  res.mesh = std::move(mesh);
  previous_ = res.mesh;
  previous_stamp_ = stamp;
  has_previous_ = true;
  res.note = note.str();
  return res;
}

}  // namespace completion
}  // namespace fiv
