// Synthetic binocular scenes by analytic ray casting (one ray per sample, no OpenGL).
//
// Every solid is an ellipsoid or a box with a rigid pose in a gravity-aligned world (z up).
// Foreground parts hang off each other through joints whose motions are sums of linear and
// sinusoidal terms, so poses AND their time derivatives are exact: velocities are analytic,
// flows come from moving the very surface point (in the part's local frame) to t + dt.
// Lighting: a directional light or a point light (a lamp) with shadow rays; each colour
// sample of a pixel aims its shadow ray at its own point of the lamp's square emitter, so
// shadow edges get a penumbra.
#include "fluid_in_video/synthetic/scene.h"

#include "fluid_in_video/common/primitives.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace fiv {
namespace synthetic {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Rigid pose of a part's shape frame in the world, and its time derivative (per second).
struct Pose {
  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  Matrix3d dR = Matrix3d::Zero();
  Vector3d dt = Vector3d::Zero();
  Vector3d apply(const Vector3d& q) const { return R * q + t; }
  Vector3d velocity(const Vector3d& q) const { return dR * q + dt; }
};

Pose compose(const Pose& a, const Pose& b) {
  Pose c;
  c.R = a.R * b.R;
  c.t = a.R * b.t + a.t;
  c.dR = a.dR * b.R + a.R * b.dR;
  c.dt = a.dR * b.t + a.R * b.dt + a.dt;
  return c;
}

Matrix3d skew(const Vector3d& v) {
  Matrix3d k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return k;
}

Matrix3d rotation(const Vector3d& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

// value(tau) = c0 + rate * tau + amp * sin(freq * tau + phase), tau in (scaled) seconds.
struct Wave {
  double c0 = 0, rate = 0, amp = 0, freq = 0, phase = 0;
  double at(double tau) const { return c0 + rate * tau + amp * std::sin(freq * tau + phase); }
  double derivative(double tau) const { return rate + amp * freq * std::cos(freq * tau + phase); }
};

Wave linear(double rate) { Wave w; w.rate = rate; return w; }
Wave sine(double amp, double freq, double phase = 0.0, double c0 = 0.0) {
  Wave w; w.amp = amp; w.freq = freq; w.phase = phase; w.c0 = c0; return w;
}

// A joint in its parent's shape frame (world when parent < 0):
//   local = Translate(pos0 + dir_a*wave_a + dir_b*wave_b) * Rot(axis1, angle1) * Rot(axis2, angle2) * Translate(offset)
struct Joint {
  int parent = -1;
  Vector3d pos0 = Vector3d::Zero();
  Vector3d dir_a = Vector3d::UnitX(), dir_b = Vector3d::UnitZ();
  Wave wave_a, wave_b;
  Vector3d axis1 = Vector3d::UnitZ(), axis2 = Vector3d::UnitX();
  Wave angle1, angle2;
  Vector3d offset = Vector3d::Zero();
};

struct Texture {
  Vector3d colour_a, colour_b, colour_c;  // albedo 0..1
  double cell = 0.06;                     // checker cell (m)
  double noise_scale = 0.035;             // value-noise lattice spacing (m)
  double checker_weight = 0.45;           // how much the checker pulls toward colour_c
  double fine_weight = 0.4;               // amplitude of the fine brightness noise
  std::uint64_t seed = 0;
};

enum class Shape { kEllipsoid, kBox };

struct Part {
  std::string name;
  Shape shape = Shape::kEllipsoid;
  Vector3d half = Vector3d::Ones();  // radii or half extents (m)
  Joint joint;
  Texture texture;
  bool object = false;  // foreground (moves, in the mask and the object mesh)
  bool casts_shadow = true;  // false for the lamp's own post and shade (they hold the light)
};

// Camera, light and defaults of a scene (world frame).
struct Layout {
  Vector3d camera_position = Vector3d(0, 0, 1.42);
  double pitch_deg = 17.0;  // down from horizontal
  double yaw_deg = 0.0;     // about world z, counter-clockwise seen from above (0 = looking along +y)
  double roll_deg = 0.0;    // about the optical axis, clockwise in the image
  bool point_light = false;
  Vector3d light_direction = Vector3d(-0.35, -0.55, 0.76);  // directional: towards the light
  Vector3d light_position = Vector3d::Zero();               // point light
  double light_radius = 0.0;                                // m, half side of the square emitter
  double light_reference_distance = 1.0;                    // m
  Vector3d light_colour = Vector3d::Ones(), ambient_colour = Vector3d::Ones();
  double ambient = 0.65;
  double flicker = 0.0;
  bool shadows = false;
};

struct Hit {
  double lambda = kInf;  // distance along the unit ray
  int part = -1;
  Vector3d q;            // local (shape frame) point
  Vector3d normal;       // world
};

// ------------------------------------------------------------------------------------------
// Procedural solid texture: hashed value noise on an integer lattice, smooth interpolation.
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double latticeValue(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t h = mix64(seed ^ mix64(static_cast<std::uint64_t>(i) * 0x8DA6B343ull ^
                                       static_cast<std::uint64_t>(j) * 0xD8163841ull ^
                                       static_cast<std::uint64_t>(k) * 0xCB1AB31Full));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double valueNoise(const Vector3d& p, std::uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy), k = static_cast<std::int64_t>(fz);
  auto smooth = [](double a) { return a * a * (3.0 - 2.0 * a); };
  const double u = smooth(p.x() - fx), v = smooth(p.y() - fy), w = smooth(p.z() - fz);
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = latticeValue(i + a, j + b, k + d, seed);
  auto lerp = [](double x0, double x1, double s) { return x0 + (x1 - x0) * s; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], u), x10 = lerp(c[0][1][0], c[1][1][0], u);
  const double x01 = lerp(c[0][0][1], c[1][0][1], u), x11 = lerp(c[0][1][1], c[1][1][1], u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

Vector3d albedo(const Texture& tex, const Vector3d& q) {
  const Vector3d p = q / tex.noise_scale;
  const double n = 0.6 * valueNoise(p, tex.seed) + 0.4 * valueNoise(2.03 * p + Vector3d(5.1, 1.7, 9.3), tex.seed + 1);
  const double fine = valueNoise(3.7 * p + Vector3d(2.2, 7.9, 4.4), tex.seed + 2);
  const long parity = static_cast<long>(std::floor(q.x() / tex.cell)) + static_cast<long>(std::floor(q.y() / tex.cell)) +
                      static_cast<long>(std::floor(q.z() / tex.cell));
  const double s = std::min(1.0, std::max(0.0, 1.6 * (n - 0.5) + 0.5));
  Vector3d a = (1.0 - s) * tex.colour_a + s * tex.colour_b;
  if (parity & 1) a = (1.0 - tex.checker_weight) * a + tex.checker_weight * tex.colour_c;
  return a * (1.0 + tex.fine_weight * (fine - 0.5));
}

// ------------------------------------------------------------------------------------------
bool intersect(const Part& part, const Pose& pose, const Vector3d& o, const Vector3d& d, Hit* hit) {
  const Vector3d ol = pose.R.transpose() * (o - pose.t);
  const Vector3d dl = pose.R.transpose() * d;
  constexpr double kEps = 1e-9;
  double lambda = kInf;
  Vector3d nl;
  if (part.shape == Shape::kEllipsoid) {
    const Vector3d s = ol.cwiseQuotient(part.half), e = dl.cwiseQuotient(part.half);
    const double a = e.dot(e), b = 2.0 * s.dot(e), c = s.dot(s) - 1.0;
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) return false;
    const double sq = std::sqrt(disc);
    // Numerically stable roots.
    const double qq = -0.5 * (b + (b >= 0 ? sq : -sq));
    double r0 = qq / a, r1 = (qq != 0.0) ? c / qq : r0;
    if (r0 > r1) std::swap(r0, r1);
    lambda = r0 > kEps ? r0 : (r1 > kEps ? r1 : kInf);
    if (!std::isfinite(lambda) || lambda >= hit->lambda) return false;
    const Vector3d q = ol + lambda * dl;
    nl = q.cwiseQuotient(part.half.cwiseProduct(part.half)).normalized();
    hit->q = q;
  } else {
    double tmin = -kInf, tmax = kInf;
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(dl[k]) < 1e-15) {
        if (ol[k] < -part.half[k] || ol[k] > part.half[k]) return false;
        continue;
      }
      double t1 = (-part.half[k] - ol[k]) / dl[k], t2 = (part.half[k] - ol[k]) / dl[k];
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > tmin) { tmin = t1; axis = k; }
      tmax = std::min(tmax, t2);
    }
    if (tmax < tmin || tmin <= kEps || axis < 0) return false;  // no hit, or the origin is inside
    lambda = tmin;
    if (lambda >= hit->lambda) return false;
    nl = Vector3d::Zero();
    nl[axis] = dl[axis] > 0 ? -1.0 : 1.0;
    hit->q = ol + lambda * dl;
  }
  hit->lambda = lambda;
  hit->normal = pose.R * nl;
  return true;
}

