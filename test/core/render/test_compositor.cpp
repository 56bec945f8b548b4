// Compositor tests, headless on whatever EGL offers (Mesa llvmpipe here). Every case has an
// exact answer: the frames are colour-coded ramps (R = column, G = row), so the pixel a ray
// fetched its colour from is read back from the composite and compared with the analytic ray
// (Snell refraction through a slab, mirror reflection, Beer-Lambert through a smoke box).
#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/mesh_level_set.h"

#include "fluid_in_video/common/primitives.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>

namespace {

using fiv::StereoCamera;
using fiv::VoxelGrid;
using fiv::render::Compositor;
using fiv::render::CompositorParams;
using fiv::render::FluidVolume;

constexpr int kW = 256, kH = 192;

StereoCamera testCamera() {
  StereoCamera c;
  c.fx = c.fy = 200.0;
  c.cx = (kW - 1) / 2.0;
  c.cy = (kH - 1) / 2.0;
  c.cx_right = c.cx;
  c.baseline = 0.1;
  c.width = kW;
  c.height = kH;
  return c;
}

// R = column, G = row, B = 128: the colour says where it was fetched (bilinear keeps it linear).
cv::Mat rampFrame() {
  cv::Mat f(kH, kW, CV_8UC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) f.at<cv::Vec3b>(y, x) = cv::Vec3b(x, y, 128);
  return f;
}

VoxelGrid makeGrid(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float voxel, const std::string& quantity,
                   float background, const std::function<float(const Eigen::Vector3f&)>& value) {
  VoxelGrid g;
  g.origin = lo;
  g.voxel_size = voxel;
  g.quantity = quantity;
  g.background = background;
  const Eigen::Vector3f n = ((hi - lo) / voxel).array().round() + 1.f;
  g.resize(n.cast<int>(), background);
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y)
      for (int x = 0; x < g.dims.x(); ++x) g.at(x, y, z) = value(g.centre(x, y, z));
  return g;
}

Eigen::Vector3d pixelRay(const StereoCamera& c, double u, double v) {
  return Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0).normalized();
}

// Snell refraction of unit d at a surface with unit normal n facing d (eta = n1 / n2).
Eigen::Vector3d refract(const Eigen::Vector3d& d, const Eigen::Vector3d& n, double eta) {
  const double c = -d.dot(n);
  const double k = 1.0 - eta * eta * (1.0 - c * c);
  return (eta * d + (eta * c - std::sqrt(k)) * n).normalized();
}

CompositorParams refractionOnly() {
  CompositorParams p;
  p.reflection_scale = 0.f;
  p.specular = 0.f;
  p.absorption.setZero();
  return p;
}

class CompositorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string err;
    compositor_ = Compositor::create(&err).release();
    if (!compositor_) error_ = err;
    else std::printf("compositor backend: %s\n", compositor_->backend().summary().c_str());
  }
  static void TearDownTestSuite() {
    delete compositor_;
    compositor_ = nullptr;
  }
  void SetUp() override { ASSERT_NE(compositor_, nullptr) << "no headless EGL/OpenGL 4.3: " << error_; }

  cv::Mat render(const cv::Mat& frame, const cv::Mat& depth, const VoxelGrid* grid, const CompositorParams& p,
                 const Eigen::Matrix3f& R = Eigen::Matrix3f::Identity(),
                 const Eigen::Vector3f& t = Eigen::Vector3f::Zero()) {
    FluidVolume fluid;
    fluid.grid = grid;
    fluid.rotation = R;
    fluid.translation = t;
    cv::Mat out;
    std::string err;
    EXPECT_TRUE(compositor_->render(frame, depth, camera_, fluid, p, &out, &err)) << err;
    return out;
  }

  static Compositor* compositor_;
  static std::string error_;
  StereoCamera camera_ = testCamera();
};
Compositor* CompositorTest::compositor_ = nullptr;
std::string CompositorTest::error_;

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double m = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &m);
  return m;
}

