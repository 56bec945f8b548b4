#include "fluid_in_video/render/compositor.h"
#include "fluid_in_video/render/continued_faces.h"
#include "fluid_in_video/render/empty_space.h"

#include "egl_context.h"
#include "shaders.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <vector>

namespace fiv {
namespace render {

std::string CompositorParams::validate() const {
  std::ostringstream e;
  auto finite3 = [](const Eigen::Vector3f& v) { return v.allFinite(); };
  if (!(ior >= 1.f) || !std::isfinite(ior)) e << "ior must be >= 1, is " << ior;
  else if (!finite3(absorption) || (absorption.array() < 0.f).any()) e << "absorption must be >= 0 (1/m)";
  else if (!(reflection_scale >= 0.f && reflection_scale <= 1.f)) e << "reflection_scale must be in [0,1]";
  else if (!(specular >= 0.f) || !(shininess > 0.f)) e << "specular must be >= 0 and shininess > 0";
  else if (max_trace_steps < 1 || max_march_steps < 1 || bisection_steps < 0) e << "step counts must be positive";
  else if (!(min_step_voxels > 0.f)) e << "min_step_voxels must be > 0";
  else if (max_internal_bounces < 0) e << "max_internal_bounces must be >= 0";
  else if (!(march_step > 0.f) || !std::isfinite(march_step)) e << "march_step must be > 0 (m)";
  else if (!(march_step_px > 0.f) || !std::isfinite(march_step_px)) e << "march_step_px must be > 0 (px)";
  else if (!(discontinuity_threshold > 0.f)) e << "discontinuity_threshold must be > 0 (m)";
  else if (!(far_side_offset_px >= 0.f)) e << "far_side_offset_px must be >= 0";
  else if (!(near_plane > 0.f)) e << "near_plane must be > 0 (m)";
  else if (!(continued_fade >= 0.f) || !std::isfinite(continued_fade)) e << "continued_fade must be >= 0 (m)";
  else if (!(smoke_extinction >= 0.f) || !std::isfinite(smoke_extinction)) e << "smoke_extinction must be >= 0";
  else if (!(smoke_albedo >= 0.f && smoke_albedo <= 1.f)) e << "smoke_albedo must be in [0,1]";
  else if (!(smoke_ambient >= 0.f) || !finite3(smoke_rgb) || (smoke_rgb.array() < 0.f).any())
    e << "smoke_ambient and smoke_rgb must be >= 0";
  else if (!(smoke_step_voxels > 0.f)) e << "smoke_step_voxels must be > 0";
  else if (smoke_light_resolution < 1) e << "smoke_light_resolution must be >= 1";
  else if (!finite3(light_direction) || light_direction.norm() < 1e-6f) e << "light_direction must be a non-zero vector";
  else if (!finite3(light_rgb) || (light_rgb.array() < 0.f).any()) e << "light_rgb must be >= 0";
  return e.str();
}

namespace {

GLuint compile(GLenum type, const std::string& src, std::string* log) {
  GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char buf[4096];
    glGetShaderInfoLog(s, sizeof(buf), nullptr, buf);
    *log += buf;
    glDeleteShader(s);
    return 0;
  }
  return s;
}

GLuint link(std::initializer_list<GLuint> shaders, std::string* log) {
  GLuint p = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(p, s);
  glLinkProgram(p);
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char buf[4096];
    glGetProgramInfoLog(p, sizeof(buf), nullptr, buf);
    *log += buf;
    glDeleteProgram(p);
    return 0;
  }
  return p;
}

// Uniform setters by name (a missing uniform, optimised out, is ignored as GL does).
struct Uniforms {
  GLuint prog;
  GLint loc(const char* n) const { return glGetUniformLocation(prog, n); }
  void i(const char* n, int v) const { glUniform1i(loc(n), v); }
  void f(const char* n, float v) const { glUniform1f(loc(n), v); }
  void v2(const char* n, float a, float b) const { glUniform2f(loc(n), a, b); }
  void v3(const char* n, const Eigen::Vector3f& v) const { glUniform3f(loc(n), v.x(), v.y(), v.z()); }
  void v4(const char* n, float a, float b, float c, float d) const { glUniform4f(loc(n), a, b, c, d); }
  void m3(const char* n, const Eigen::Matrix3f& m) const { glUniformMatrix3fv(loc(n), 1, GL_FALSE, m.data()); }
};

}  // namespace