// ------------------------------------------------------------------------------------------
// Scene definitions. World: z up, floor z = 0, the camera looks along +y, slightly down.
Texture makeTexture(Vector3d a, Vector3d b, Vector3d c, double cell, double noise, std::uint64_t seed,
                    double checker_weight = 0.45, double fine_weight = 0.4) {
  Texture t;
  t.fine_weight = fine_weight;
  t.colour_a = a; t.colour_b = b; t.colour_c = c;
  t.cell = cell; t.noise_scale = noise; t.seed = seed; t.checker_weight = checker_weight;
  return t;
}

Part staticBox(const std::string& name, const Vector3d& lo, const Vector3d& hi, const Texture& tex) {
  Part p;
  p.name = name;
  p.shape = Shape::kBox;
  p.half = 0.5 * (hi - lo);
  p.joint.pos0 = 0.5 * (hi + lo);
  p.texture = tex;
  return p;
}

void addBackground(std::vector<Part>* parts) {
  parts->push_back(staticBox("floor", Vector3d(-5, -1, -0.2), Vector3d(5, 4.0, 0.0),
                             makeTexture({0.42, 0.40, 0.38}, {0.62, 0.58, 0.52}, {0.30, 0.30, 0.34}, 0.25, 0.09, 101, 0.5, 0.2)));
  parts->push_back(staticBox("wall", Vector3d(-5, 4.0, -0.2), Vector3d(5, 4.2, 3.5),
                             makeTexture({0.70, 0.66, 0.55}, {0.45, 0.58, 0.60}, {0.60, 0.62, 0.66}, 0.30, 0.12, 202, 0.3, 0.15)));
  parts->push_back(staticBox("box", Vector3d(-1.10, 2.70, 0.0), Vector3d(-0.58, 3.22, 0.52),
                             makeTexture({0.80, 0.50, 0.20}, {0.45, 0.30, 0.55}, {0.85, 0.80, 0.70}, 0.09, 0.04, 303)));
}