TEST_F(CompositorTest, ReportsBackend) {
  const auto& b = compositor_->backend();
  EXPECT_FALSE(b.platform.empty());
  EXPECT_FALSE(b.gl_renderer.empty());
  // OpenGL 4.3 or newer.
  int major = 0, minor = 0;
  ASSERT_EQ(std::sscanf(b.gl_version.c_str(), "%d.%d", &major, &minor), 2) << b.gl_version;
  EXPECT_GE(major * 10 + minor, 43) << b.gl_version;
}

TEST_F(CompositorTest, NoFluidIsExactlyTheInput) {
  const cv::Mat frame = rampFrame();
  const cv::Mat1f depth(kH, kW, 2.f);
  EXPECT_EQ(maxAbsDiff(render(frame, depth, nullptr, CompositorParams()), frame), 0.0);
  // Through the GPU: a level set that is air everywhere, and smoke of density 0.
  const VoxelGrid air = makeGrid({-1, -1, 0.5}, {1, 1, 1.5}, 0.05f, "level_set", 0.2f,
                                 [](const Eigen::Vector3f&) { return 0.1f; });
  EXPECT_EQ(maxAbsDiff(render(frame, depth, &air, CompositorParams()), frame), 0.0);
  const VoxelGrid empty_smoke = makeGrid({-1, -1, 0.5}, {1, 1, 1.5}, 0.05f, "density", 0.f,
                                         [](const Eigen::Vector3f&) { return 0.f; });
  EXPECT_EQ(maxAbsDiff(render(frame, depth, &empty_smoke, CompositorParams()), frame), 0.0);
}

TEST_F(CompositorTest, SceneNearerThanLiquidKeepsTheVideo) {
  const cv::Mat frame = rampFrame();
  cv::Mat1f depth(kH, kW, 3.f);
  depth.colRange(0, kW / 2).setTo(1.0f);  // left half: an object at 1 m, in front of the liquid
  const VoxelGrid ball = makeGrid({-0.6f, -0.6f, 1.4f}, {0.6f, 0.6f, 2.6f}, 0.02f, "level_set", 0.1f,
                                  [](const Eigen::Vector3f& p) { return (p - Eigen::Vector3f(0, 0, 2)).norm() - 0.5f; });
  const cv::Mat out = render(frame, depth, &ball, CompositorParams());
  EXPECT_LE(maxAbsDiff(out.colRange(0, kW / 2), frame.colRange(0, kW / 2)), 1.0);
  // The right half sees the liquid ball: many pixels change.
  cv::Mat diff;
  cv::absdiff(out.colRange(kW / 2, kW), frame.colRange(kW / 2, kW), diff);
  cv::Mat changed;
  cv::inRange(diff, cv::Scalar(3, 0, 0), cv::Scalar(255, 255, 255), changed);
  EXPECT_GT(cv::countNonZero(changed), 2000);
}

