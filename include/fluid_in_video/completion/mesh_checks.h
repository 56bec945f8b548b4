// CGAL's validity checks of a closed object mesh: each edge in exactly two triangles, no
// self-intersection. The CGAL headers stay in one translation unit
// (src/core/completion/mesh_checks_cgal.cpp, library fiv_core_completion_cgal): this header has
// a plain signature only.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <cstddef>
#include <string>

namespace fiv {
namespace completion {

struct CgalMeshCheck {
  // CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh: every edge in at most two
  // triangles, consistently oriented across it, no non-manifold vertex (the triangles of a
  // vertex form one fan). Only then is the mesh converted to a CGAL::Surface_mesh and checked.
  bool polygon_mesh = false;
  bool closed = false;                  // CGAL::is_closed: no border edge (with the above: every edge in exactly two triangles)
  std::size_t components = 0;           // PMP::connected_components
  bool self_intersects = true;          // PMP::does_self_intersect (exact predicates, Epick)
  std::size_t intersecting_pairs = 0;   // PMP::self_intersections: pairs of intersecting triangles (if counted)
  std::size_t inward_components = 0;    // components that PMP::is_outward_oriented calls inward (each checked alone)
  bool bounds_volume = false;           // PMP::does_bound_a_volume: closed, no self-intersection, orientation consistent with nesting
  std::size_t degenerate_faces = 0;     // PMP::is_degenerate_triangle_face (collinear corners)
  std::string error;                    // why the mesh could not be checked (empty mesh, bad index ...)
  // Everything the issue asks for: a two-manifold closed mesh without self-intersection, every
  // component outward.
  bool ok() const {
    return error.empty() && polygon_mesh && closed && !self_intersects && inward_components == 0 && bounds_volume;
  }
};

// count_pairs: also list the intersecting triangle pairs (slower when there are many; the
// does_self_intersect answer stops at the first pair).
CgalMeshCheck checkMeshCgal(const Mesh& mesh, bool count_pairs = true);

// One line for logs and reports: "manifold 1 closed 1 components 2 self-intersecting pairs 0 ...".
std::string describe(const CgalMeshCheck& c);

}  // namespace completion
}  // namespace fiv