// Walker: torso (root, walks along +x past the camera), head, two arms, two legs. `at` is the
// torso's floor position at motion time 0, `s` the figure scale, `heading` its turn (rad).
void addWalker(std::vector<Part>* parts, const Vector3d& at = Vector3d(0.0, 2.0, 0.0), double s = 0.92,
               double heading = -0.8, double pace = 0.30) {
  const double gait = 2.0 * kPi * 0.6;  // rad/s
  const double hip_z = 0.69 * s + 0.03;
  const int base = static_cast<int>(parts->size());
  Part torso;
  torso.name = "torso";
  torso.object = true;
  torso.half = s * Vector3d(0.13, 0.20, 0.30);
  torso.joint.pos0 = Vector3d(at.x(), at.y(), hip_z);
  torso.joint.dir_a = Vector3d::UnitX();
  torso.joint.wave_a = linear(pace);
  torso.joint.dir_b = Vector3d::UnitZ();
  torso.joint.wave_b = sine(0.012, 2.0 * gait, 0.5 * kPi);
  torso.joint.axis1 = Vector3d::UnitZ();
  torso.joint.angle1 = sine(0.12, gait, 0.0, heading);  // walker: turned 46 deg towards the camera
  torso.joint.axis2 = Vector3d::UnitX();
  torso.joint.angle2 = sine(0.04, gait, 0.3);  // side sway
  torso.joint.offset = Vector3d(0, 0, 0.30 * s);
  torso.texture = makeTexture({0.15, 0.30, 0.80}, {0.95, 0.85, 0.20}, {0.10, 0.10, 0.35}, 0.06, 0.035, 11);
  parts->push_back(torso);

  Part head;
  head.name = "head";
  head.object = true;
  head.half = s * Vector3d(0.10, 0.09, 0.12);
  head.joint.parent = base;
  head.joint.pos0 = Vector3d(0, 0, 0.32 * s);
  head.joint.axis1 = Vector3d::UnitZ();
  head.joint.angle1 = sine(0.30, 0.5 * gait, 1.0);
  head.joint.axis2 = Vector3d::UnitY();
  head.joint.angle2 = sine(0.10, 2.0 * gait);
  head.joint.offset = Vector3d(0, 0, 0.12 * s);
  head.texture = makeTexture({0.90, 0.65, 0.50}, {0.55, 0.30, 0.15}, {0.95, 0.90, 0.85}, 0.04, 0.025, 12);
  parts->push_back(head);

  for (int side = 0; side < 2; ++side) {
    const double sy = side == 0 ? -1.0 : 1.0;  // -y: the arm nearer the camera
    const double phase = side == 0 ? 0.0 : kPi;
    Part arm;
    arm.name = side == 0 ? "arm_near" : "arm_far";
    arm.object = true;
    arm.half = s * Vector3d(0.06, 0.06, 0.28);
    arm.joint.parent = base;
    arm.joint.pos0 = s * Vector3d(0, sy * 0.26, 0.22);
    arm.joint.axis1 = Vector3d::UnitY();
    arm.joint.angle1 = sine(0.30, gait, phase);
    arm.joint.axis2 = Vector3d::UnitX();
    arm.joint.angle2 = sine(0.0, 0.0, 0.0, sy * 0.10);  // arms held slightly out
    arm.joint.offset = Vector3d(0, 0, -0.26 * s);
    arm.texture = makeTexture({0.85, 0.15, 0.15}, {0.95, 0.95, 0.90}, {0.35, 0.05, 0.10}, 0.05, 0.03, 20 + side);
    parts->push_back(arm);

    Part leg;
    leg.name = side == 0 ? "leg_near" : "leg_far";
    leg.object = true;
    leg.half = s * Vector3d(0.075, 0.075, 0.35);
    leg.joint.parent = base;
    leg.joint.pos0 = s * Vector3d(0, sy * 0.095, -0.28);
    leg.joint.axis1 = Vector3d::UnitY();
    leg.joint.angle1 = sine(0.28, gait, phase + kPi);
    leg.joint.offset = Vector3d(0, 0, -0.34 * s);
    leg.texture = makeTexture({0.10, 0.55, 0.25}, {0.80, 0.90, 0.40}, {0.05, 0.20, 0.10}, 0.05, 0.03, 30 + side);
    parts->push_back(leg);
  }
}

// Two separate bodies: a slowly drifting, turning crate and a faster spinning ball that
// passes in front of it.
// `k` scales sizes, positions and speeds about the world origin, `shift` moves both.
void addTwoObjects(std::vector<Part>* parts, double k = 1.0, const Vector3d& shift = Vector3d::Zero()) {
  Part crate;
  crate.name = "crate";
  crate.object = true;
  crate.shape = Shape::kBox;
  crate.half = k * Vector3d(0.27, 0.27, 0.27);
  crate.joint.pos0 = k * Vector3d(-0.28, 2.35, 0.56) + shift;
  crate.joint.dir_a = Vector3d::UnitX();
  crate.joint.wave_a = linear(k * 0.12);
  crate.joint.dir_b = Vector3d::UnitZ();
  crate.joint.wave_b = sine(k * 0.03, 2.0 * kPi * 0.5);
  crate.joint.axis1 = Vector3d::UnitZ();
  crate.joint.angle1 = linear(0.55);
  crate.joint.angle1.c0 = 0.5;
  crate.joint.axis2 = Vector3d::UnitX();
  crate.joint.angle2 = sine(0.0, 0.0, 0.0, 0.35);  // tilted: the top face is visible
  crate.texture = makeTexture({0.20, 0.35, 0.85}, {0.90, 0.90, 0.25}, {0.15, 0.12, 0.30}, 0.06, 0.035, 41);
  parts->push_back(crate);

  Part ball;
  ball.name = "ball";
  ball.object = true;
  ball.half = k * Vector3d(0.25, 0.25, 0.23);
  ball.joint.pos0 = k * Vector3d(0.15, 1.6, 0.72) + shift;
  ball.joint.dir_a = Vector3d(-1.0, 0.0, 0.0);  // parallel to the image plane: never reaches the crate
  ball.joint.wave_a = linear(k * 0.55);
  ball.joint.dir_b = Vector3d::UnitZ();
  ball.joint.wave_b = sine(k * 0.08, 2.0 * kPi * 0.7);
  ball.joint.axis1 = Vector3d::UnitY();
  ball.joint.angle1 = linear(2.2);
  ball.joint.axis2 = Vector3d::UnitZ();
  ball.joint.angle2 = linear(1.0);
  ball.texture = makeTexture({0.85, 0.15, 0.20}, {0.95, 0.95, 0.92}, {0.20, 0.55, 0.20}, 0.05, 0.03, 42);
  parts->push_back(ball);
}

// A room of the lamp scenes: floor, back wall at y = back, a side wall at x = side (its inner
// face), a box on the floor and a standing lamp (post and shade; they hold the light, so they
// cast no shadow). Sizes in metres; textures differ from the first samples' background.
struct RoomSpec {
  double back = 4.0, side = -2.2, height = 3.5;
  Vector3d box_lo, box_hi;
  Vector3d lamp_foot;      // floor point under the lamp
  double lamp_height = 1.8;
  std::uint64_t seed = 500;
};