// The liquid over a real object (issue 18's occluded pixels; two_objects through fiv_batch from
// frame 25): a pool (z up) in a domain whose y- side is open and faces the camera 2 m away, and a
// sheet thrown against that side above the pool; an object (a board at 1.5 m) hides the upper
// half of the view. The liquid is all behind the board there, so none of its pixels may change;
// continuing the sheet's edge cells across the open side drew it out towards the camera, in
// front of the board (the streaks of docs/render.md). The pool below is drawn and goes on.
TEST_F(CompositorTest, SheetAgainstAnOpenSideIsNotDrawnOverTheObjectInFront) {
  const cv::Mat frame = rampFrame();
  const float board = 1.5f;
  const int board_rows = kH / 2 - 8;  // the pool's surface (0.1 m below the axis) is seen below
  cv::Mat1f depth(kH, kW, 4.f);
  depth.rowRange(0, board_rows).setTo(board);
  // Grid: x 0..1 m, y 0..1.2 m (y = 0 the open side facing the camera), z 0..0.8 m; the pool
  // below 0.2 m, the sheet 10 cm thick at z 0.6-0.7 m over x 0.4-0.6 m from y = 0 to 0.5 m.
  const VoxelGrid g = makeGrid({0, 0, 0}, {1.f, 1.2f, 0.8f}, 0.04f, "level_set", 0.12f, [](const Eigen::Vector3f& p) {
    const float sheet = std::max({std::abs(p.z() - 0.65f) - 0.05f, std::abs(p.x() - 0.5f) - 0.1f, p.y() - 0.5f});
    return std::clamp(std::min(p.z() - 0.2f, sheet), -0.12f, 0.12f);
  });
  Eigen::Matrix3f R;  // grid x -> camera x, grid y -> camera z (away), grid z (up) -> camera -y
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Eigen::Vector3f t(-0.5f, 0.3f, 2.0f);
  // Pixels where any channel differs from the input.
  const auto changed = [&](const cv::Mat& out) {
    cv::Mat diff, same;
    cv::absdiff(out, frame, diff);
    cv::inRange(diff, cv::Scalar(0, 0, 0), cv::Scalar(0, 0, 0), same);
    return cv::Mat(same == 0);
  };
  const cv::Mat with_board = changed(render(frame, depth, &g, CompositorParams(), R, t));
  EXPECT_EQ(cv::countNonZero(with_board.rowRange(0, board_rows)), 0) << "liquid drawn over the object in front of it";
  // The pool is drawn below the board, and without the board the sheet is seen above the pool.
  EXPECT_GT(cv::countNonZero(with_board.rowRange(board_rows, kH)), (kH - board_rows) * kW / 2);
  const cv::Mat bare = changed(render(frame, cv::Mat1f(kH, kW, 4.f), &g, CompositorParams(), R, t));
  EXPECT_GT(cv::countNonZero(bare.rowRange(0, board_rows)), 200);
}

// A pool continued across two open sides (issue 18, walker through fiv_batch): the walker's camera
// (1.42 m up, 17 degrees down) sees a 15 cm pool on a floor, a grid of 2 cm cells whose x+ and y+
// sides are open, so the continued pool fills the right and the far floor to the view's edge. Its
// edge cells stand 0.4 voxel lower than the rest, as the particle surface's do at the domain's
// walls. Beyond the faces the pool must look as an exactly flat one does: the normals there come
// from the continued field (constant along the face's normal), not from the edge cells differenced
// against the next ones in, which tilted the whole continued pool and showed the floor's
// reflection there (a dry wedge).
TEST_F(CompositorTest, ContinuedPoolLooksFlatBeyondTheOpenFaces) {
  const Eigen::Matrix3f world_from_cam = (Eigen::Matrix3f() << 1, 0, 0, 0, -0.2924f, 0.9563f, 0, -0.9563f, -0.2924f).finished();
  const Eigen::Vector3f cam_pos(0, 0, 1.42f);
  const Eigen::Matrix3f R = world_from_cam.transpose();
  const Eigen::Vector3f t = -(R * cam_pos);
  const float voxel = 0.02f, level = 0.15f, band = 3 * voxel, x_face = 0.5f, y_face = 2.6f;
  const auto pool = [&](float dip) {
    return makeGrid({-1.f, 1.6f, 0.f}, {x_face, y_face, 0.4f}, voxel, "level_set", band, [&](const Eigen::Vector3f& p) {
      const bool edge = p.x() > x_face - 0.5f * voxel || p.y() > y_face - 0.5f * voxel;
      return std::clamp(p.z() - level + (edge ? dip : 0.f), -band, band);
    });
  };
  const VoxelGrid dipped = pool(0.4f * voxel), flat = pool(0.f);
  // The scene: the floor z = 0 and a wall at y = 4 m. Pixels whose ray meets the pool's surface
  // beyond a face, more than two cells from it (the last cell's slope is the grid's own), and
  // 0.5 m before the wall (there the reflected rays meet the wall's foot, where the continued
  // pool's lower level moves them by several pixels).
  const cv::Mat frame = rampFrame();
  cv::Mat1f depth(kH, kW);
  cv::Mat1b beyond(kH, kW, uchar(0));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector3f dc = pixelRay(camera_, u, v).cast<float>(), dw = world_from_cam * dc;
      float tw = dw.y() > 0 ? (4.f - cam_pos.y()) / dw.y() : 1e9f;
      if (dw.z() < 0) tw = std::min(tw, -cam_pos.z() / dw.z());
      depth(v, u) = tw * dc.z();
      if (dw.z() >= 0) continue;
      const Eigen::Vector3f s = cam_pos + dw * ((level - cam_pos.z()) / dw.z());
      beyond(v, u) = (s.x() > x_face + 2 * voxel || s.y() > y_face + 2 * voxel) && s.y() < 3.5f;
    }
  const cv::Mat out = render(frame, depth, &dipped, CompositorParams(), R, t);
  const cv::Mat ref = render(frame, depth, &flat, CompositorParams(), R, t);
  cv::Mat diff, far, drawn;
  cv::absdiff(out, ref, diff);
  cv::inRange(diff, cv::Scalar(0, 0, 0), cv::Scalar(8, 8, 8), far);
  const int n = cv::countNonZero(beyond), off = cv::countNonZero((far == 0) & beyond);
  cv::absdiff(ref, frame, diff);
  cv::inRange(diff, cv::Scalar(0, 0, 0), cv::Scalar(2, 2, 2), drawn);
  const int ref_drawn = cv::countNonZero((drawn == 0) & beyond);
  std::printf("continued pool: %d of %d pixels beyond the faces differ from a flat pool by > 8 levels; the flat "
              "pool changes %d of them\n", off, n, ref_drawn);
  ASSERT_GT(n, kW * kH / 5) << "the fixture must see the continued pool";
  EXPECT_GT(ref_drawn, 0.99 * n) << "the flat pool must be drawn there";
  EXPECT_LE(off, 0.01 * n);
}

