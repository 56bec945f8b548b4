#include "fluid_in_video/fluid/fluid_stage.h"

#include "fluid_in_video/common/ply_io.h"
#include "fluid_in_video/fluid/fluid_solver.h"
#include "fluid_in_video/fluid/particle_surface.h"
#include "fluid_in_video/fluid/surface_shell.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace fiv {
namespace fluid {

namespace {

std::string readShape(const ParamValue& m, Shape* s) {
  const std::string type = m["shape"].kind() == ParamValue::Kind::kString ? m["shape"].asString() : "box";
  if (type == "box") {
    s->type = ShapeType::kBox;
    if (!m.vec3("min", &s->min_corner) || !m.vec3("max", &s->max_corner))
      return "box needs min: [x, y, z] and max: [x, y, z]";
  } else if (type == "sphere") {
    s->type = ShapeType::kSphere;
    if (!m.vec3("centre", &s->centre)) return "sphere needs centre: [x, y, z]";
    s->radius = m.number("radius", 0.0);
  } else if (type == "mesh") {
    s->type = ShapeType::kMesh;
    if (m["ply"].kind() != ParamValue::Kind::kString) return "mesh shape needs ply: <file>";
    std::string err;
    if (!readPly(m["ply"].asString(), &s->mesh, &err)) return "cannot read ply: " + err;
  } else {
    return "unknown shape '" + type + "' (box, sphere, mesh)";
  }
  return s->validate();
}

bool isList(const ParamValue& v) { return v.kind() == ParamValue::Kind::kList; }

}  // namespace

FluidParams presetParams(const std::string& preset, bool* ok) {
  if (ok) *ok = true;
  if (preset == "honey") return honeyPreset();
  if (preset == "smoke") return smokePreset();
  if (preset != "water" && ok) *ok = false;
  return waterPreset();
}

std::string FluidStageParams::validate() const {
  bool ok = true;
  presetParams(preset, &ok);
  if (!ok) return "preset '" + preset + "' (water, honey, smoke)";
  if (!(max_frame_sim_time >= 0)) return "max_frame_sim_time must be >= 0 (0 = off)";
  if (!(background_thickness > 0)) return "background_thickness must be > 0";
  const std::string e = live_pace.validate();
  if (!e.empty()) return e;
  return fluid.validate();
}

void describe(FluidStageParams* p, ParamList* l) {
  using R = ParamList::Range;
  const R nonneg = ParamList::atLeast(0.0);
  FluidParams& f = p->fluid;
  l->add("preset", &p->preset, {"water", "honey", "smoke"}, "starting values of every fluid parameter");
  l->addEnum<FluidKind>("kind", &f.kind, {{"liquid", FluidKind::kLiquid}, {"smoke", FluidKind::kSmoke}},
                        "liquid or smoke");
  l->add("world_frame", &p->world_frame, {}, "gravity-aligned frame (z up) of the grid");
  l->add("background_thickness", &p->background_thickness, "m", R{1e-6, 100.0},
         "an open 2.5-D background mesh is extruded this far from the camera");
  l->add("max_frame_sim_time", &p->max_frame_sim_time, "s", nonneg,
         "simulated per object mesh at most, 0 = the whole stamp gap");
  l->add("reset_on_time_jump", &p->reset_on_time_jump, "stamps jumping back > 1 s (bag loop) restart the simulation");
  l->add("emitters_enabled", &p->emitters_enabled, "emitters on/off");
  l->add("live_pace_target", &p->live_pace.target, "", nonneg,
         "wall s of stepping per simulated s at most, else a coarser grid (0 = off; live runs)");
  l->add("live_max_cell_scale", &p->live_pace.max_cell_scale, "", R{1, 8}, "the live pace's coarsest cells, x the placed voxel");
  l->add("live_pace_window", &p->live_pace.window, "s", R{1e-3, 100.0}, "simulated s per live pace measurement");
  l->add("domain_min", &f.domain_min, "m", ParamList::any(), "world box of the MAC grid, min corner");
  l->add("domain_max", &f.domain_max, "m", ParamList::any(), "world box of the MAC grid, max corner");
  l->add("voxel_size", &f.voxel_size, "m", R{1e-4, 10.0}, "cubic cells");
  l->add("gravity", &f.gravity, "m/s^2", ParamList::any(), "gravity in the world frame");
  l->add("open_top", &f.open_top, "+z face open (p = 0, fluid leaving is deleted)");
  l->add("density", &f.density, "kg/m^3", R{1e-9, 1e6}, "fluid density (reported pressure scale only)");
  l->add("cfl", &f.cfl, "cells", R{0.05, 10.0}, "max cells travelled per sub-step");
  l->add("max_substeps", &f.max_substeps, "", R{1, 1000}, "sub-steps per input frame at most");
  l->add("min_substep", &f.min_substep, "s", R{1e-9, 1.0}, "smallest sub-step");
  l->add("pressure_tolerance", &f.pressure_tolerance, "", R{1e-12, 0.1}, "relative residual of the pressure solve");
  l->add("pressure_max_iterations", &f.pressure_max_iterations, "", ParamList::atLeast(1), "pressure CG iterations");
  l->addEnum<PressureSolver>("pressure_solver", &f.pressure_solver,
                             {{"mgpcg", PressureSolver::kMultigrid}, {"icpcg", PressureSolver::kIncompleteCholesky}},
                             "multigrid-preconditioned CG (McAdams et al. 2010) or incomplete Cholesky (baseline)");
  l->add("flip_ratio", &f.flip_ratio, "", R{0.0, 1.0}, "FLIP/PIC blend (1 = FLIP, 0 = PIC)");
  l->add("viscosity", &f.viscosity, "m^2/s", R{0.0, 10.0}, "kinematic viscosity, implicit solve when > 0");
  l->add("particles_per_axis", &f.particles_per_axis, "", R{1, 4}, "n^3 particles per cell when seeding");
  l->add("seed_jitter", &f.seed_jitter, "", R{0.0, 1.0}, "of the particle spacing (0: lattice)");
  l->add("density_correction", &f.density_correction, "", R{0.0, 1.0}, "implicit density projection (0 = off)");
  l->add("density_wall_release", &f.density_wall_release, "the density projection may move particles off walls");
  l->add("volume_matched_surface", &f.volume_matched_surface, "liquid surface iso-shifted to the particles' volume");
  l->add("max_surface_shift", &f.max_surface_shift, "cells", nonneg, "cap of that shift");
  l->add("narrow_band_cells", &f.narrow_band_cells, "cells", R{0, 16},
         "narrow-band FLIP: particles within this many cells of the surface, the interior on the grid (0 = off)");
  l->add("buoyancy_density", &f.buoyancy_density, "m/s^2", R{0.0, 100.0}, "smoke: downward acceleration per unit density");
  l->add("buoyancy_temperature", &f.buoyancy_temperature, "m/s^2/K", R{0.0, 100.0}, "smoke: upward acceleration per kelvin");
  l->add("ambient_temperature", &f.ambient_temperature, "K", ParamList::any(), "smoke: ambient temperature");
  l->add("vorticity", &f.vorticity, "", R{0.0, 10.0}, "smoke: vorticity confinement epsilon");
  l->add("density_dissipation", &f.density_dissipation, "1/s", R{0.0, 100.0}, "smoke density decay rate");
  l->add("temperature_dissipation", &f.temperature_dissipation, "1/s", R{0.0, 100.0}, "smoke cooling rate");
  l->add("maccormack", &f.maccormack, "smoke: MacCormack advection of density and temperature");
  l->add("seed", &f.seed, "", ParamList::atLeast(0), "RNG seed of emitters and jitter");
}

std::string readFluidScene(const ParamValue& volumes, const ParamValue& emitters, const ParamValue& drains,
                           FluidScene* scene) {
  *scene = FluidScene();
  std::string err;
  if (!volumes.none() && !isList(volumes)) return "volumes must be a list";
  if (!emitters.none() && !isList(emitters)) return "emitters must be a list";
  if (!drains.none() && !isList(drains)) return "drains must be a list";
  for (std::size_t i = 0; i < volumes.items().size(); ++i) {
    const ParamValue& m = volumes.items()[i];
    InitialVolume v;
    err = readShape(m, &v.shape);
    if (err.empty() && m.has("velocity") && !m.vec3("velocity", &v.velocity)) err = "velocity: [x, y, z]";
    v.density = m.number("density", v.density);
    v.temperature = m.number("temperature", v.temperature);
    if (!err.empty()) return "volumes[" + std::to_string(i) + "]: " + err;
    scene->volumes.push_back(v);
  }
  for (std::size_t i = 0; i < emitters.items().size(); ++i) {
    const ParamValue& m = emitters.items()[i];
    Emitter e;
    if (m.has("position") && !m.vec3("position", &e.position)) err = "position: [x, y, z]";
    if (m.has("direction") && !m.vec3("direction", &e.direction)) err = "direction: [x, y, z]";
    e.radius = m.number("radius", e.radius);
    e.speed = m.number("speed", e.speed);
    e.rate = m.number("rate", e.rate);
    e.temperature = m.number("temperature", e.temperature);
    e.start = m.number("start", e.start);
    e.duration = m.number("duration", e.duration);
    if (err.empty()) err = e.validate();
    if (!err.empty()) return "emitters[" + std::to_string(i) + "]: " + err;
    scene->emitters.push_back(e);
  }
  for (std::size_t i = 0; i < drains.items().size(); ++i) {
    Drain d;
    err = readShape(drains.items()[i], &d.shape);
    if (!err.empty()) return "drains[" + std::to_string(i) + "]: " + err;
    scene->drains.push_back(d);
  }
  return std::string();
}

namespace {

std::string readAnchor(const ParamValue& m, Anchor* a) {
  if (!m.has("anchor")) return std::string();
  const std::string name = m["anchor"].kind() == ParamValue::Kind::kString ? m["anchor"].asString() : "";
  if (parseAnchor(name, a)) return std::string();
  return "anchor '" + m["anchor"].str() + "' (world, floor, object_top, object_centre, object_bottom)";
}

bool flag(const ParamValue& m, const std::string& key, bool def) {
  return m[key].kind() == ParamValue::Kind::kBool ? m[key].asBool() : def;
}

}  // namespace

std::string readAnchoredScene(const ParamSource& source, AnchoredScene* scene, AnchorParams* anchors) {
  *scene = AnchoredScene();
  ParamValue vol, em, dr, m;
  source.lookup("volumes", &vol);
  source.lookup("emitters", &em);
  source.lookup("drains", &dr);
  FluidScene plain;
  std::string err = readFluidScene(vol, em, dr, &plain);  // the shapes and emitters as given
  if (!err.empty()) return err;
  for (std::size_t i = 0; i < plain.volumes.size(); ++i) {
    AnchoredVolume v{Anchor::kWorld, plain.volumes[i]};
    if (!(err = readAnchor(vol.items()[i], &v.anchor)).empty()) return "volumes[" + std::to_string(i) + "]: " + err;
    scene->volumes.push_back(v);
  }
  for (std::size_t i = 0; i < plain.emitters.size(); ++i) {
    AnchoredEmitter e{Anchor::kWorld, plain.emitters[i], flag(em.items()[i], "follow", false)};
    if (!(err = readAnchor(em.items()[i], &e.anchor)).empty()) return "emitters[" + std::to_string(i) + "]: " + err;
    scene->emitters.push_back(e);
  }
  for (std::size_t i = 0; i < plain.drains.size(); ++i) {
    AnchoredDrain d{Anchor::kWorld, plain.drains[i]};
    if (!(err = readAnchor(dr.items()[i], &d.anchor)).empty()) return "drains[" + std::to_string(i) + "]: " + err;
    scene->drains.push_back(d);
  }
  if (source.lookup("domain", &m)) {
    if (m.kind() != ParamValue::Kind::kMap) return "domain must be a map";
    DomainFit& f = scene->domain;
    f.fit = flag(m, "fit", true);
    f.margin = m.number("margin", f.margin);
    f.headroom = m.number("headroom", f.headroom);
    f.max_cells = static_cast<long>(m.number("max_cells", double(f.max_cells)));
    f.object_cells = static_cast<int>(m.number("object_cells", double(f.object_cells)));
    f.clip_to_background = flag(m, "clip_to_background", f.clip_to_background);
  }
  if (source.lookup("pool", &m)) {
    if (m.kind() != ParamValue::Kind::kMap) return "pool must be a map";
    PoolSpec& pool = scene->pool;
    pool.enabled = true;
    if (m.has("anchor") && !(m["anchor"].kind() == ParamValue::Kind::kString && m["anchor"].asString() == "floor"))
      return "pool: anchor must be floor";
    pool.depth = m.number("depth", pool.depth);
    const std::string around = m["around"].kind() == ParamValue::Kind::kString ? m["around"].asString() : "object_path";
    if (around != "object_path" && around != "background") return "pool: around must be object_path or background";
    pool.around_background = around == "background";
    if (m.has("velocity") && !m.vec3("velocity", &pool.velocity)) return "pool: velocity: [x, y, z]";
  }
  if (source.lookup("path_horizon", &m)) {
    if (!m.isNumber()) return "path_horizon: expected a number, got " + m.str();
    anchors->path_horizon = m.asDouble();
  }
  if (source.lookup("anchor_frames", &m)) {
    if (m.kind() != ParamValue::Kind::kInt) return "anchor_frames: expected an integer, got " + m.str();
    anchors->min_object_frames = static_cast<int>(m.asInt());
  }
  err = scene->validate();
  if (err.empty()) err = anchors->validate();
  return err;
}

std::string loadFluidStageParams(const ParamSource& source, FluidStageParams* p) {
  ParamValue v;
  if (source.lookup("preset", &v)) {
    if (v.kind() != ParamValue::Kind::kString) return "preset: expected a string, got " + v.str();
    p->preset = v.asString();
  }
  bool ok = true;
  p->fluid = presetParams(p->preset, &ok);
  if (!ok) return "preset: '" + p->preset + "' is not one of water, honey, smoke";
  ParamList list;
  describe(p, &list);
  std::string err = list.load(source);
  if (!err.empty()) return err;
  err = readAnchoredScene(source, &p->anchored, &p->anchors);
  if (!err.empty()) return err;
  if (p->anchored.anchored()) {
    p->scene = FluidScene();
  } else {
    ParamValue vol, em, dr;
    source.lookup("volumes", &vol);
    source.lookup("emitters", &em);
    source.lookup("drains", &dr);
    err = readFluidScene(vol, em, dr, &p->scene);
    if (!err.empty()) return err;
    p->anchored = AnchoredScene();
  }
  return p->validate();
}

FluidStage::FluidStage(const FluidStageParams& params) : params_(params) { build(); }

FluidStage::~FluidStage() = default;

bool FluidStage::build() {
  error_ = params_.validate();
  if (error_.empty()) error_ = params_.anchored.validate();
  solver_.reset();
  have_start_ = false;
  object_in_view_ = said_nothing_in_view_ = false;
  waiting_.clear();
  pace_sim_ = 0.0;
  pace_wall_ = PaceWall();
  pace_states_ = 0;
  // A scene in world coordinates is placed as given, now; an anchored one when the footage has
  // shown its anchors (place()).
  AnchoredScene scene = params_.anchored;
  if (!scene.anchored()) {
    for (const InitialVolume& v : params_.scene.volumes) scene.volumes.push_back({Anchor::kWorld, v});
    for (const Emitter& e : params_.scene.emitters) scene.emitters.push_back({Anchor::kWorld, e, false});
    for (const Drain& d : params_.scene.drains) scene.drains.push_back({Anchor::kWorld, d});
  }
  placement_ = ScenePlacement(scene, params_.anchors);
  if (background_ && !background_->mesh.empty()) placement_.setBackground(background_->mesh, world_from_background_);
  if (!error_.empty()) return false;
  if (!scene.anchored()) error_ = buildSolver();
  return error_.empty();
}

std::string FluidStage::buildSolver() {
  std::string err = placement_.place(params_.fluid);
  if (!err.empty()) return err;
  ResolvedScene scene = placement_.resolved();
  FluidParams grid = scene.params;
  grid.voxel_size *= cell_scale_;  // the same domain and scene, coarser cells (live_pace)
  if (cell_scale_ > 1) {
    // A box up to the placed grid's max corner (the pool) goes to the coarser grid's, up to a
    // coarse cell further: the strip between them would start dry along those walls.
    const FluidParams& placed = scene.params;
    const Eigen::Vector3d placed_max = placed.gridMax(), grid_max = grid.gridMax();
    for (InitialVolume& v : scene.volumes)
      for (int a = 0; a < 3 && v.shape.type == ShapeType::kBox; ++a)
        if (v.shape.max_corner[a] >= placed_max[a] - 1e-9) v.shape.max_corner[a] = grid_max[a];
  }
  auto solver = std::make_unique<FluidSolver>(grid);
  if (!solver->ok()) return solver->error();
  err = addScene(scene, solver.get());
  if (!err.empty()) return err;
  solver_ = std::move(solver);
  solver_->setEmittersEnabled(params_.emitters_enabled);
  if (!static_surface_.empty()) setStaticSolid();
  if (!edits_.empty()) applyEdits(edits_);  // the edits outlive a bag loop
  return std::string();
}

// Anchors from this frame; the solver once they are all there. False: no solver yet (the
// outputs stay empty).
bool FluidStage::place(const FluidInput& in, FluidOutput* out) {
  if (in.error.empty()) {
    Mesh mesh = in.object;
    transformMesh(in.world_from_object.rotation().cast<float>(), in.world_from_object.translation().cast<float>(),
                  &mesh);
    placement_.addObject(mesh, in.stamp);
  }
  std::string why = placement_.waitingFor();
  if (why.empty()) {
    why = buildSolver();
    if (why.empty()) {
      const ResolvedScene& r = placement_.resolved();
      out->info(r.summary + "; anchors: " + placement_.anchors().describe());
      for (const std::string& n : r.notes) out->warn("scene placement: " + n);
      return true;
    }
    why = "the scene cannot be placed: " + why;
    if (why != waiting_) out->error(why);
  } else {
    why = "no fluid yet: the scene waits for " + why;
    if (why != waiting_) out->info(why);
  }
  waiting_ = why;
  return false;
}

void FluidStage::reset() { build(); }

std::string FluidStage::updateParams(const FluidStageParams& params) {
  FluidStageParams next = params_;
  FluidParams f = params_.fluid;
  const FluidParams& g = params.fluid;
  f.viscosity = g.viscosity;
  f.flip_ratio = g.flip_ratio;
  f.buoyancy_density = g.buoyancy_density;
  f.buoyancy_temperature = g.buoyancy_temperature;
  f.vorticity = g.vorticity;
  f.density_dissipation = g.density_dissipation;
  f.temperature_dissipation = g.temperature_dissipation;
  f.cfl = g.cfl;
  f.max_substeps = g.max_substeps;
  f.pressure_tolerance = g.pressure_tolerance;
  next.fluid = f;
  next.emitters_enabled = params.emitters_enabled;
  next.max_frame_sim_time = params.max_frame_sim_time;
  const std::string e = !ok() ? error_ : solver_ ? solver_->updateParams(f) : f.validate();
  if (!e.empty()) return e;
  params_ = next;
  if (solver_) solver_->setEmittersEnabled(params_.emitters_enabled);
  return std::string();
}

std::string FluidStage::applyEdits(const std::vector<EmitterEdit>& edits) {
  std::string errors;
  for (const EmitterEdit& ed : edits) {
    std::string e = solver_->moveEmitter(static_cast<std::size_t>(ed.index), ed.position, ed.direction);
    if (e.empty()) e = solver_->setEmitterEnabled(static_cast<std::size_t>(ed.index), ed.enabled);
    if (!e.empty()) errors += (errors.empty() ? "" : "; ") + ("emitter " + std::to_string(ed.index) + ": " + e);
  }
  return errors;
}

std::string FluidStage::editEmitters(const std::vector<EmitterEdit>& edits) {
  if (!ok()) return error_;
  const std::size_t n = emitterCount();
  for (const EmitterEdit& ed : edits) {
    if (ed.index < 0 || static_cast<std::size_t>(ed.index) >= n)
      return "emitter " + std::to_string(ed.index) + " but the scene has " + std::to_string(n) + " emitters";
    if (!ed.position.allFinite() || !ed.direction.allFinite() || !(ed.direction.norm() > 1e-9))
      return "non-finite or zero pose of emitter " + std::to_string(ed.index);
  }
  // Kept per emitter: the newest edit of each.
  for (const EmitterEdit& ed : edits) {
    bool replaced = false;
    for (EmitterEdit& old : edits_)
      if (old.index == ed.index) old = ed, replaced = true;
    if (!replaced) edits_.push_back(ed);
  }
  return solver_ ? applyEdits(edits) : std::string();  // applied when the scene is placed
}

void FluidStage::applyBackground(const FluidInput& in, FluidOutput* out) {
  if (!in.background || in.background == background_) return;
  background_ = in.background;
  static_surface_ = in.background->mesh;
  // The stereo stage's background is a 2.5-D surface in the camera frame: extruded into a solid.
  static_open_ = !static_surface_.empty() && !analyzeTopology(static_surface_).closed();
  if (static_open_)
    out->info(formatNote("open background mesh extruded %.2f m away from the camera", params_.background_thickness));
  const Eigen::Isometry3d& T = in.world_from_background;
  world_from_background_ = T;
  if (!static_surface_.empty()) {
    const std::string why = placement_.setBackground(static_surface_, T);
    if (!why.empty() && placement_.scene().anchored()) out->warn("scene placement: " + why);
  }
  if (!solver_) return;  // applied when the scene is placed
  std::size_t triangles = 0;
  const std::string e = setStaticSolid(&triangles);
  if (!e.empty()) {
    out->error("background mesh ignored (no static solid but the domain walls): " + e);
    return;
  }
  out->info("static solid from the background mesh (" + std::to_string(triangles) + " triangles)");
}

std::string FluidStage::setStaticSolid(std::size_t* triangles) {
  Mesh mesh;
  if (static_open_) mesh = extrudeNearGrid(static_surface_, params_.background_thickness, world_from_background_, solver_->grid());
  if (mesh.empty()) {  // closed, or nowhere near the grid (the solver says why)
    mesh = static_open_ ? extrudeAwayFromCamera(static_surface_, params_.background_thickness) : static_surface_;
    transformMesh(world_from_background_.rotation().cast<float>(), world_from_background_.translation().cast<float>(),
                  &mesh);
  }
  if (triangles) *triangles = mesh.numTriangles();
  const std::string e = solver_->setStaticSolid(mesh);
  if (!e.empty()) static_surface_ = Mesh();
  return e;
}

void FluidStage::fillOutputs(const FluidInput& in, FluidOutput* out) const {
  out->sim_time = last_t_;
  out->world_from_object = world_from_object_;
  out->have_object_pose = have_object_pose_;
  if (!solver_) return;
  if (params_.fluid.kind != FluidKind::kLiquid) {
    if (in.want_volume) out->volume = solver_->smokeDensity();
    return;
  }
  if (!in.want_volume && !in.want_surface) return;
  // The liquid the compositor renders: the particles' surface (particle_surface.h).
  // Its voxel and drops at most half a simulation cell (the particles' spacing), so that a scene
  // with finer cells (domain object_cells) keeps its kernels resolved; the default cell gives 2 cm.
  // A coarser live grid (live_pace) coarsens the surface with it: its splat and SDF cost per voxel.
  ParticleSurfaceParams sp;
  sp.voxel_size = std::min(sp.voxel_size * cell_scale_, 0.5 * solver_->params().voxel_size);
  sp.droplet_radius = std::min(sp.droplet_radius * cell_scale_, sp.voxel_size);
  std::string e;
  VoxelGrid liquid = liquidSurfaceLevelSet(*solver_, sp, &e);
  if (!e.empty()) {
    out->error("particle surface failed, the solver's level set instead: " + e, true);
    liquid = solver_->liquidLevelSet();
  }
  if (in.want_surface) out->surface = levelSetSurface(liquid);
  if (in.want_volume) out->volume = std::move(liquid);
}

std::string FluidStage::summary() const {
  const char* kind = params_.fluid.kind == FluidKind::kLiquid ? "liquid" : "smoke";
  char line[320];
  if (solver_) {
    const auto& g = solver_->grid();
    std::snprintf(line, sizeof(line), "%s %s, grid %dx%dx%d of %.3f m in %s, %zu particles, %zu emitters",
                  params_.preset.c_str(), kind, g.n.x(), g.n.y(), g.n.z(), g.dx, params_.world_frame.c_str(),
                  solver_->particleCount(), emitterCount());
  } else {
    std::snprintf(line, sizeof(line), "%s %s, scene placed in the footage at the %d-th object mesh (the background's "
                  "floor and extent, the object's box and path)", params_.preset.c_str(), kind,
                  params_.anchors.min_object_frames);
  }
  return line;
}

VoxelGrid FluidStage::emptyVolume() const {
  VoxelGrid g;
  g.voxel_size = static_cast<float>(params_.fluid.voxel_size);
  g.quantity = params_.fluid.kind == FluidKind::kLiquid ? "level_set" : "density";
  return g;
}

std::string FluidStage::writeFrame(const std::string& base) const {
  if (!solver_) return "no simulation yet";
  std::string e = solver_->writeVdb(base + ".vdb");
  if (e.empty() && params_.fluid.kind == FluidKind::kLiquid && !writePly(base + ".ply", solver_->liquidSurface(), false, &e))
    e = base + ".ply: " + e;
  return e;
}

Mesh surfaceInObjectFrame(const FluidOutput& out) {
  Mesh surface = out.surface;
  const Eigen::Isometry3d T = out.world_from_object.inverse();
  transformMesh(T.rotation().cast<float>(), T.translation().cast<float>(), &surface);
  return surface;
}

void FluidStage::measurePace(double sim, const PaceWall& wall, FluidOutput* out) {
  pace_sim_ += sim;
  pace_wall_.step += wall.step;
  pace_wall_.solid += wall.solid;
  pace_wall_.outputs += wall.outputs;
  pace_wall_.total += wall.total;
  ++pace_states_;
  const LivePaceParams& lp = params_.live_pace;
  if (pace_sim_ < lp.window) return;
  const double pace = pace_wall_.step / pace_sim_, n = pace_states_;
  const PaceWall w = pace_wall_;
  const double sim_s = pace_sim_;
  pace_sim_ = 0.0;
  pace_wall_ = PaceWall();
  pace_states_ = 0;
  const int scale = chooseCellScale(pace, cell_scale_, lp);
  const double dx = solver_->params().voxel_size;
  std::string figures = formatNote("live pace: the steps took %.2f s of wall time per simulated second over %.2f s", pace,
                                   sim_s) +
                        formatNote(" in %.0f states (target %.2f); other work per state %.3f s", n, lp.target,
                                   (w.total - w.step) / n) +
                        formatNote(" (the object's solid %.3f s, the outputs %.3f s)", w.solid / n, w.outputs / n);
  if (scale == cell_scale_) {
    if (!pace_said_) out->info(figures + formatNote(": cells of %.3f m kept", dx));
    pace_said_ = true;
    return;
  }
  const int was = cell_scale_;
  cell_scale_ = scale;
  const std::string why = buildSolver();  // the old solver stays when the coarser one is refused
  if (!why.empty()) {
    cell_scale_ = was;
    out->warn(figures + formatNote(": cells %.0f times the placed voxel refused (", double(scale)) + why + "); kept");
    return;
  }
  have_start_ = false;  // the next object mesh is the new simulation's time 0
  pace_said_ = false;   // the new grid's first measurement is said too
  out->info(figures + formatNote(": cells %.3f -> %.3f m (%.0f times the placed voxel), the simulation restarts", dx,
                                 solver_->params().voxel_size, double(scale)));
}

FluidOutput FluidStage::process(const FluidInput& in) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point started = Clock::now();
  const auto seconds = [](Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); };
  PaceWall wall;
  FluidOutput out;
  if (!ok()) {
    out.drop("invalid fluid parameters or scene: " + error_);
    return out;
  }
  applyBackground(in, &out);
  const double stamp = in.stamp;
  if (have_start_ && stamp <= last_stamp_) {
    if (params_.reset_on_time_jump && stamp + 1.0 < last_stamp_) {
      out.warn(formatNote("object mesh stamps jumped back %.3f s -> %.3f s: restarting the simulation", last_stamp_, stamp));
      build();
      if (!ok()) {
        out.drop("the restarted scene cannot be built: " + error_);
        return out;
      }
    } else {
      out.drop(formatNote("object mesh stamp %.6f does not increase (last %.6f): the last state again", stamp, last_stamp_));
      fillOutputs(in, &out);
      return out;
    }
  }
  bool anchors_added = false;
  if (!solver_) {
    if (!place(in, &out)) {
      fillOutputs(in, &out);
      return out;
    }
    anchors_added = true;
  }
  if (!have_start_) {
    start_ = stamp;
    have_start_ = true;
    last_t_ = 0.0;
  } else if (params_.max_frame_sim_time > 0 && (stamp - start_) - last_t_ > params_.max_frame_sim_time) {
    // Pairs were dropped upstream (live). Simulating the whole gap would take longer than the
    // gap itself on a slow machine, so the next gap would be longer still; instead this frame
    // advances the fluid by max_frame_sim_time (the fluid runs slower than the video).
    const double gap = (stamp - start_) - last_t_;
    start_ += gap - params_.max_frame_sim_time;
    out.warn(formatNote("%.3f s since the last object mesh: simulating %.3f s of it (max_frame_sim_time)", gap,
                 params_.max_frame_sim_time),
             true);
  }
  const double t = stamp - start_;
  last_t_ = t;
  std::string err = in.error;
  if (err.empty() && in.object.empty()) {
    // An empty mesh is completion's "nothing in view" (the background frames) or its drop, which it
    // logs itself: not a fault of this stage; said once each time the object goes.
    if (object_in_view_ || !said_nothing_in_view_)
      out.info(formatNote("no object mesh at %.3f s: the last solid, if any, is kept", stamp));
    object_in_view_ = false;
    said_nothing_in_view_ = true;
  } else if (err.empty()) {
    object_in_view_ = true;
    world_from_object_ = in.world_from_object;
    have_object_pose_ = true;
    Mesh mesh = in.object;
    transformMesh(in.world_from_object.rotation().cast<float>(), in.world_from_object.translation().cast<float>(),
                  &mesh);
    if (!anchors_added) placement_.addObject(mesh, stamp);
    for (const FollowedEmitter& f : placement_.follow())
      solver_->moveEmitter(f.index, f.position, solver_->emitters()[f.index].direction);
    const Clock::time_point solid = Clock::now();
    err = solver_->addMovingSolidKeyframe(mesh, t);
    wall.solid = seconds(solid);
  }
  std::string rejected;
  if (!err.empty()) {
    ++bad_meshes_;
    // The drop reason only: a front end logs it (throttled per cause), a second note would say it twice.
    rejected = formatNote("object mesh at %.3f s rejected (%.0f so far), keeping the last valid solid: ", stamp, bad_meshes_) + err;
  }
  const double sim_before = solver_->time();
  const Clock::time_point stepping = Clock::now();
  const StepReport r = solver_->advanceTo(t);
  wall.step = seconds(stepping);
  out.substeps = r.substeps;
  out.converged = r.converged;
  if (!r.converged)
    out.warn("pressure solve did not converge within " + std::to_string(params_.fluid.pressure_max_iterations) +
                 " iterations",
             true);
  char buf[200];
  std::snprintf(buf, sizeof(buf), "t=%.3f s, %d sub-steps (dt %.4f..%.4f s), %d pressure iterations max, %zu particles",
                t, r.substeps, r.dt_min, r.dt_max, r.pressure_iterations_max, r.particles);
  out.debug(buf);
  last_stamp_ = stamp;
  const Clock::time_point outputs = Clock::now();
  fillOutputs(in, &out);
  wall.outputs = seconds(outputs);
  if (!rejected.empty()) out.drop(rejected);
  if (params_.live_pace.enabled() && t > sim_before) {
    wall.total = seconds(started);
    measurePace(t - sim_before, wall, &out);
  }
  return out;
}

}  // namespace fluid
}  // namespace fiv
