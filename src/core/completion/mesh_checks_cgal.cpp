// CGAL's checks of a closed object mesh (mesh_checks.h). The only file of the completion core
// that includes CGAL (it compiles slowly): Surface_mesh over the Epick kernel (exact
// predicates, so the self-intersection answer does not depend on rounding).
#include "fluid_in_video/completion/mesh_checks.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <exception>
#include <iterator>
#include <sstream>
#include <utility>
#include <vector>

namespace fiv {
namespace completion {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;
}  // namespace

CgalMeshCheck checkMeshCgal(const Mesh& mesh, bool count_pairs) {
  CgalMeshCheck c;
  if (mesh.triangles.empty() || mesh.positions.empty()) { c.error = "empty mesh"; return c; }
  const int nv = static_cast<int>(mesh.positions.size());
  std::vector<Point> points;
  points.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) {
    if (!p.allFinite()) { c.error = "a vertex is not finite"; return c; }
    points.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<std::array<std::size_t, 3>> soup;
  soup.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= nv) { c.error = "a triangle indexes a missing vertex"; return c; }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) { c.error = "a triangle repeats a vertex"; return c; }
    soup.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  try {
    c.polygon_mesh = PMP::is_polygon_soup_a_polygon_mesh(soup);
    if (!c.polygon_mesh) return c;  // not two-manifold / not consistently oriented: nothing more is defined
    SurfaceMesh sm;
    PMP::polygon_soup_to_polygon_mesh(points, soup, sm);
    c.closed = CGAL::is_closed(sm);
    for (const auto f : faces(sm)) c.degenerate_faces += PMP::is_degenerate_triangle_face(f, sm) ? 1 : 0;
    auto fccmap = sm.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:cc", 0).first;
    c.components = PMP::connected_components(sm, fccmap);
    c.self_intersects = PMP::does_self_intersect(sm);
    if (count_pairs && c.self_intersects) {
      std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
      PMP::self_intersections(sm, std::back_inserter(pairs));
      c.intersecting_pairs = pairs.size();
    }
    if (c.closed) {
      // is_outward_oriented looks at one component (its extreme vertex): check each alone.
      std::vector<SurfaceMesh> parts;
      if (c.components > 1) PMP::split_connected_components(sm, parts);
      else parts.push_back(sm);
      for (const SurfaceMesh& part : parts) c.inward_components += PMP::is_outward_oriented(part) ? 0 : 1;
      c.bounds_volume = !c.self_intersects && PMP::does_bound_a_volume(sm);
    }
  } catch (const std::exception& e) {
    c.error = std::string("CGAL: ") + e.what();
  }
  return c;
}

std::string describe(const CgalMeshCheck& c) {
  std::ostringstream s;
  if (!c.error.empty()) { s << "not checked: " << c.error; return s.str(); }
  s << "manifold " << c.polygon_mesh << " closed " << c.closed << " components " << c.components << " self-intersecting "
    << c.self_intersects << " (pairs " << c.intersecting_pairs << ") inward components " << c.inward_components
    << " bounds a volume " << c.bounds_volume << " degenerate faces " << c.degenerate_faces;
  return s.str();
}

}  // namespace completion
}  // namespace fiv