// A water slab z in [1, 1.5] in front of a textured wall at z = 2.5: each ray is displaced
// parallel to itself by thickness * (tan(theta_i) - tan(theta_t)).
TEST_F(CompositorTest, SlabShiftsBackgroundAsSnellPredicts) {
  const cv::Mat frame = rampFrame();
  const cv::Mat1f depth(kH, kW, 2.5f);
  const float z1 = 1.0f, z2 = 1.5f, wall = 2.5f;
  const VoxelGrid slab = makeGrid({-1.3f, -1.0f, 0.9f}, {1.3f, 1.0f, 1.6f}, 0.02f, "level_set", 0.1f,
                                  [&](const Eigen::Vector3f& p) { return std::max(z1 - p.z(), p.z() - z2); });
  for (float ior : {1.33f, 1.0f}) {
    CompositorParams p = refractionOnly();
    p.ior = ior;
    const cv::Mat out = render(frame, depth, &slab, p);
    double max_err = 0, max_shift = 0;
    int n = 0;
    for (int v = 30; v < kH - 30; v += 7)
      for (int u = 30; u < kW - 30; u += 7) {
        const Eigen::Vector3d d = pixelRay(camera_, u, v);
        const Eigen::Vector3d p1 = d * (z1 / d.z());
        const Eigen::Vector3d t = refract(d, Eigen::Vector3d(0, 0, -1), 1.0 / ior);
        const Eigen::Vector3d p2 = p1 + t * ((z2 - z1) / t.z());
        const Eigen::Vector3d p3 = p2 + d * ((wall - z2) / d.z());  // leaves parallel to d
        const Eigen::Vector2d expect = camera_.project(p3);
        const cv::Vec3b c = out.at<cv::Vec3b>(v, u);
        const double err = std::hypot(c[0] - expect.x(), c[1] - expect.y());
        max_err = std::max(max_err, err);
        max_shift = std::max(max_shift, std::hypot(expect.x() - u, expect.y() - v));
        ++n;
      }
    EXPECT_LE(max_err, 1.0) << "ior " << ior << ", " << n << " pixels";
    if (ior > 1.f) {
      EXPECT_GT(max_shift, 5.0) << "the fixture must produce a visible shift";
    }
    std::printf("ior %.2f: max Snell error %.3f px, max shift %.2f px over %d pixels\n", ior, max_err, max_shift, n);
  }
}