void addRoom(std::vector<Part>* parts, const RoomSpec& r) {
  const double far = 12.0;  // the floor and walls reach beyond every view
  const double side_out = r.side < 0 ? r.side - 0.2 : r.side + 0.2;
  parts->push_back(staticBox("floor", Vector3d(-far, -far, -0.2), Vector3d(far, r.back, 0.0),
                             makeTexture({0.36, 0.30, 0.24}, {0.58, 0.48, 0.36}, {0.26, 0.22, 0.20}, 0.30, 0.08, r.seed + 1, 0.45, 0.25)));
  parts->push_back(staticBox("wall", Vector3d(-far, r.back, -0.2), Vector3d(far, r.back + 0.2, r.height),
                             makeTexture({0.74, 0.72, 0.66}, {0.60, 0.66, 0.62}, {0.80, 0.76, 0.70}, 0.40, 0.14, r.seed + 2, 0.25, 0.15)));
  parts->push_back(staticBox("side_wall", Vector3d(std::min(r.side, side_out), -far, -0.2),
                             Vector3d(std::max(r.side, side_out), r.back, r.height),
                             makeTexture({0.66, 0.70, 0.76}, {0.52, 0.56, 0.66}, {0.74, 0.74, 0.78}, 0.35, 0.12, r.seed + 3, 0.3, 0.15)));
  parts->push_back(staticBox("box", r.box_lo, r.box_hi,
                             makeTexture({0.30, 0.55, 0.70}, {0.85, 0.75, 0.45}, {0.20, 0.25, 0.40}, 0.08, 0.04, r.seed + 4)));
  const Vector3d f = r.lamp_foot;
  Part post = staticBox("lamp_post", f + Vector3d(-0.02, -0.02, 0.0), f + Vector3d(0.02, 0.02, r.lamp_height),
                        makeTexture({0.15, 0.15, 0.16}, {0.30, 0.30, 0.32}, {0.10, 0.10, 0.10}, 0.05, 0.03, r.seed + 5));
  post.casts_shadow = false;
  parts->push_back(post);
  Part shade = staticBox("lamp_shade", f + Vector3d(-0.14, -0.14, r.lamp_height), f + Vector3d(0.14, 0.14, r.lamp_height + 0.22),
                         makeTexture({0.95, 0.90, 0.78}, {0.90, 0.84, 0.70}, {0.98, 0.95, 0.88}, 0.06, 0.04, r.seed + 6, 0.2, 0.1));
  shade.casts_shadow = false;
  parts->push_back(shade);
}

// A four-legged creature (about 0.33 m tall): body, head, tail, four legs in a trot, walking
// along `direction` on the floor and turning slowly. `at` is its floor position at motion time 0.
void addCreature(std::vector<Part>* parts, const Vector3d& at, const Vector3d& direction, double pace) {
  const double gait = 2.0 * kPi * 1.1;  // rad/s
  const int base = static_cast<int>(parts->size());
  const Vector3d dir = direction.normalized();
  Part body;
  body.name = "body";
  body.object = true;
  body.half = Vector3d(0.17, 0.085, 0.075);  // long axis along the local x
  body.joint.pos0 = Vector3d(at.x(), at.y(), 0.235);
  body.joint.dir_a = dir;
  body.joint.wave_a = linear(pace);
  body.joint.dir_b = Vector3d::UnitZ();
  body.joint.wave_b = sine(0.008, 2.0 * gait, 0.3);
  body.joint.axis1 = Vector3d::UnitZ();
  body.joint.angle1 = sine(0.25, 0.9, 0.0, std::atan2(dir.y(), dir.x()));  // heading along the path, weaving
  body.joint.axis2 = Vector3d::UnitX();
  body.joint.angle2 = sine(0.05, gait, 0.7);  // roll
  body.texture = makeTexture({0.55, 0.38, 0.22}, {0.88, 0.80, 0.62}, {0.25, 0.15, 0.08}, 0.035, 0.022, 61);
  parts->push_back(body);

  Part head;
  head.name = "head";
  head.object = true;
  head.half = Vector3d(0.075, 0.06, 0.06);
  head.joint.parent = base;
  head.joint.pos0 = Vector3d(0.19, 0.0, 0.06);
  head.joint.axis1 = Vector3d::UnitZ();
  head.joint.angle1 = sine(0.35, 1.3, 0.4);  // looks around
  head.joint.axis2 = Vector3d::UnitY();
  head.joint.angle2 = sine(0.12, 2.1, 0.0, -0.15);
  head.joint.offset = Vector3d(0.05, 0, 0);
  head.texture = makeTexture({0.62, 0.44, 0.26}, {0.92, 0.86, 0.70}, {0.15, 0.10, 0.06}, 0.025, 0.018, 62);
  parts->push_back(head);

  Part tail;
  tail.name = "tail";
  tail.object = true;
  tail.half = Vector3d(0.10, 0.022, 0.022);
  tail.joint.parent = base;
  tail.joint.pos0 = Vector3d(-0.16, 0.0, 0.03);
  tail.joint.axis1 = Vector3d::UnitZ();
  tail.joint.angle1 = sine(0.45, 3.0);  // wags
  tail.joint.axis2 = Vector3d::UnitY();
  tail.joint.angle2 = sine(0.0, 0.0, 0.0, -0.5);  // raised
  tail.joint.offset = Vector3d(-0.09, 0, 0);
  tail.texture = makeTexture({0.30, 0.20, 0.12}, {0.80, 0.70, 0.55}, {0.10, 0.06, 0.04}, 0.03, 0.02, 63);
  parts->push_back(tail);

  for (int k = 0; k < 4; ++k) {
    const double sx = k < 2 ? 1.0 : -1.0, sy = (k % 2) ? 1.0 : -1.0;
    const double phase = (k == 0 || k == 3) ? 0.0 : kPi;  // trot: diagonal pairs together
    Part leg;
    leg.name = std::string(k < 2 ? "front" : "hind") + ((k % 2) ? "_left" : "_right") + "_leg";
    leg.object = true;
    leg.half = Vector3d(0.025, 0.025, 0.085);
    leg.joint.parent = base;
    leg.joint.pos0 = Vector3d(sx * 0.11, sy * 0.05, -0.04);
    leg.joint.axis1 = Vector3d::UnitY();
    leg.joint.angle1 = sine(0.35, gait, phase);
    leg.joint.offset = Vector3d(0, 0, -0.085);
    leg.texture = makeTexture({0.35, 0.24, 0.14}, {0.75, 0.66, 0.50}, {0.12, 0.08, 0.05}, 0.025, 0.018, 64 + k);
    parts->push_back(leg);
  }
}