struct Compositor::Impl {
  std::unique_ptr<EglContext> egl;
  std::mutex mutex;
  // liquid: the hierarchical march; liquid_fixed: the fixed one; liquid_mask: the pixels whose ray meets the liquid
  GLuint liquid = 0, liquid_fixed = 0, liquid_mask = 0, smoke = 0, light = 0;
  GLuint vao = 0, fbo = 0, fbo_frame = 0, rb_stencil = 0;
  GLuint tex_frame = 0, tex_depth = 0, tex_grid = 0, tex_light = 0, tex_out = 0, tex_out_depth = 0, tex_hit = 0,
         tex_skip = 0;
  int out_w = 0, out_h = 0;
  Eigen::Vector3i light_dims = Eigen::Vector3i::Zero();
  std::vector<std::vector<float>> depth_levels;  // min-depth pyramid, level 0 = the padded depth map

  bool init(std::string* error) {
    std::string log;
    const std::string common = shaders::kCommon;
    for (GLuint* prog : {&liquid, &liquid_fixed, &liquid_mask}) {
      GLuint vs = compile(GL_VERTEX_SHADER, shaders::kVertex, &log);
      const bool mask = prog == &liquid_mask;
      const std::string defines = std::string("#define FIV_HIERARCHICAL_MARCH ") + (prog == &liquid_fixed ? "0" : "1") +
                                  "\n#define FIV_MASK_PASS " + (mask ? "1" : "0") + "\n#define FIV_MISS " +
                                  (mask ? "discard" : "return") + "\n";
      GLuint fl = compile(GL_FRAGMENT_SHADER, common + defines + shaders::kLiquid, &log);
      if (vs && fl) *prog = link({vs, fl}, &log);
    }
    GLuint vs = compile(GL_VERTEX_SHADER, shaders::kVertex, &log);
    GLuint fs = compile(GL_FRAGMENT_SHADER, common + shaders::kSmoke, &log);
    if (vs && fs) smoke = link({vs, fs}, &log);
    GLuint cs = compile(GL_COMPUTE_SHADER, shaders::kLightCompute, &log);
    if (cs) light = link({cs}, &log);
    if (!liquid || !liquid_fixed || !liquid_mask || !smoke || !light) {
      *error = "shader build failed on " + egl->info().summary() + ": " + log;
      return false;
    }
    glGenVertexArrays(1, &vao);
    glGenFramebuffers(1, &fbo);
    glGenFramebuffers(1, &fbo_frame);
    glGenRenderbuffers(1, &rb_stencil);
    GLuint t[8];
    glGenTextures(8, t);
    tex_frame = t[0], tex_depth = t[1], tex_grid = t[2], tex_light = t[3], tex_out = t[4], tex_out_depth = t[5];
    tex_hit = t[6], tex_skip = t[7];
    auto params2d = [](GLuint tex, GLint filter) {
      glBindTexture(GL_TEXTURE_2D, tex);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter == GL_LINEAR ? GL_LINEAR : GL_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    };
    params2d(tex_frame, GL_LINEAR);
    params2d(tex_depth, GL_NEAREST_MIPMAP_NEAREST);
    params2d(tex_out, GL_NEAREST);
    params2d(tex_out_depth, GL_NEAREST);
    params2d(tex_hit, GL_NEAREST);
    // The grid is clamped to its border (= background, as VoxelGrid::sample does); the light
    // volume to its edge cells (a border value would leak unshadowed light into the faces).
    for (GLuint tex : {tex_grid, tex_light}) {
      glBindTexture(GL_TEXTURE_3D, tex);
      glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTexParameteri(GL_TEXTURE_3D, w, tex == tex_grid ? GL_CLAMP_TO_BORDER : GL_CLAMP_TO_EDGE);
    }
    glBindTexture(GL_TEXTURE_3D, tex_skip);  // read by texelFetch only
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
      std::ostringstream s;
      s << "GL error 0x" << std::hex << err << " while creating GL objects";
      *error = s.str();
      return false;
    }
    return true;
  }

  void uploadDepth(const cv::Mat& depth, int w, int h);
  bool draw(const cv::Mat& frame, const cv::Mat& depth, const StereoCamera& cam, const FluidVolume& fluid,
            const CompositorParams& p, bool is_smoke, cv::Mat* out, cv::Mat* fluid_depth, std::string* error);
};

