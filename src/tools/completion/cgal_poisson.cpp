// CGAL's Poisson surface reconstruction (Kazhdan 2006 on a refined Delaunay triangulation,
// CGAL 5.5 poisson_surface_reconstruction_delaunay), the measured alternative to our grid
// solve. CGAL's headers stay in this one translation unit of the benchmark tool.
#include "fluid_in_video/completion/surface_completion.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/compute_average_spacing.h>
#include <CGAL/poisson_surface_reconstruction.h>
#include <CGAL/property_map.h>

#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace fiv_bench {

bool cgalPoisson(const fiv::completion::OrientedPoints& pts, fiv::Mesh* out, std::string* error) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = K::Point_3;
  using Vector = K::Vector_3;
  using PointWithNormal = std::pair<Point, Vector>;
  using SurfaceMesh = CGAL::Surface_mesh<Point>;
  std::vector<PointWithNormal> points;
  points.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts.points[i];
    const auto& n = pts.normals[i];
    points.emplace_back(Point(p.x(), p.y(), p.z()), Vector(n.x(), n.y(), n.z()));
  }
  try {
    const double spacing = CGAL::compute_average_spacing<CGAL::Sequential_tag>(
        points, 6, CGAL::parameters::point_map(CGAL::First_of_pair_property_map<PointWithNormal>()));
    SurfaceMesh mesh;
    const bool ok = CGAL::poisson_surface_reconstruction_delaunay(
        points.begin(), points.end(), CGAL::First_of_pair_property_map<PointWithNormal>(),
        CGAL::Second_of_pair_property_map<PointWithNormal>(), mesh, spacing);
    if (!ok) { *error = "poisson_surface_reconstruction_delaunay failed"; return false; }
    out->positions.clear();
    out->triangles.clear();
    std::vector<int> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
    for (auto v : mesh.vertices()) {
      const Point& p = mesh.point(v);
      index[v.idx()] = static_cast<int>(out->positions.size());
      out->positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    }
    for (auto f : mesh.faces()) {
      int ids[3], k = 0;
      for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) if (k < 3) ids[k++] = index[v.idx()];
      if (k == 3) out->triangles.emplace_back(ids[0], ids[1], ids[2]);
    }
    fiv::computeVertexNormals(out);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}

}  // namespace fiv_bench