// Parts and layout of a scene by name; false for an unknown name.
bool buildScene(const std::string& name, std::vector<Part>* parts, Layout* layout) {
  *layout = Layout();
  if (name == "walker" || name == "two_objects") {
    addBackground(parts);
    if (name == "walker") addWalker(parts);
    else addTwoObjects(parts);
    return true;
  }
  // The lamp scenes: warm lamp, cooler ambient light (shadows are bluer), soft shadow edges.
  layout->point_light = true;
  layout->shadows = true;
  layout->flicker = 0.05;
  layout->light_colour = Vector3d(1.0, 0.94, 0.84);
  layout->ambient_colour = Vector3d(0.86, 0.93, 1.0);
  layout->light_radius = 0.04;
  RoomSpec room;
  if (name == "lamp_walker") {
    // A living room: the walker crosses in front of a box; the lamp stands to the right, so
    // the walker's shadow falls to its left on the floor and on the side wall.
    room.back = 4.2;
    room.side = -2.3;
    room.box_lo = Vector3d(-1.35, 2.9, 0.0);
    room.box_hi = Vector3d(-0.80, 3.45, 0.50);
    room.lamp_foot = Vector3d(1.75, 1.6, 0.0);
    room.lamp_height = 1.55;
    room.seed = 510;
    addRoom(parts, room);
    addWalker(parts, Vector3d(-0.25, 2.25, 0.0), 0.92, -0.5, 0.30);
    layout->camera_position = Vector3d(0.55, -0.15, 1.45);
    layout->pitch_deg = 21.0;
    layout->yaw_deg = 14.0;
    layout->roll_deg = 3.0;
    layout->light_position = room.lamp_foot + Vector3d(0, 0, room.lamp_height - 0.03);
    layout->light_reference_distance = 2.4;
    layout->ambient = 0.32;
    return true;
  }
  if (name == "hall_objects") {
    // A larger hall, seen from higher up: the crate and the ball of two_objects at 1.5x size,
    // 3-4 m away, lit from the front left: their shadows fall back and right, onto the floor
    // and the back wall.
    room.back = 6.0;
    room.side = 3.4;
    room.height = 4.5;
    room.box_lo = Vector3d(1.2, 4.6, 0.0);
    room.box_hi = Vector3d(2.0, 5.4, 0.8);
    room.lamp_foot = Vector3d(-1.9, 2.0, 0.0);
    room.lamp_height = 2.1;
    room.seed = 520;
    addRoom(parts, room);
    addTwoObjects(parts, 1.5, Vector3d(0.25, 0.4, -0.0));
    layout->camera_position = Vector3d(-0.35, -0.6, 2.3);
    layout->pitch_deg = 26.0;
    layout->yaw_deg = -10.0;
    layout->roll_deg = -4.0;
    layout->light_position = room.lamp_foot + Vector3d(0, 0, room.lamp_height - 0.03);
    layout->light_reference_distance = 3.5;
    layout->ambient = 0.30;
    return true;
  }
  if (name == "creature_box") {
    // A small room seen from low down: a creature trots past a box; the lamp on the left casts
    // its shadow to the right, on the floor and the right-hand wall.
    room.back = 2.4;
    room.side = 1.2;
    room.height = 2.5;
    room.box_lo = Vector3d(-0.35, 1.65, 0.0);
    room.box_hi = Vector3d(0.0, 2.0, 0.35);
    room.lamp_foot = Vector3d(-0.9, 0.95, 0.0);
    room.lamp_height = 0.75;
    room.seed = 530;
    addRoom(parts, room);
    addCreature(parts, Vector3d(0.55, 1.3, 0.0), Vector3d(1.0, 0.25, 0.0), 0.20);
    layout->camera_position = Vector3d(-0.1, 0.0, 0.85);
    layout->pitch_deg = 27.0;
    layout->yaw_deg = -28.0;
    layout->roll_deg = 2.5;
    layout->light_position = room.lamp_foot + Vector3d(0, 0, room.lamp_height - 0.03);
    layout->light_reference_distance = 1.4;
    layout->ambient = 0.30;
    return true;
  }
  return false;
}

}  // namespace

std::vector<std::string> sceneNames() { return {"walker", "two_objects", "lamp_walker", "hall_objects", "creature_box"}; }

// ------------------------------------------------------------------------------------------
std::string SceneParams::validate() const {
  std::ostringstream e;
  const std::vector<std::string> names = sceneNames();
  if (std::find(names.begin(), names.end(), scene) == names.end()) {
    e << "unknown scene '" << scene << "' (";
    for (std::size_t i = 0; i < names.size(); ++i) e << (i ? ", " : "") << names[i];
    e << ")";
  }
  else if (width < 16 || height < 16) e << "image size " << width << "x" << height << " is below 16x16";
  else if (!(fx > 0.0)) e << "fx must be > 0";
  else if (!(baseline > 0.0)) e << "baseline must be > 0";
  else if (background_frames < 0) e << "background_frames must be >= 0";
  else if (frames < 1) e << "frames must be >= 1";
  else if (!(fps > 0.0)) e << "fps must be > 0";
  else if (!(noise_sigma >= 0.0)) e << "noise_sigma must be >= 0";
  else if (!(right_gain > 0.0)) e << "right_gain must be > 0";
  else if (!(std::abs(right_offset) < 128.0)) e << "right_offset must be within (-128, 128)";
  else if (!(speed >= 0.0)) e << "speed must be >= 0";
  else if (supersample < 1 || supersample > 4) e << "supersample must be 1..4";
  else if (!(ambient <= 1.0)) e << "ambient must be in [0, 1] (or < 0: the scene's own)";
  else if (!(exposure_flicker < 0.5)) e << "exposure_flicker must be below 0.5 (or < 0: the scene's own)";
  return e.str();
}

struct SceneRenderer::Impl {
  SceneParams p;
  StereoCamera cam;
  std::vector<Part> parts;
  Layout layout;
  Matrix3d R_cw;  // camera (left optical) to world
  Vector3d t_cw;
  Vector3d light;  // directional: unit, towards the light, world
  double ambient = 0.65, flicker = 0.0;
  bool shadows = false;
  Mesh background_mesh;