// A horizontal liquid surface y = 0.3 (below the camera, y down) with a huge index of
// refraction is a mirror: rays reflect up to the wall at z = 3.2.
TEST_F(CompositorTest, LargeIorReflectsLikeAMirror) {
  const cv::Mat frame = rampFrame();
  const float wall = 3.2f, level = 0.3f;
  const cv::Mat1f depth(kH, kW, wall);
  const VoxelGrid pool = makeGrid({-1.2f, 0.2f, 0.5f}, {1.2f, 0.7f, 3.0f}, 0.02f, "level_set", 0.1f,
                                  [&](const Eigen::Vector3f& p) { return level - p.y(); });
  CompositorParams p;
  p.ior = 1e4f;
  p.specular = 0.f;
  p.absorption.setZero();
  p.continued_fade = 0.f;  // this grid's y is the vertical, the fade takes z as up
  const cv::Mat out = render(frame, depth, &pool, p);
  double max_err = 0, max_flip = 0;
  int n = 0;
  for (int v = 0; v < kH; v += 3)
    for (int u = 40; u < kW - 40; u += 5) {
      const Eigen::Vector3d d = pixelRay(camera_, u, v);
      if (d.y() <= 0) continue;
      const Eigen::Vector3d p1 = d * (level / d.y());
      if (p1.z() < 0.7 || p1.z() > 2.8 || std::abs(p1.x()) > 1.0) continue;
      const Eigen::Vector3d r(d.x(), -d.y(), d.z());
      const Eigen::Vector3d hit = p1 + r * ((wall - p1.z()) / r.z());
      const Eigen::Vector2d expect = camera_.project(hit);
      if (expect.x() < 1 || expect.x() > kW - 2 || expect.y() < 1 || expect.y() > kH - 2) continue;
      const cv::Vec3b c = out.at<cv::Vec3b>(v, u);
      max_err = std::max(max_err, std::hypot(c[0] - expect.x(), c[1] - expect.y()));
      max_flip = std::max(max_flip, v - expect.y());
      ++n;
    }
  EXPECT_GT(n, 200);
  EXPECT_LE(max_err, 1.0);
  EXPECT_GT(max_flip, 60.0) << "the mirror image must come from far above the surface";
  std::printf("mirror: max reflection error %.3f px over %d pixels\n", max_err, n);
}

