#include "fluid_in_video/fluid/anchored_scene.h"
#include "fluid_in_video/common/stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fiv {
namespace fluid {

namespace {

struct AnchorName {
  Anchor anchor;
  const char* name;
};
const AnchorName kNames[] = {{Anchor::kWorld, "world"},
                             {Anchor::kFloor, "floor"},
                             {Anchor::kObjectTop, "object_top"},
                             {Anchor::kObjectCentre, "object_centre"},
                             {Anchor::kObjectBottom, "object_bottom"}};

// The floor's height below (x, y): the plane, or without one the object's lowest point.
bool floorZ(const SceneAnchors& a, double x, double y, double* z, std::string* err) {
  if (a.have_floor) {
    *z = a.floorHeightAt(x, y);
    return true;
  }
  if (a.have_object) {
    *z = a.object_box.min().z();
    return true;
  }
  *err = "no floor plane found in the background and no object to stand in for it";
  return false;
}

// The anchor point; newest: the object anchors of the newest frame (a following emitter).
bool anchorPoint(Anchor anchor, const SceneAnchors& a, bool newest, const Eigen::Vector3d& offset, Eigen::Vector3d* p,
                 std::string* err) {
  if (isObjectAnchor(anchor) && !a.have_object) {
    *err = std::string(toString(anchor)) + " needs an object mesh (none seen yet)";
    return false;
  }
  switch (anchor) {
    case Anchor::kWorld:
      *p = offset;
      return true;
    case Anchor::kFloor: {
      double z = 0;
      if (!floorZ(a, offset.x(), offset.y(), &z, err)) return false;
      *p = Eigen::Vector3d(offset.x(), offset.y(), z + offset.z());
      return true;
    }
    case Anchor::kObjectTop:
      *p = a.objectTop(newest) + offset;
      return true;
    case Anchor::kObjectCentre:
      *p = a.objectCentre(newest) + offset;
      return true;
    case Anchor::kObjectBottom:
      *p = a.objectBottom(newest) + offset;
      return true;
  }
  return false;
}

// Moves a shape given relative to its anchor into the world; *bounds gets its box.
bool placeShape(Anchor anchor, const SceneAnchors& a, Shape* s, Eigen::AlignedBox3d* bounds, std::string* err) {
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  switch (s->type) {
    case ShapeType::kBox:
      ref = 0.5 * (s->min_corner + s->max_corner);
      break;
    case ShapeType::kSphere:
      ref = s->centre;
      break;
    case ShapeType::kMesh: {
      Eigen::Vector3f lo, hi;
      if (boundingBox(s->mesh, &lo, &hi)) ref = (0.5f * (lo + hi)).cast<double>();
      break;
    }
  }
  // The floor is read below the shape's own x, y; the object anchors do not depend on them.
  Eigen::Vector3d p;
  if (!anchorPoint(anchor, a, false, ref, &p, err)) return false;
  const Eigen::Vector3d d = p - ref;
  switch (s->type) {
    case ShapeType::kBox:
      s->min_corner += d;
      s->max_corner += d;
      *bounds = Eigen::AlignedBox3d(s->min_corner, s->max_corner);
      break;
    case ShapeType::kSphere:
      s->centre += d;
      *bounds = Eigen::AlignedBox3d(s->centre - Eigen::Vector3d::Constant(s->radius),
                                    s->centre + Eigen::Vector3d::Constant(s->radius));
      break;
    case ShapeType::kMesh: {
      transformMesh(Eigen::Matrix3f::Identity(), d.cast<float>(), &s->mesh);
      Eigen::Vector3f lo, hi;
      boundingBox(s->mesh, &lo, &hi);
      *bounds = Eigen::AlignedBox3d(lo.cast<double>(), hi.cast<double>());
      break;
    }
  }
  return true;
}

long cellCount(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double dx) {
  long n = 1;
  for (int a = 0; a < 3; ++a) n *= std::max(1L, static_cast<long>(std::ceil((hi[a] - lo[a]) / dx - 1e-9)));
  return n;
}

Eigen::Vector3d clampInside(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                            double inset) {
  Eigen::Vector3d q;
  for (int a = 0; a < 3; ++a) q[a] = std::clamp(p[a], lo[a] + inset, std::max(lo[a] + inset, hi[a] - inset));
  return q;
}

}  // namespace

const char* toString(Anchor a) {
  for (const AnchorName& n : kNames)
    if (n.anchor == a) return n.name;
  return "?";
}

bool parseAnchor(const std::string& name, Anchor* a) {
  for (const AnchorName& n : kNames)
    if (name == n.name) {
      *a = n.anchor;
      return true;
    }
  return false;
}

bool isObjectAnchor(Anchor a) {
  return a == Anchor::kObjectTop || a == Anchor::kObjectCentre || a == Anchor::kObjectBottom;
}

std::string DomainFit::validate() const {
  if (!(margin >= 0)) return "domain margin must be >= 0 m";
  if (!(headroom >= 0)) return "domain headroom must be >= 0 m";
  if (max_cells < 64) return "domain max_cells must be >= 64";
  if (object_cells < 0) return "domain object_cells must be >= 0";
  return std::string();
}

std::string PoolSpec::validate() const {
  if (!enabled) return std::string();
  if (!(depth > 0)) return "pool depth must be > 0 m";
  if (!velocity.allFinite()) return "pool velocity must be finite";
  return std::string();
}

bool AnchoredScene::anchored() const {
  if (domain.fit || pool.enabled) return true;
  for (const AnchoredVolume& v : volumes)
    if (v.anchor != Anchor::kWorld) return true;
  for (const AnchoredEmitter& e : emitters)
    if (e.anchor != Anchor::kWorld || e.follow) return true;
  for (const AnchoredDrain& d : drains)
    if (d.anchor != Anchor::kWorld) return true;
  return false;
}

bool AnchoredScene::needsObject() const {
  if (domain.fit) return true;
  for (const AnchoredVolume& v : volumes)
    if (isObjectAnchor(v.anchor)) return true;
  for (const AnchoredEmitter& e : emitters)
    if (isObjectAnchor(e.anchor) || e.follow) return true;
  for (const AnchoredDrain& d : drains)
    if (isObjectAnchor(d.anchor)) return true;
  return false;
}

std::string AnchoredScene::validate() const {
  std::string e = domain.validate();
  if (e.empty()) e = pool.validate();
  for (std::size_t i = 0; e.empty() && i < volumes.size(); ++i)
    if (!(e = volumes[i].volume.shape.validate()).empty()) e = "volumes[" + std::to_string(i) + "]: " + e;
  for (std::size_t i = 0; e.empty() && i < emitters.size(); ++i) {
    if (!(e = emitters[i].emitter.validate()).empty()) e = "emitters[" + std::to_string(i) + "]: " + e;
    else if (emitters[i].follow && !isObjectAnchor(emitters[i].anchor))
      e = "emitters[" + std::to_string(i) + "]: follow needs an object anchor (object_top, object_centre, object_bottom)";
  }
  for (std::size_t i = 0; e.empty() && i < drains.size(); ++i)
    if (!(e = drains[i].drain.shape.validate()).empty()) e = "drains[" + std::to_string(i) + "]: " + e;
  return e;
}

std::string resolveScene(const AnchoredScene& scene, const SceneAnchors& a, const FluidParams& base,
                         ResolvedScene* out) {
  *out = ResolvedScene();
  out->params = base;
  std::string err = scene.validate();
  if (!err.empty()) return err;
  if (scene.domain.fit && !a.have_object) return "the domain is fitted around the object: no object mesh seen yet";

  // Everything placed, in the world; `content` is what the domain must hold.
  Eigen::AlignedBox3d content;
  if (a.have_object) content.extend(a.object_path);
  for (std::size_t i = 0; i < scene.volumes.size(); ++i) {
    InitialVolume v = scene.volumes[i].volume;
    Eigen::AlignedBox3d b;
    if (!placeShape(scene.volumes[i].anchor, a, &v.shape, &b, &err)) return "volumes[" + std::to_string(i) + "]: " + err;
    content.extend(b);
    out->volumes.push_back(v);
  }
  for (std::size_t i = 0; i < scene.drains.size(); ++i) {
    Drain d = scene.drains[i].drain;
    Eigen::AlignedBox3d b;
    if (!placeShape(scene.drains[i].anchor, a, &d.shape, &b, &err)) return "drains[" + std::to_string(i) + "]: " + err;
    content.extend(b);
    out->drains.push_back(d);
  }
  for (std::size_t i = 0; i < scene.emitters.size(); ++i) {
    const AnchoredEmitter& ae = scene.emitters[i];
    Emitter e = ae.emitter;
    if (!anchorPoint(ae.anchor, a, ae.follow, ae.emitter.position, &e.position, &err))
      return "emitters[" + std::to_string(i) + "]: " + err;
    const Eigen::Vector3d r = Eigen::Vector3d::Constant(e.radius);
    content.extend(e.position - r);
    content.extend(e.position + r);
    if (ae.follow) {
      // Wherever the object goes along its path, the emitter follows it: from here on at its
      // heading for the path horizon (the path box bounds that), and over the frames seen.
      Eigen::Vector3d ahead = e.position + (a.object_path.max() - a.object_last.max()).cwiseMax(0.0) +
                              (a.object_path.min() - a.object_last.min()).cwiseMin(0.0);
      ahead.z() = e.position.z();
      Eigen::Vector3d seen;
      anchorPoint(ae.anchor, a, false, ae.emitter.position, &seen, &err);
      for (const Eigen::Vector3d& q : {ahead, seen}) {
        content.extend(q - r);
        content.extend(q + r);
      }
    }
    out->emitters.push_back(e);
  }

  FluidParams& p = out->params;
  if (scene.domain.fit) {
    const DomainFit& f = scene.domain;
    Eigen::Vector3d lo = content.min(), hi = content.max();
    for (int ax = 0; ax < 2; ++ax) {
      lo[ax] -= f.margin;
      hi[ax] += f.margin;
    }
    if (scene.pool.enabled && scene.pool.around_background && a.have_background)
      for (int ax = 0; ax < 2; ++ax) {
        lo[ax] = std::min(lo[ax], a.background_box.min()[ax]);
        hi[ax] = std::max(hi[ax], a.background_box.max()[ax]);
      }
    if (f.clip_to_background && a.have_background)
      for (int ax = 0; ax < 2; ++ax) {
        // The room's walls bound the domain; the object is where it was seen, walls or not.
        lo[ax] = std::max(lo[ax], std::min(a.background_box.min()[ax], a.object_box.min()[ax]));
        hi[ax] = std::min(hi[ax], std::max(a.background_box.max()[ax], a.object_box.max()[ax]));
      }
    double bottom = lo.z() - f.margin;
    if (a.have_floor) {
      bottom = a.floorHeightAt(lo.x(), lo.y());
      for (double x : {lo.x(), hi.x()})
        for (double y : {lo.y(), hi.y()}) bottom = std::min(bottom, a.floorHeightAt(x, y));
    } else if (a.have_object) {
      bottom = content.min().z();  // the object stands on something at its lowest point
      out->notes.push_back("no floor plane: the object's lowest point stands in for the floor");
    }
    lo.z() = bottom;
    hi.z() = std::max(hi.z(), bottom + (scene.pool.enabled ? scene.pool.depth : 0.0)) + f.headroom;
    double dx = base.voxel_size;
    const long cells = cellCount(lo, hi, dx);
    if (f.object_cells > 0) {
      const Eigen::Vector3d e = a.main_last.sizes();
      const double fine = std::max(e.x(), e.y()) / f.object_cells;
      if (fine < dx) {
        dx = fine;
        out->notes.push_back(formatNote("voxel size %.3f -> %.4f m for %.0f cells across the object (%.0f cells in the "
                                        "domain; max_cells not applied)",
                                        base.voxel_size, dx, f.object_cells, double(cellCount(lo, hi, dx))));
      }
    } else if (cells > f.max_cells) {
      dx *= std::cbrt(double(cells) / double(f.max_cells));
      while (cellCount(lo, hi, dx) > f.max_cells) dx *= 1.01;
      out->notes.push_back(formatNote("voxel size %.3f -> %.3f m to keep the fitted domain within max_cells", base.voxel_size,
                               dx));
    }
    p.domain_min = lo;
    p.domain_max = hi;
    p.voxel_size = dx;
  }

  if (scene.pool.enabled) {
    const Eigen::Vector3d c = 0.5 * (p.domain_min + p.domain_max);
    double z0 = 0;
    if (!floorZ(a, c.x(), c.y(), &z0, &err)) return "pool: " + err;
    InitialVolume pool;
    pool.shape.type = ShapeType::kBox;
    pool.shape.min_corner = p.domain_min;
    // Up to the grid's max corner (the box rounded up to whole cells), not the box's: the strip
    // between them would start dry, and the pool stays low against those walls (the compositor
    // continues that layer across the open faces).
    const Eigen::Vector3d grid_max = p.gridMax();
    pool.shape.max_corner = Eigen::Vector3d(grid_max.x(), grid_max.y(), z0 + scene.pool.depth);
    pool.velocity = scene.pool.velocity;
    if (!(pool.shape.max_corner.z() > p.domain_min.z())) return "pool: the floor lies below the domain";
    const double cells_deep = (pool.shape.max_corner.z() - p.domain_min.z()) / p.voxel_size;
    if (cells_deep < 2.5)
      out->notes.push_back(formatNote("the pool is only %.1f cells deep (voxel %.3f m): its surface may break up", cells_deep,
                               p.voxel_size));
    out->volumes.insert(out->volumes.begin(), pool);
  }

  // Emitters must lie inside the domain (the solver refuses them otherwise).
  for (std::size_t i = 0; i < out->emitters.size(); ++i) {
    const Eigen::Vector3d q = clampInside(out->emitters[i].position, p.domain_min, p.domain_max, 0.5 * p.voxel_size);
    if ((q - out->emitters[i].position).norm() > 1e-9) {
      out->notes.push_back(formatNote("emitter %.0f moved %.2f m to lie inside the domain", double(i),
                               (q - out->emitters[i].position).norm()));
      out->emitters[i].position = q;
    }
  }

  err = p.validate();
  if (!err.empty()) return "the placed domain is not usable: " + err;
  const Eigen::Vector3i n = p.cells();
  std::string s = formatNote("fluid scene: domain x %.2f..%.2f y %.2f..%.2f", p.domain_min.x(), p.domain_max.x(),
                      p.domain_min.y(), p.domain_max.y()) +
                  formatNote(" z %.2f..%.2f m", p.domain_min.z(), p.domain_max.z()) +
                  formatNote(" (%.0f x %.0f x %.0f cells", n.x(), n.y(), n.z()) + formatNote(" of %.3f m)", p.voxel_size);
  if (scene.pool.enabled) s += formatNote(", pool %.2f m deep on the floor", scene.pool.depth);
  for (std::size_t i = 0; i < out->emitters.size(); ++i) {
    const Eigen::Vector3d& q = out->emitters[i].position;
    s += formatNote(", emitter %.0f at (%.2f, %.2f, %.2f)", double(i), q.x(), q.y(), q.z());
    if (scene.emitters[i].anchor != Anchor::kWorld)
      s += std::string(scene.emitters[i].follow ? " following " : " from ") + toString(scene.emitters[i].anchor);
  }
  out->summary = s;
  return std::string();
}

std::vector<FollowedEmitter> followEmitters(const AnchoredScene& scene, const SceneAnchors& a,
                                            const ResolvedScene& resolved) {
  std::vector<FollowedEmitter> moved;
  if (!a.have_object) return moved;
  const FluidParams& p = resolved.params;
  for (std::size_t i = 0; i < scene.emitters.size(); ++i) {
    const AnchoredEmitter& e = scene.emitters[i];
    if (!e.follow) continue;
    Eigen::Vector3d q;
    std::string err;
    if (!anchorPoint(e.anchor, a, true, e.emitter.position, &q, &err)) continue;
    moved.push_back({i, clampInside(q, p.domain_min, p.domain_max, 0.5 * p.voxel_size)});
  }
  return moved;
}

}  // namespace fluid
}  // namespace fiv