  // Poses of every part at time t (seconds); object parts only when with_object.
  std::vector<Pose> poses(double t) const {
    // Motion time: 0 one second after the objects appear (the middle of a 2 s walk), so a
    // frame's ground truth does not depend on how many frames the sequence has.
    const double t_mid = p.background_frames / p.fps + 1.0;
    const double tau = p.speed * (t - t_mid);
    std::vector<Pose> out(parts.size());
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Joint& j = parts[i].joint;
      const double ds = parts[i].object ? p.speed : 0.0;  // d tau / d t
      const double tt = parts[i].object ? tau : 0.0;
      const Matrix3d K1 = skew(j.axis1.normalized()), K2 = skew(j.axis2.normalized());
      const Matrix3d R1 = rotation(j.axis1, j.angle1.at(tt)), R2 = rotation(j.axis2, j.angle2.at(tt));
      Pose local;
      local.R = R1 * R2;
      local.dR = ds * (j.angle1.derivative(tt) * K1 * R1 * R2 + R1 * j.angle2.derivative(tt) * K2 * R2);
      const Vector3d pos = j.pos0 + j.dir_a * j.wave_a.at(tt) + j.dir_b * j.wave_b.at(tt);
      const Vector3d dpos = ds * (j.dir_a * j.wave_a.derivative(tt) + j.dir_b * j.wave_b.derivative(tt));
      local.t = pos + local.R * j.offset;
      local.dt = dpos + local.dR * j.offset;
      out[i] = j.parent >= 0 ? compose(out[static_cast<std::size_t>(j.parent)], local) : local;
    }
    return out;
  }

  // Bounding-sphere cull (conservative: same hits as without it).
  bool culled(std::size_t i, const std::vector<Pose>& poses, const Vector3d& o, const Vector3d& d, double max_lambda) const {
    const double r = bound_radius[i];
    const Vector3d oc = poses[i].t - o;
    const double along = oc.dot(d);
    return along < -r || along - r >= max_lambda || (oc - along * d).squaredNorm() > r * r;
  }

  Hit cast(const std::vector<Pose>& poses, bool with_object, const Vector3d& o, const Vector3d& d) const {
    Hit h;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].object && !with_object) continue;
      if (culled(i, poses, o, d, h.lambda)) continue;
      if (intersect(parts[i], poses[i], o, d, &h)) h.part = static_cast<int>(i);
    }
    return h;
  }
  std::vector<double> bound_radius;  // per part, around its shape frame's origin (m)

  // True when a shadow-casting solid (objects only when with_object; `which`: 0 all, 1 static
  // only, 2 objects only) lies on the ray o + s d, 0 < s < max_lambda.
  bool blocked(const std::vector<Pose>& poses, bool with_object, int which, const Vector3d& o, const Vector3d& d,
               double max_lambda) const {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Part& part = parts[i];
      if (!part.casts_shadow || (part.object && !with_object)) continue;
      if ((which == 1 && part.object) || (which == 2 && !part.object)) continue;
      if (culled(i, poses, o, d, max_lambda)) continue;
      Hit h;
      h.lambda = max_lambda;
      if (intersect(part, poses[i], o, d, &h)) return true;
    }
    return false;
  }

  // Point of the lamp's emitter aimed at by colour sample (sx, sy) of ss x ss (centre for ss = 1).
  Vector3d lampSample(int sx, int sy, int ss) const {
    if (ss <= 1) return layout.light_position;
    const double u = 2.0 * (sx + 0.5) / ss - 1.0, v = 2.0 * (sy + 0.5) / ss - 1.0;
    return layout.light_position + layout.light_radius * Vector3d(u, v, 0.0);
  }

  // Radiance (grey levels, exposure 1) of the surface point pw of hit h, the light aimed at lamp.
  Vector3d shade(const Hit& h, const Vector3d& pw, const std::vector<Pose>& poses, bool with_object,
                 const Vector3d& lamp) const {
    const Vector3d a = albedo(parts[static_cast<std::size_t>(h.part)].texture, h.q);
    if (!layout.point_light && !shadows) {
      const double lambert = std::max(0.0, h.normal.dot(light));
      return 255.0 * a * (ambient + (1.0 - ambient) * lambert);
    }
    Vector3d l = light;
    double dist = kInf, falloff = 1.0;
    if (layout.point_light) {
      l = lamp - pw;
      dist = l.norm();
      l /= dist;
      falloff = std::pow(layout.light_reference_distance / dist, 2);
    }
    double lambert = std::max(0.0, h.normal.dot(l));
    // Shadow ray from just outside the surface (10 um along the normal).
    if (lambert > 0.0 && shadows && blocked(poses, with_object, 0, pw + 1e-5 * h.normal, l, dist)) lambert = 0.0;
    return 255.0 * a.cwiseProduct(ambient * layout.ambient_colour + ((1.0 - ambient) * lambert * falloff) * layout.light_colour);
  }

  // Static background point pw (normal n) in the objects' cast shadow: the lamp's centre is
  // reached without the objects and not with them.
  bool inObjectShadow(const Vector3d& pw, const Vector3d& n, const std::vector<Pose>& poses) const {
    if (!shadows) return false;
    Vector3d l = light;
    double dist = kInf;
    if (layout.point_light) {
      l = layout.light_position - pw;
      dist = l.norm();
      l /= dist;
    }
    if (n.dot(l) <= 0.0) return false;
    const Vector3d o = pw + 1e-5 * n;
    return !blocked(poses, true, 1, o, l, dist) && blocked(poses, true, 2, o, l, dist);
  }

  // Exposure factor of a camera in a frame: 1 + flicker * u, u uniform in [-1, 1].
  double exposure(int index, int side) const {
    if (!(flicker > 0.0)) return 1.0;
    const double u = latticeValue(index, side, 7, mix64(p.seed) ^ 0xF11C4E5ull);
    return 1.0 + flicker * (2.0 * u - 1.0);
  }

  Mesh meshAt(double t) const {
    const std::vector<Pose> ps = poses(t);
    Mesh out;
    const int stacks = 24, slices = 48;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i].object) continue;
      const Part& part = parts[i];
      const Eigen::Vector3f h = part.half.cast<float>();
      Mesh m = part.shape == Shape::kEllipsoid ? makeEllipsoid(Eigen::Vector3f::Zero(), h, stacks, slices) : makeBox(-h, h);
      m.velocities.resize(m.positions.size());
      for (std::size_t v = 0; v < m.positions.size(); ++v) {
        const Vector3d q = m.positions[v].cast<double>();
        const Vector3d pw = ps[i].apply(q), vw = ps[i].velocity(q);
        m.positions[v] = (R_cw.transpose() * (pw - t_cw)).cast<float>();
        m.velocities[v] = (R_cw.transpose() * vw).cast<float>();
        m.normals[v] = (R_cw.transpose() * (ps[i].R * m.normals[v].cast<double>())).normalized().cast<float>();
      }
      appendMesh(m, &out);
    }
    return out;
  }
};