// The refracted ray of a tilted liquid surface bends right and passes behind the edge of a
// near box (z 1.5) on its way to the wall (z 3): the colour must come from the wall (far side).
TEST_F(CompositorTest, DepthDiscontinuityBiasTakesFarSide) {
  const int edge = kW / 2 + 20;
  cv::Mat frame(kH, kW, CV_8UC3, cv::Scalar(0, 200, 0));           // wall: green
  frame.colRange(edge, kW).setTo(cv::Scalar(255, 0, 0));           // box: red
  cv::Mat1f depth(kH, kW, 3.f);
  depth.colRange(edge, kW).setTo(1.5f);
  const float alpha = 40.f * float(M_PI) / 180.f;
  const Eigen::Vector3f n(-std::sin(alpha), 0.f, -std::cos(alpha));  // outward, facing the camera
  const VoxelGrid wedge = makeGrid({-0.6f, -0.45f, 0.4f}, {0.6f, 0.45f, 3.3f}, 0.03f, "level_set", 0.1f,
                                   [&](const Eigen::Vector3f& p) { return n.dot(p - Eigen::Vector3f(0, 0, 1)); });
  // Pixels (left of the edge) whose refracted ray passes behind the box: found by a fine CPU march.
  std::vector<cv::Point> behind_edge;
  for (int v = 60; v < kH - 60; v += 4)
    for (int u = kW / 2 - 30; u < edge; ++u) {
      const Eigen::Vector3d d = pixelRay(camera_, u, v);
      const Eigen::Vector3d nd = n.cast<double>();
      const double t1 = nd.dot(Eigen::Vector3d(0, 0, 1)) / nd.dot(d);
      const Eigen::Vector3d t = refract(d, nd, 1.0 / 1.33);
      for (double s = 0.0; s < 4.0; s += 0.002) {
        const Eigen::Vector3d q = d * t1 + t * s;
        const int uq = int(std::lround(camera_.project(q).x()));
        if (uq >= kW) break;
        const double zs = uq >= edge ? 1.5 : 3.0;
        if (q.z() >= zs) {
          if (zs < 2.0 && q.z() > 1.7) behind_edge.emplace_back(u, v);
          break;
        }
      }
    }
  ASSERT_GT(behind_edge.size(), 20u) << "fixture: no refracted ray passes behind the box edge";
  CompositorParams p = refractionOnly();
  const cv::Mat biased = render(frame, depth, &wedge, p);
  p.discontinuity_bias = false;
  const cv::Mat unbiased = render(frame, depth, &wedge, p);
  int far = 0, near_unbiased = 0;
  for (const cv::Point& q : behind_edge) {
    const cv::Vec3b b = biased.at<cv::Vec3b>(q), ub = unbiased.at<cv::Vec3b>(q);
    far += (std::abs(b[0] - 0) <= 2 && std::abs(b[1] - 200) <= 2);
    near_unbiased += ub[0] > ub[1];
  }
  EXPECT_EQ(far, int(behind_edge.size())) << "biased: far-side (wall) colour expected";
  // Without the bias the same rays take the box's colour: the test can tell them apart.
  EXPECT_GT(near_unbiased, int(behind_edge.size()) / 2);
  std::printf("discontinuity: %zu pixels, %d far side with bias, %d near side without\n", behind_edge.size(), far,
              near_unbiased);
}

// A box of uniform smoke (no scattering): the video is attenuated by exp(-sigma * length),
// length ending at the scene where the scene is inside the box.
TEST_F(CompositorTest, UniformSmokeAttenuatesByBeerLambert) {
  cv::Mat frame(kH, kW, CV_8UC3, cv::Scalar(200, 220, 240));
  cv::Mat1f depth(kH, kW, 3.f);
  depth.rowRange(0, kH / 2).setTo(1.3f);  // top half: the scene is inside the smoke box
  const float voxel = 0.02f, rho = 2.f, zf = 1.0f, zb = 1.6f;
  // Cell-centred: the box [zf, zb] holds voxel centres zf + voxel/2 ... zb - voxel/2.
  const VoxelGrid box = makeGrid({-0.59f, -0.43f, zf + voxel / 2}, {0.59f, 0.43f, zb - voxel / 2}, voxel, "density",
                                 0.f, [&](const Eigen::Vector3f&) { return rho; });
  CompositorParams p;
  p.smoke_extinction = 0.75f;  // sigma = 1.5 / m
  p.smoke_albedo = 0.f;
  p.smoke_ambient = 0.f;
  const cv::Mat out = render(frame, depth, &box, p);
  double max_rel = 0;
  int n = 0;
  for (int v = 10; v < kH - 10; v += 5)
    for (int u = 30; u < kW - 30; u += 5) {
      if (std::abs(v - kH / 2) < 3) continue;
      const Eigen::Vector3d d = pixelRay(camera_, u, v);
      const double zend = std::min<double>(zb, depth(v, u));
      // Only rays entering through the front face and leaving through the back or the scene.
      const Eigen::Vector3d pe = d * (zend / d.z());
      if (std::abs(pe.x()) > 0.55 || std::abs(pe.y()) > 0.39) continue;
      const double T = std::exp(-p.smoke_extinction * rho * (zend - zf) / d.z());
      const cv::Vec3b c = out.at<cv::Vec3b>(v, u), s = frame.at<cv::Vec3b>(v, u);
      for (int k = 0; k < 3; ++k) max_rel = std::max(max_rel, std::abs(c[k] / (s[k] * T) - 1.0));
      ++n;
    }
  EXPECT_GT(n, 300);
  EXPECT_LE(max_rel, 0.02);
  std::printf("smoke: max relative Beer-Lambert error %.4f over %d pixels\n", max_rel, n);
  // With scattering the smoke adds light: brighter than pure absorption where the frame is dark.
  cv::Mat dark(kH, kW, CV_8UC3, cv::Scalar(10, 10, 10));
  p.smoke_albedo = 0.9f;
  const cv::Mat lit = render(dark, depth, &box, p);
  EXPECT_GT(lit.at<cv::Vec3b>(3 * kH / 4, kW / 2)[0], 40);
}