Compositor::Compositor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Compositor::~Compositor() {
  if (!impl_ || !impl_->egl) return;
  std::string ignored;
  if (impl_->egl->makeCurrent(&ignored)) {
    GLuint t[8] = {impl_->tex_frame, impl_->tex_depth, impl_->tex_grid, impl_->tex_light, impl_->tex_out,
                   impl_->tex_out_depth, impl_->tex_hit, impl_->tex_skip};
    glDeleteTextures(8, t);
    glDeleteFramebuffers(1, &impl_->fbo);
    glDeleteFramebuffers(1, &impl_->fbo_frame);
    glDeleteRenderbuffers(1, &impl_->rb_stencil);
    glDeleteVertexArrays(1, &impl_->vao);
    glDeleteProgram(impl_->liquid);
    glDeleteProgram(impl_->liquid_fixed);
    glDeleteProgram(impl_->liquid_mask);
    glDeleteProgram(impl_->smoke);
    glDeleteProgram(impl_->light);
    impl_->egl->release();
  }
}

std::unique_ptr<Compositor> Compositor::create(std::string* error, EglPlatform platform) {
  std::string err;
  auto impl = std::make_unique<Impl>();
  impl->egl = EglContext::create(platform, &err);
  if (!impl->egl) {
    if (error) *error = err;
    return nullptr;
  }
  if (!impl->egl->makeCurrent(&err) || !impl->init(&err)) {
    impl->egl->release();
    if (error) *error = err;
    return nullptr;
  }
  impl->egl->release();
  return std::unique_ptr<Compositor>(new Compositor(std::move(impl)));
}

const BackendInfo& Compositor::backend() const { return impl_->egl->info(); }

bool Compositor::render(const cv::Mat& frame_rgb, const cv::Mat& scene_depth, const StereoCamera& camera,
                        const FluidVolume& fluid, const CompositorParams& params, cv::Mat* composite,
                        std::string* error) {
  return render(frame_rgb, scene_depth, camera, fluid, params, composite, nullptr, error);
}

bool Compositor::render(const cv::Mat& frame_rgb, const cv::Mat& scene_depth, const StereoCamera& camera,
                        const FluidVolume& fluid, const CompositorParams& params, cv::Mat* composite,
                        cv::Mat* fluid_depth, std::string* error) {
  if (fluid_depth && !frame_rgb.empty())
    fluid_depth->create(frame_rgb.size(), CV_32FC1), fluid_depth->setTo(std::numeric_limits<float>::quiet_NaN());
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    if (!frame_rgb.empty() && composite) frame_rgb.copyTo(*composite);
    if (fluid_depth && !frame_rgb.empty()) fluid_depth->setTo(std::numeric_limits<float>::quiet_NaN());
    return false;
  };
  if (!composite) return fail("no output Mat");
  if (frame_rgb.empty() || frame_rgb.type() != CV_8UC3) return fail("frame must be a non-empty CV_8UC3 (rgb8) image");
  if (!scene_depth.empty() && scene_depth.type() != CV_32FC1) return fail("scene depth must be CV_32FC1 (metres)");
  if (!scene_depth.empty() && scene_depth.size() != frame_rgb.size()) {
    std::ostringstream s;
    s << "scene depth is " << scene_depth.cols << "x" << scene_depth.rows << " but the frame is " << frame_rgb.cols
      << "x" << frame_rgb.rows;
    return fail(s.str());
  }
  if (!(camera.fx > 0 && camera.fy > 0) || camera.width != frame_rgb.cols || camera.height != frame_rgb.rows) {
    std::ostringstream s;
    s << "camera (fx " << camera.fx << ", fy " << camera.fy << ", " << camera.width << "x" << camera.height
      << ") does not describe the " << frame_rgb.cols << "x" << frame_rgb.rows << " frame";
    return fail(s.str());
  }
  const std::string perr = params.validate();
  if (!perr.empty()) return fail("params: " + perr);
  const VoxelGrid* g = fluid.grid;
  if (!g || g->data.empty() || g->size() == 0) {  // no fluid: the frame itself
    frame_rgb.copyTo(*composite);
    return true;
  }
  const std::string gerr = g->validate();
  if (!gerr.empty()) return fail("fluid grid: " + gerr);
  const bool is_smoke = g->quantity == "density";
  if (!is_smoke && g->quantity != "level_set")
    return fail("fluid grid quantity '" + g->quantity + "' is neither 'level_set' nor 'density'");
  std::size_t bad = 0;
  for (float v : g->data) bad += !std::isfinite(v);
  if (bad || !std::isfinite(g->background) || !g->origin.allFinite()) {
    std::ostringstream s;
    s << "fluid grid has " << bad << " non-finite values" << (std::isfinite(g->background) ? "" : " and a non-finite background");
    return fail(s.str());
  }
  if (!fluid.rotation.allFinite() || !fluid.translation.allFinite() ||
      (fluid.rotation.transpose() * fluid.rotation - Eigen::Matrix3f::Identity()).norm() > 1e-3f)
    return fail("grid-to-camera rotation is not a rotation");

  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::string err;
  if (!impl_->egl->makeCurrent(&err)) return fail(err);
  const bool ok = impl_->draw(frame_rgb, scene_depth, camera, fluid, params, is_smoke, composite, fluid_depth, &err);
  impl_->egl->release();
  if (!ok) return fail(err);
  return true;
}