SceneRenderer::SceneRenderer(const SceneParams& params) : impl_(new Impl) {
  Impl& m = *impl_;
  m.p = params;
  const std::string problem = params.validate();
  if (!problem.empty()) throw std::invalid_argument("SceneParams: " + problem);
  m.cam.fx = m.cam.fy = params.fx;
  m.cam.cx = m.cam.cx_right = 0.5 * params.width;
  m.cam.cy = 0.5 * params.height;
  m.cam.baseline = params.baseline;
  m.cam.width = params.width;
  m.cam.height = params.height;
  buildScene(params.scene, &m.parts, &m.layout);
  const Layout& L = m.layout;
  // Columns of R_cw are the optical axes (x right, y down, z forward) in the world: looking
  // along +y pitched down, then turned about the vertical by the yaw.
  const double pitch = L.pitch_deg * kPi / 180.0;
  m.R_cw.col(0) = Vector3d(1, 0, 0);
  m.R_cw.col(1) = Vector3d(0, -std::sin(pitch), -std::cos(pitch));
  m.R_cw.col(2) = Vector3d(0, std::cos(pitch), -std::sin(pitch));
  if (L.yaw_deg != 0.0) m.R_cw = rotation(Vector3d::UnitZ(), L.yaw_deg * kPi / 180.0) * m.R_cw;
  if (L.roll_deg != 0.0) m.R_cw = m.R_cw * rotation(Vector3d::UnitZ(), L.roll_deg * kPi / 180.0);
  m.t_cw = L.camera_position;
  m.light = L.light_direction.normalized();
  m.ambient = params.ambient >= 0.0 ? params.ambient : L.ambient;
  m.flicker = params.exposure_flicker >= 0.0 ? params.exposure_flicker : L.flicker;
  m.shadows = params.shadows >= 0 ? params.shadows > 0 : L.shadows;
  for (const Part& part : m.parts)
    m.bound_radius.push_back((part.shape == Shape::kBox ? part.half.norm() : part.half.maxCoeff()) * (1.0 + 1e-9) + 1e-9);
  for (const Part& part : m.parts) {
    if (part.object) continue;
    const Eigen::Vector3f h = part.half.cast<float>();
    Mesh b = makeBox(-h, h);
    const Matrix3d R = m.R_cw.transpose();
    const Vector3d t = m.R_cw.transpose() * (part.joint.pos0 - m.t_cw);
    transformMesh(R.cast<float>(), t.cast<float>(), &b);
    appendMesh(b, &m.background_mesh);
  }
}

SceneRenderer::~SceneRenderer() = default;
SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;
SceneRenderer& SceneRenderer::operator=(SceneRenderer&&) noexcept = default;

const SceneParams& SceneRenderer::params() const { return impl_->p; }
StereoCamera SceneRenderer::camera() const { return impl_->cam; }
int SceneRenderer::numFrames() const { return impl_->p.background_frames + impl_->p.frames; }
double SceneRenderer::frameTime(int index) const { return index / impl_->p.fps; }
bool SceneRenderer::hasObject(int index) const { return index >= impl_->p.background_frames; }
Mesh SceneRenderer::objectMeshAt(double time) const { return impl_->meshAt(time); }

void SceneRenderer::cameraToWorld(Eigen::Matrix3d* rotation, Eigen::Vector3d* translation) const {
  if (rotation) *rotation = impl_->R_cw;
  if (translation) *translation = impl_->t_cw;
}

RayHit SceneRenderer::castRay(double time, bool with_objects, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction) const {
  const Impl& m = *impl_;
  RayHit out;
  const double len = direction.norm();
  if (!(len > 0.0)) return out;
  const Vector3d o = m.R_cw * origin + m.t_cw, d = m.R_cw * (direction / len);
  const std::vector<Pose> ps = m.poses(time);
  const Hit h = m.cast(ps, with_objects, o, d);
  if (h.part < 0) return out;
  const Part& part = m.parts[static_cast<std::size_t>(h.part)];
  const Vector3d pw = o + h.lambda * d;
  out.hit = true;
  out.distance = h.lambda;
  out.point = m.R_cw.transpose() * (pw - m.t_cw);
  out.normal = m.R_cw.transpose() * h.normal;
  out.object = part.object;
  out.part = part.name;
  out.albedo = albedo(part.texture, h.q);
  out.radiance = m.shade(h, pw, ps, with_objects, m.layout.light_position);
  return out;
}

SceneLight SceneRenderer::light() const {
  const Impl& m = *impl_;
  SceneLight l;
  l.point = m.layout.point_light;
  l.position = m.R_cw.transpose() * (m.layout.light_position - m.t_cw);
  l.direction = m.R_cw.transpose() * m.light;
  l.radius = m.layout.light_radius;
  l.reference_distance = m.layout.light_reference_distance;
  l.colour = m.layout.light_colour;
  l.ambient_colour = m.layout.ambient_colour;
  l.ambient = m.ambient;
  l.shadows = m.shadows;
  return l;
}

Frame SceneRenderer::render(int index) const { return render(index, true); }

