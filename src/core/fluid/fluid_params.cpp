#include "fluid_in_video/fluid/authoring.h"
#include "fluid_in_video/fluid/fluid_params.h"

#include <cmath>
#include <sstream>

namespace fiv {
namespace fluid {

Eigen::Vector3i FluidParams::cells() const {
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a) n[a] = int(std::ceil((domain_max[a] - domain_min[a]) / voxel_size - 1e-9));
  return n;
}

Eigen::Vector3d FluidParams::gridMax() const { return domain_min + voxel_size * cells().cast<double>(); }

std::string FluidParams::validate() const {
  std::ostringstream s;
  if (!(voxel_size > 0) || !std::isfinite(voxel_size)) return "voxel_size must be > 0";
  if (!domain_min.allFinite() || !domain_max.allFinite()) return "domain corners must be finite";
  for (int a = 0; a < 3; ++a)
    if (!(domain_max[a] - domain_min[a] >= 2 * voxel_size)) {
      s << "domain box has zero (or less than two cells) size along axis " << a << ": min " << domain_min[a]
        << " max " << domain_max[a] << " voxel " << voxel_size;
      return s.str();
    }
  const Eigen::Vector3i n = cells();
  if (n.maxCoeff() > 512 || double(n.x()) * n.y() * n.z() > 300.0 * 300 * 300)
    return "grid too large (more than 512 cells on an axis or 27M cells)";
  if (!gravity.allFinite()) return "gravity must be finite";
  if (!(cfl > 0) || cfl > 10) return "cfl must be in (0, 10]";
  if (max_substeps < 1) return "max_substeps must be >= 1";
  if (!(min_substep > 0)) return "min_substep must be > 0";
  if (!(pressure_tolerance > 0 && pressure_tolerance < 1)) return "pressure_tolerance must be in (0, 1)";
  if (pressure_max_iterations < 1) return "pressure_max_iterations must be >= 1";
  if (!(flip_ratio >= 0 && flip_ratio <= 1)) return "flip_ratio must be in [0, 1]";
  if (!(viscosity >= 0) || !std::isfinite(viscosity)) return "viscosity must be >= 0";
  if (particles_per_axis < 1 || particles_per_axis > 4) return "particles_per_axis must be in [1, 4]";
  if (narrow_band_cells != 0 && (narrow_band_cells < 2 || narrow_band_cells > 16))
    return "narrow_band_cells must be 0 (off) or in [2, 16]";
  if (!(seed_jitter >= 0 && seed_jitter <= 1)) return "seed_jitter must be in [0, 1]";
  if (!(density > 0)) return "density must be > 0";
  if (!(density_correction >= 0 && density_correction <= 1)) return "density_correction must be in [0, 1]";
  if (!(vorticity >= 0)) return "vorticity must be >= 0";
  if (!(density_dissipation >= 0) || !(temperature_dissipation >= 0)) return "dissipation rates must be >= 0";
  return "";
}

FluidParams waterPreset() {
  FluidParams p;
  p.kind = FluidKind::kLiquid;
  p.flip_ratio = 0.95;
  p.viscosity = 0.0;  // real water (1e-6 m^2/s) is far below the grid's numerical viscosity
  p.density = 1000.0;
  return p;
}

FluidParams honeyPreset() {
  FluidParams p;
  p.kind = FluidKind::kLiquid;
  p.flip_ratio = 0.5;
  p.viscosity = 0.05;  // m^2/s: thick honey (real honey 2e-3..1e-2) so that it shows at 4 cm cells
  p.density = 1420.0;
  return p;
}

FluidParams smokePreset() {
  FluidParams p;
  p.kind = FluidKind::kSmoke;
  p.open_top = true;
  p.density = 1.2;
  return p;
}

bool Shape::contains(const Eigen::Vector3d& p) const {
  switch (type) {
    case ShapeType::kBox:
      return (p.array() >= min_corner.array()).all() && (p.array() <= max_corner.array()).all();
    case ShapeType::kSphere:
      return (p - centre).squaredNorm() <= radius * radius;
    case ShapeType::kMesh:
      return false;
  }
  return false;
}

std::string Shape::validate() const {
  switch (type) {
    case ShapeType::kBox:
      if (!min_corner.allFinite() || !max_corner.allFinite()) return "box corners must be finite";
      if (!((max_corner - min_corner).minCoeff() > 0)) return "box has zero size";
      return "";
    case ShapeType::kSphere:
      if (!centre.allFinite() || !(radius > 0)) return "sphere needs a finite centre and radius > 0";
      return "";
    case ShapeType::kMesh:
      if (mesh.empty()) return "mesh shape is empty";
      return mesh.validate();
  }
  return "unknown shape";
}

std::string Emitter::validate() const {
  if (!position.allFinite() || !direction.allFinite()) return "emitter position/direction must be finite";
  if (!(direction.norm() > 1e-9)) return "emitter direction must be non-zero";
  if (!(radius > 0)) return "emitter radius must be > 0";
  if (!(speed >= 0) || !(rate >= 0)) return "emitter speed and rate must be >= 0";
  if (!std::isfinite(start) || !std::isfinite(duration)) return "emitter start/duration must be finite";
  return "";
}

}  // namespace fluid
}  // namespace fiv