// Level 0: the depth map (unknown -> 1e30) padded to whole blocks of the coarsest level; level L:
// the minimum over 2^L x 2^L pixels, so that a ray in front of a level-L texel is in front of
// every pixel it covers.
void Compositor::Impl::uploadDepth(const cv::Mat& depth, int w, int h) {
  const int levels = std::clamp(int(std::floor(std::log2(double(std::max(w, h))))) - 3, 0, 7);
  const int block = 1 << levels;
  const int w0 = (w + block - 1) / block * block, h0 = (h + block - 1) / block * block;
  depth_levels.resize(levels + 1);
  depth_levels[0].assign(static_cast<std::size_t>(w0) * h0, 1e30f);
  if (!depth.empty()) {
    for (int y = 0; y < h; ++y) {
      const float* z = depth.ptr<float>(y);
      float* dst = depth_levels[0].data() + static_cast<std::size_t>(y) * w0;
      for (int x = 0; x < w; ++x)
        if (std::isfinite(z[x]) && z[x] > 0.f) dst[x] = z[x];
      std::fill(dst + w, dst + w0, dst[w - 1]);
    }
    // The padding repeats the last row and column: a 2x2 gather at the image's edge reads what a
    // clamped index would, and a block that holds an image pixel keeps its minimum.
    for (int y = h; y < h0; ++y)
      std::copy_n(depth_levels[0].data() + static_cast<std::size_t>(h - 1) * w0, w0,
                  depth_levels[0].data() + static_cast<std::size_t>(y) * w0);
  }
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, tex_depth);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, w0, h0, 0, GL_RED, GL_FLOAT, depth_levels[0].data());
  for (int l = 1; l <= levels; ++l) {
    const int pw = w0 >> (l - 1), lw = w0 >> l, lh = h0 >> l;
    const std::vector<float>& src = depth_levels[l - 1];
    std::vector<float>& dst = depth_levels[l];
    dst.resize(static_cast<std::size_t>(lw) * lh);
    for (int y = 0; y < lh; ++y)
      for (int x = 0; x < lw; ++x) {
        const float* a = src.data() + static_cast<std::size_t>(2 * y) * pw + 2 * x;
        dst[static_cast<std::size_t>(y) * lw + x] = std::min(std::min(a[0], a[1]), std::min(a[pw], a[pw + 1]));
      }
    glTexImage2D(GL_TEXTURE_2D, l, GL_R32F, lw, lh, 0, GL_RED, GL_FLOAT, dst.data());
  }
}