Frame SceneRenderer::render(int index, bool add_noise) const {
  const Impl& m = *impl_;
  const SceneParams& p = m.p;
  const StereoCamera& cam = m.cam;
  Frame f;
  f.index = index;
  f.time = frameTime(index);
  f.background_only = !hasObject(index);
  const bool obj_now = hasObject(index), obj_next = hasObject(index + 1);
  const std::vector<Pose> now = m.poses(f.time), next = m.poses(frameTime(index + 1));
  const int w = p.width, h = p.height, ss = p.supersample;

  for (int side = 0; side < 2; ++side) {
    const Vector3d origin_cam(side == 0 ? 0.0 : cam.baseline, 0, 0);
    const double cx = side == 0 ? cam.cx : cam.cx_right;
    const Vector3d o = m.R_cw * origin_cam + m.t_cw;
    cv::Mat rgb(h, w, CV_8UC3), mask(h, w, CV_8UC1, cv::Scalar(0)), depth(h, w, CV_32FC1), flow(h, w, CV_32FC2);
    cv::Mat velocity(h, w, CV_32FC3, cv::Scalar(0, 0, 0)), shadow(h, w, CV_8UC1, cv::Scalar(0));
    std::mt19937_64 rng(mix64(mix64(p.seed) ^ (static_cast<std::uint64_t>(index) * 2 + static_cast<std::uint64_t>(side))));
    std::normal_distribution<double> noise(0.0, p.noise_sigma > 0 ? p.noise_sigma : 1.0);
    const double exposure = m.exposure(index, side);
    const double gain = (side == 0 ? 1.0 : p.right_gain) * exposure, offset = side == 0 ? 0.0 : p.right_offset;
    auto rayDir = [&](double u, double v) {
      return (m.R_cw * Vector3d((u - cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0)).normalized();
    };
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        // Ground truth at the pixel centre.
        const Vector3d d = rayDir(x, y);
        const Hit hit = m.cast(now, obj_now, o, d);
        cv::Vec2f fl(kNaN, kNaN);
        if (hit.part >= 0) {
          const Pose& pose = now[static_cast<std::size_t>(hit.part)];
          const Vector3d pw = o + hit.lambda * d;
          const Vector3d pc = m.R_cw.transpose() * (pw - m.t_cw) - origin_cam;
          depth.at<float>(y, x) = static_cast<float>(pc.z());
          const bool is_object = m.parts[static_cast<std::size_t>(hit.part)].object;
          if (is_object) {
            mask.at<std::uint8_t>(y, x) = 255;
            const Vector3d vc = m.R_cw.transpose() * pose.velocity(hit.q);
            velocity.at<cv::Vec3f>(y, x) = cv::Vec3f(static_cast<float>(vc.x()), static_cast<float>(vc.y()), static_cast<float>(vc.z()));
          } else if (obj_now && m.inObjectShadow(pw, hit.normal, now)) {
            shadow.at<std::uint8_t>(y, x) = 255;
          }
          // The same material point at t + dt (static parts stay; objects vanish if the next
          // frame has none, which only happens before the object appears: then it stays too).
          const bool moves = is_object && obj_next;
          const Vector3d pn = moves ? next[static_cast<std::size_t>(hit.part)].apply(hit.q) : pw;
          const Vector3d pnc = m.R_cw.transpose() * (pn - m.t_cw) - origin_cam;
          if (pnc.z() > 1e-6) {
            const double un = cam.fx * pnc.x() / pnc.z() + cx, vn = cam.fy * pnc.y() / pnc.z() + cam.cy;
            if (un > -0.5 && un < w - 0.5 && vn > -0.5 && vn < h - 0.5) {
              const Vector3d dn = (pn - o).normalized();
              const double dist = (pn - o).norm();
              const Hit hn = m.cast(next, obj_next, o, dn);
              if (hn.lambda >= dist - (1e-6 + 1e-7 * dist))
                fl = moves ? cv::Vec2f(static_cast<float>(un - x), static_cast<float>(vn - y)) : cv::Vec2f(0.0f, 0.0f);
            }
          }
        } else {
          depth.at<float>(y, x) = kNaN;
        }
        flow.at<cv::Vec2f>(y, x) = fl;

        // Colour: box filter over ss x ss samples, each aiming at its own point of the lamp.
        Vector3d c = Vector3d::Zero();
        if (ss == 1) {
          if (hit.part >= 0) c = m.shade(hit, o + hit.lambda * d, now, obj_now, m.lampSample(0, 0, 1));
        } else {
          for (int sy = 0; sy < ss; ++sy) {
            for (int sx = 0; sx < ss; ++sx) {
              const double u = x + (sx + 0.5) / ss - 0.5, v = y + (sy + 0.5) / ss - 0.5;
              const Vector3d ds = rayDir(u, v);
              const Hit hs = m.cast(now, obj_now, o, ds);
              if (hs.part >= 0) c += m.shade(hs, o + hs.lambda * ds, now, obj_now, m.lampSample(sx, sy, ss));
            }
          }
          c /= ss * ss;
        }
        cv::Vec3b& px = rgb.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) {
          double value = gain * c[k] + offset;
          if (add_noise && p.noise_sigma > 0) value += noise(rng);
          px[k] = static_cast<std::uint8_t>(std::min(255.0, std::max(0.0, std::round(value))));
        }
      }
    }
    if (side == 0) {
      f.left_rgb = rgb; f.left_mask = mask; f.left_depth = depth; f.left_flow = flow; f.left_velocity = velocity;
      f.left_shadow = shadow; f.left_exposure = exposure;
    } else {
      f.right_rgb = rgb; f.right_mask = mask; f.right_depth = depth; f.right_flow = flow; f.right_velocity = velocity;
      f.right_shadow = shadow; f.right_exposure = exposure;
    }
  }
  f.left_disparity = cv::Mat(h, w, CV_32FC1);
  f.right_disparity = cv::Mat(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float z = f.left_depth.at<float>(y, x), zr = f.right_depth.at<float>(y, x);
      f.left_disparity.at<float>(y, x) = std::isfinite(z) ? static_cast<float>(cam.disparityFromDepth(z)) : kNaN;
      f.right_disparity.at<float>(y, x) = std::isfinite(zr) ? static_cast<float>(cam.disparityFromDepth(zr)) : kNaN;
    }
  if (obj_now) f.object_mesh = m.meshAt(f.time);
  f.background_mesh = m.background_mesh;
  return f;
}

}  // namespace synthetic
}  // namespace fiv