// Single scattering in a uniform smoke box lit from straight above (camera -y), black
// background: radiance = integral of T_view * sigma * albedo * T_light, with T_light =
// exp(-sigma * depth below the box's top face). Integrated here finely, compared within 2 %
// (8-bit output: ~0.7 % at these levels).
TEST_F(CompositorTest, SingleScatteringMatchesTheIntegral) {
  cv::Mat black(kH, kW, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Mat1f depth(kH, kW, 3.f);
  const float voxel = 0.02f, rho = 1.5f, zf = 1.0f, zb = 1.6f, top = -0.3f;
  const VoxelGrid box = makeGrid({-0.59f, top + voxel / 2, zf + voxel / 2}, {0.59f, 0.43f, zb - voxel / 2}, voxel,
                                 "density", 0.f, [&](const Eigen::Vector3f&) { return rho; });
  CompositorParams p;
  p.smoke_extinction = 1.f;
  p.smoke_albedo = 0.9f;
  p.smoke_ambient = 0.f;
  p.smoke_rgb = Eigen::Vector3f::Ones();
  p.light_rgb = Eigen::Vector3f::Ones();
  p.light_direction = Eigen::Vector3f(0.f, -1.f, 0.f);
  const cv::Mat out = render(black, depth, &box, p);
  double max_rel = 0;
  int n = 0;
  for (int v = kH / 2 - 20; v <= kH / 2 + 40; v += 10)
    for (int u = kW / 2 - 30; u <= kW / 2 + 30; u += 10) {
      const Eigen::Vector3d d = pixelRay(camera_, u, v);
      const double t0 = zf / d.z(), t1 = zb / d.z(), ds = 1e-4;
      double radiance = 0;
      for (double t = t0 + ds / 2; t < t1; t += ds) {
        const double below_top = (d * t).y() - top;
        radiance += std::exp(-rho * (t - t0)) * rho * p.smoke_albedo * std::exp(-rho * below_top) * ds;
      }
      const double got = out.at<cv::Vec3b>(v, u)[1] / 255.0;
      max_rel = std::max(max_rel, std::abs(got / radiance - 1.0));
      ++n;
    }
  EXPECT_LE(max_rel, 0.02);
  std::printf("single scattering: max relative error %.4f over %d pixels\n", max_rel, n);
}

// A liquid given as a surface mesh (through meshToLevelSet) renders like the analytic level set.
TEST_F(CompositorTest, SurfaceMeshRendersLikeItsLevelSet) {
  const cv::Mat frame = rampFrame();
  const cv::Mat1f depth(kH, kW, 3.f);
  const Eigen::Vector3f c(0.f, 0.f, 2.f);
  const float r = 0.45f, voxel = 0.02f;
  VoxelGrid from_mesh;
  ASSERT_EQ(fiv::render::meshToLevelSet(fiv::makeEllipsoid(c, Eigen::Vector3f::Constant(r), 48, 96), voxel, 3,
                                        &from_mesh), "");
  const VoxelGrid exact = makeGrid({-0.6f, -0.6f, 1.4f}, {0.6f, 0.6f, 2.6f}, voxel, "level_set", 3 * voxel,
                                   [&](const Eigen::Vector3f& p) { return (p - c).norm() - r; });
  const cv::Mat a = render(frame, depth, &from_mesh, CompositorParams());
  const cv::Mat b = render(frame, depth, &exact, CompositorParams());
  cv::Mat diff, big;
  cv::absdiff(a, b, diff);
  const double mean = cv::mean(diff.reshape(1))[0];
  cv::inRange(diff, cv::Scalar(11, 11, 11), cv::Scalar(255, 255, 255), big);  // all channels off by > 10
  cv::Mat shown, changed;
  cv::absdiff(b, frame, shown);
  cv::inRange(shown, cv::Scalar(3, 0, 0), cv::Scalar(255, 255, 255), changed);
  EXPECT_GT(cv::countNonZero(changed), 3000) << "the ball must show";
  EXPECT_LT(mean, 1.0);
  EXPECT_LT(cv::countNonZero(big), kW * kH / 200);
  std::printf("mesh vs exact level set: mean |diff| %.3f grey, %d pixels off by > 10\n", mean, cv::countNonZero(big));
}

TEST_F(CompositorTest, BadInputIsAnErrorNotACrash) {
  const cv::Mat frame = rampFrame();
  const VoxelGrid ball = makeGrid({-0.5f, -0.5f, 1.5f}, {0.5f, 0.5f, 2.5f}, 0.05f, "level_set", 0.1f,
                                  [](const Eigen::Vector3f& p) { return (p - Eigen::Vector3f(0, 0, 2)).norm() - 0.4f; });
  FluidVolume fluid;
  fluid.grid = &ball;
  cv::Mat out;
  std::string err;
  // Depth map of the wrong size.
  EXPECT_FALSE(compositor_->render(frame, cv::Mat1f(kH / 2, kW / 2, 2.f), camera_, fluid, CompositorParams(), &out, &err));
  EXPECT_NE(err.find("depth"), std::string::npos) << err;
  EXPECT_EQ(maxAbsDiff(out, frame), 0.0) << "on error the frame passes through";
  // A grid with NaN.
  VoxelGrid nan_grid = ball;
  nan_grid.data[17] = std::numeric_limits<float>::quiet_NaN();
  fluid.grid = &nan_grid;
  EXPECT_FALSE(compositor_->render(frame, cv::Mat(), camera_, fluid, CompositorParams(), &out, &err));
  EXPECT_NE(err.find("non-finite"), std::string::npos) << err;
  // Unknown quantity, wrong frame type, camera of another size, invalid params.
  VoxelGrid temp = ball;
  temp.quantity = "temperature";
  fluid.grid = &temp;
  EXPECT_FALSE(compositor_->render(frame, cv::Mat(), camera_, fluid, CompositorParams(), &out, &err));
  fluid.grid = &ball;
  EXPECT_FALSE(compositor_->render(cv::Mat1b(kH, kW), cv::Mat(), camera_, fluid, CompositorParams(), &out, &err));
  StereoCamera other = camera_;
  other.width = 640;
  EXPECT_FALSE(compositor_->render(frame, cv::Mat(), other, fluid, CompositorParams(), &out, &err));
  CompositorParams bad;
  bad.ior = 0.5f;
  EXPECT_FALSE(compositor_->render(frame, cv::Mat(), camera_, fluid, bad, &out, &err));
  EXPECT_NE(err.find("ior"), std::string::npos) << err;
  EXPECT_TRUE(CompositorParams().validate().empty());
}

// No EGL vendor at all (GLVND pointed at a missing vendor file, in a fresh process): create()
// fails with a message that names what is missing.
TEST(CompositorNoDisplay, ClearErrorWhenNoEglIsAvailable) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/fiv_no_vendor.json", 1);
        std::string err;
        auto c = Compositor::create(&err);
        std::fprintf(stderr, "%s\n", err.c_str());
        std::exit(c ? 1 : 0);
      },
      ::testing::ExitedWithCode(0), "EGL.*(Mesa|libegl-mesa0)");
}

}  // namespace