namespace {

// Grid-frame box outside which the liquid level set is air (unbounded across a continued face):
// one voxel around the cells at or below zero, where the trilinear field can reach zero. False
// when no cell is liquid (and the background is air: nothing to draw).
bool liquidBox(const VoxelGrid& g, const std::array<bool, 6>& extend, Eigen::Vector3f* lo, Eigen::Vector3f* hi) {
  if (g.background <= 0.f) {  // liquid outside the grid: the whole box, continued or not
    *lo = g.origin - Eigen::Vector3f::Constant(g.voxel_size);
    *hi = g.origin + g.voxel_size * g.dims.cast<float>();
    return true;
  }
  Eigen::Vector3i mn = g.dims, mx = Eigen::Vector3i::Constant(-1);
  for (int z = 0; z < g.dims.z(); ++z)
    for (int y = 0; y < g.dims.y(); ++y) {
      const float* row = g.data.data() + g.index(0, y, z);
      for (int x = 0; x < g.dims.x(); ++x)
        if (row[x] <= 0.f) mn = mn.cwiseMin(Eigen::Vector3i(x, y, z)), mx = mx.cwiseMax(Eigen::Vector3i(x, y, z));
    }
  if (mx.x() < 0) return false;
  *lo = g.origin + g.voxel_size * (mn.cast<float>() - Eigen::Vector3f::Ones());
  *hi = g.origin + g.voxel_size * (mx.cast<float>() + Eigen::Vector3f::Ones());
  for (int a = 0; a < 3; ++a) {
    if (extend[2 * a] && mn[a] == 0) (*lo)[a] = -1e30f;
    if (extend[2 * a + 1] && mx[a] == g.dims[a] - 1) (*hi)[a] = 1e30f;
  }
  return true;
}

// Pixels (x, y, width, height) that hold every pixel whose ray can meet the grid-frame box [lo, hi]:
// the rectangle around its corners' projections, one pixel wider on each side (rounding of the
// shader's rays); the whole frame when a corner is not in front of the camera or the box is
// unbounded (a continued face).
std::array<int, 4> boxScreenRect(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const FluidVolume& fluid,
                                 const StereoCamera& cam, float near_plane) {
  const std::array<int, 4> all = {0, 0, cam.width, cam.height};
  if ((lo.array().abs() > 1e6f).any() || (hi.array().abs() > 1e6f).any()) return all;
  double u0 = 1e30, u1 = -1e30, v0 = 1e30, v1 = -1e30;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f g((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d pc = (fluid.rotation * g + fluid.translation).cast<double>();
    if (!(pc.z() > near_plane)) return all;
    const double u = cam.fx * pc.x() / pc.z() + cam.cx, v = cam.fy * pc.y() / pc.z() + cam.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const int x0 = int(std::clamp(std::floor(u0) - 1.0, 0.0, double(cam.width)));
  const int x1 = int(std::clamp(std::ceil(u1) + 2.0, 0.0, double(cam.width)));
  const int y0 = int(std::clamp(std::floor(v0) - 1.0, 0.0, double(cam.height)));
  const int y1 = int(std::clamp(std::ceil(v1) + 2.0, 0.0, double(cam.height)));
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace

bool Compositor::Impl::draw(const cv::Mat& frame, const cv::Mat& depth, const StereoCamera& cam,
                            const FluidVolume& fluid, const CompositorParams& p, bool is_smoke, cv::Mat* out,
                            cv::Mat* fluid_depth, std::string* error) {
  VoxelGrid continued;
  const VoxelGrid& g = !is_smoke && continuedFaceEdges(*fluid.grid, p.extend_faces, &continued, p.continued_fade) ? continued : *fluid.grid;
  const int w = frame.cols, h = frame.rows;
  Eigen::Vector3f box_lo, box_hi;
  if (!is_smoke && !liquidBox(g, p.extend_faces, &box_lo, &box_hi)) {  // no liquid: the frame itself
    frame.copyTo(*out);
    return true;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);

  // Frame (RGB -> RGBA8) and scene depth.
  const cv::Mat rgb = frame.isContinuous() ? frame : frame.clone();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, tex_frame);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
  uploadDepth(depth, w, h);

  // Fluid grid, border = background so that it matches VoxelGrid::sample().
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_3D, tex_grid);
  const float border[4] = {g.background, g.background, g.background, g.background};
  glTexParameterfv(GL_TEXTURE_3D, GL_TEXTURE_BORDER_COLOR, border);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, g.dims.x(), g.dims.y(), g.dims.z(), 0, GL_RED, GL_FLOAT, g.data.data());

  // Output targets: colour and the liquid's depth.
  if (out_w != w || out_h != h) {
    glBindTexture(GL_TEXTURE_2D, tex_out);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glBindTexture(GL_TEXTURE_2D, tex_out_depth);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, w, h, 0, GL_RED, GL_FLOAT, nullptr);
    glBindTexture(GL_TEXTURE_2D, tex_hit);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_out, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, tex_out_depth, 0);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_stencil);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, rb_stencil);
    const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, bufs);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      *error = "framebuffer incomplete";
      out_w = out_h = 0;
      return false;
    }
    out_w = w, out_h = h;
  }

  const Eigen::Matrix3f c2g = fluid.rotation.transpose();
  const Eigen::Vector3f c2gt = -(c2g * fluid.translation);
  const Eigen::Vector3f light_cam = p.light_direction.normalized();
  const Eigen::Vector3f dims = g.dims.cast<float>();

  if (is_smoke) {  // light transmittance volume, at most smoke_light_resolution cells per axis
    const float cap = float(p.smoke_light_resolution);
    const Eigen::Vector3i ldims = (dims / std::max(1.f, dims.maxCoeff() / cap)).array().ceil().cast<int>().cwiseMax(1);
    if (light_dims != ldims) {
      glActiveTexture(GL_TEXTURE3);
      glBindTexture(GL_TEXTURE_3D, tex_light);
      glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, ldims.x(), ldims.y(), ldims.z(), 0, GL_RED, GL_FLOAT, nullptr);
      light_dims = ldims;
    }
    const float step_vox = std::max(1.f, dims.maxCoeff() / float(ldims.maxCoeff()));
    glUseProgram(light);
    Uniforms u{light};
    u.i("uGrid", 2);
    u.v3("uDims", dims);
    u.v3("uLDims", ldims.cast<float>());
    u.v3("uDirVox", (c2g * light_cam).normalized());
    u.f("uStepVox", step_vox);
    u.f("uExt", p.smoke_extinction);
    u.f("uVoxel", g.voxel_size);
    u.i("uMaxSteps", static_cast<int>(std::ceil((dims.norm() + 4.f) / step_vox)));
    glBindImageTexture(0, tex_light, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
    glDispatchCompute((ldims.x() + 3) / 4, (ldims.y() + 3) / 4, (ldims.z() + 3) / 4);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_3D, tex_light);
    // Trilinear samples differ from the background up to one voxel beyond the outer centres.
    box_lo = g.origin - Eigen::Vector3f::Constant(g.voxel_size);
    box_hi = g.origin + g.voxel_size * dims;
  }

  const GLuint prog = is_smoke ? smoke : p.hierarchical_march ? liquid : liquid_fixed;
  const auto use = [&](GLuint program) {
    glUseProgram(program);
    Uniforms u{program};
    u.i("uFrame", 0);
    u.i("uDepth", 1);
    u.i("uMaxLevel", int(depth_levels.size()) - 1);
    u.i("uGrid", 2);
    u.v4("uIntr", float(cam.fx), float(cam.fy), float(cam.cx), float(cam.cy));
    u.v2("uSize", float(w), float(h));
    u.m3("uC2G", c2g);
    u.v3("uC2Gt", c2gt);
    u.m3("uG2C", fluid.rotation);
    u.v3("uOrigin", g.origin);
    u.f("uVoxel", g.voxel_size);
    u.v3("uDims", dims);
    u.v3("uBoxMin", box_lo);
    u.v3("uBoxMax", box_hi);
    // A continued face clamps the texture coordinate to its edge cells' centres.
    Eigen::Vector3f tc_lo = Eigen::Vector3f::Constant(-1e30f), tc_hi = Eigen::Vector3f::Constant(1e30f);
    for (int a = 0; a < 3 && !is_smoke; ++a) {
      if (p.extend_faces[2 * a]) tc_lo[a] = 0.5f / dims[a];
      if (p.extend_faces[2 * a + 1]) tc_hi[a] = 1.f - 0.5f / dims[a];
    }
    u.v3("uTcLo", tc_lo);
    u.v3("uTcHi", tc_hi);
    u.f("uNear", p.near_plane);
    u.v3("uLightDir", light_cam);
    u.v3("uLightRGB", p.light_rgb);
    if (is_smoke) {
      u.i("uLight", 3);
      u.f("uExt", p.smoke_extinction);
      u.f("uAlbedo", p.smoke_albedo);
      u.f("uAmbient", p.smoke_ambient);
      u.f("uStep", p.smoke_step_voxels * g.voxel_size);
      u.v3("uSmokeRGB", p.smoke_rgb);
    } else {
      u.f("uIor", p.ior);
      u.v3("uAbsorption", p.absorption);
      u.f("uReflScale", p.reflection_scale);
      u.f("uSpecular", p.specular);
      u.f("uShininess", p.shininess);
      u.i("uMaxTrace", p.max_trace_steps);
      u.f("uMinStep", p.min_step_voxels * g.voxel_size);
      u.f("uEps", 0.05f * g.voxel_size);
      u.i("uMaxBounces", p.max_internal_bounces);
      u.f("uMarchStep", p.march_step);
      u.f("uMarchPx", p.march_step_px);
      u.i("uMaxMarch", p.max_march_steps);
      u.i("uBisect", p.bisection_steps);
      u.i("uBias", p.discontinuity_bias ? 1 : 0);
      u.f("uDiscThr", p.discontinuity_threshold);
      u.f("uFarOffset", p.far_side_offset_px);
      if (program != liquid_mask) u.i("uHit", 4);
    }
  };
  // Every pixel first gets the frame and "no liquid" (what the shaders give a ray that misses the
  // box); the shaders then run only inside the box's screen rectangle (llvmpipe runs every
  // branch of a shader for every pixel it shades, an early return included).
  glDisable(GL_SCISSOR_TEST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_frame);
  glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_frame, 0);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
  const GLenum colour_only = GL_COLOR_ATTACHMENT0, both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(1, &colour_only);
  glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glDrawBuffers(2, both);
  const float no_liquid[4] = {0.f, 0.f, 0.f, 0.f};
  glClearBufferfv(GL_COLOR, 1, no_liquid);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  const std::array<int, 4> rect = boxScreenRect(box_lo, box_hi, fluid, cam, p.near_plane);
  glViewport(0, 0, w, h);
  glEnable(GL_SCISSOR_TEST);
  glScissor(rect[0], rect[1], rect[2], rect[3]);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindVertexArray(vao);
  if (rect[2] > 0 && rect[3] > 0 && !is_smoke) {
    // The pixels whose primary ray meets the liquid set the stencil (the others keep the frame and
    // "no liquid", what the full shader gives them); only those run the full shader, which on
    // llvmpipe costs every pixel it shades the same, hit or not.
    // The mask pass also keeps where each kept pixel's search ended (tex_hit, attached only for
    // it: the full pass samples it), so the full shader does not search again.
    // Its sphere tracing crosses empty space in brick-sized steps (the box is unbounded across a
    // continued face: every pixel's ray crosses it up to the scene).
    const EmptySpace skip = emptySpace(g, p.extend_faces);
    glActiveTexture(GL_TEXTURE5);
    glBindTexture(GL_TEXTURE_3D, tex_skip);
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, skip.dims.x(), skip.dims.y(), skip.dims.z(), 0, GL_RED, GL_FLOAT,
                 skip.distance.data());
    const GLint zero = 0;
    glStencilMask(0xFF);
    glClearBufferiv(GL_STENCIL, 0, &zero);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 1, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, tex_hit, 0);
    const GLenum hit_only[3] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, hit_only);
    use(liquid_mask);
    Uniforms{liquid_mask}.i("uSkip", 5);
    Uniforms{liquid_mask}.f("uSkipBrick", float(skip.brick));
    Uniforms{liquid_mask}.v3("uSkipLo", skip.lo);
    Uniforms{liquid_mask}.v3("uSkipHi", skip.hi);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, 0, 0);
    glDrawBuffers(2, both);
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D, tex_hit);
    glStencilFunc(GL_EQUAL, 1, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
    use(prog);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisable(GL_STENCIL_TEST);
  } else if (rect[2] > 0 && rect[3] > 0) {
    use(prog);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glDisable(GL_SCISSOR_TEST);
  out->create(h, w, CV_8UC3);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, out->data);
  if (fluid_depth && !is_smoke) {
    cv::Mat1f z(h, w);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, z.data);
    z.setTo(std::numeric_limits<float>::quiet_NaN(), z <= 0.f);
    *fluid_depth = z;
  }
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) {
    std::ostringstream s;
    s << "GL error 0x" << std::hex << e << " while rendering";
    *error = s.str();
    return false;
  }
  return true;
}

}  // namespace render
}  // namespace fiv
