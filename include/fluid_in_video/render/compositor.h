// Compositor (paper §6): renders a simulated liquid (level set) or smoke (density) into one
// video frame of the reference (left) camera, headless, with OpenGL 4.3 through EGL.
//
//   Compositor::create()  opens the EGL display: an EGL device (EGL_EXT_platform_device) that is
//                         hardware (an NVIDIA GPU) first, then Mesa's surfaceless platform
//                         (llvmpipe on CPU machines), then any remaining (software) EGL device.
//                         One code path for all of them; backend() says which one it got.
//   Compositor::render()  frame + scene depth + camera + fluid grid -> composite frame.
//
// Liquid: sphere tracing of the level set (3D texture, trilinear, background value outside the
// grid, so the surface is the same one VoxelGrid::sample() sees; across the faces named in
// extend_faces the grid's edge cells continue instead, so that liquid filling the domain up to an
// open side reads as going on past it, not as a wall of water). At the surface: Fresnel (exact
// dielectric, unpolarised) mix of a reflected and a refracted ray (Snell, index `ior`); the
// refracted ray is followed through the liquid (second refraction where it leaves it, total
// internal reflection handled) with Beer-Lambert absorption per colour channel. Reflected and
// refracted rays meet the scene as the paper does: march along the ray and compare the point's
// projective depth with the scene depth map, either exactly per pixel (each pixel a column of
// constant depth) and hierarchically over blocks of pixels (a min-depth pyramid), or in fixed
// screen-space steps refined by bisection; where the hit lands on a depth discontinuity instead
// of a surface, the colour is taken from the far side of it (bias to the background, not to a
// foreground edge). Colours are fetched from the video frame. Where the scene is nearer than the
// liquid the video pixel stays as is.
//
// Smoke: ray marching through the density grid (extinction = smoke_extinction * density, 1/m),
// single scattering of one directional light whose transmittance through the smoke is computed
// per voxel by a compute shader, plus an ambient term; the march stops at the scene depth.
//
// Only std, Eigen and OpenCV core in this header: EGL and GL stay in src/core/render.
#pragma once

#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <memory>
#include <string>

namespace fiv {
namespace render {

struct CompositorParams {
  // --- liquid surface (quantity "level_set": signed distance in metres, negative inside) ---
  float ior = 1.33f;                                        // index of refraction of the liquid (water 1.33)
  Eigen::Vector3f absorption{1.5f, 0.45f, 0.25f};           // 1/m per RGB channel, Beer-Lambert inside the liquid
  float reflection_scale = 1.f;                             // multiplies the Fresnel reflectance (1 = physical, 0 = refraction only)
  float specular = 0.35f;                                   // strength of the light's specular highlight (0 = none)
  float shininess = 300.f;                                  // Phong exponent of that highlight
  int max_trace_steps = 512;                                // sphere-tracing / in-liquid steps per ray
  float min_step_voxels = 0.25f;                            // voxels, smallest sphere-tracing step
  int max_internal_bounces = 3;                             // total internal reflections followed inside the liquid
  // Faces of the grid (grid frame: x-, x+, y-, y+, z-, z+) across which the liquid's edge cells
  // continue: the sides of a domain in fiv_world (z up), so that liquid filling the domain up to
  // an open side goes on past it (a real wall or floor there hides the continuation by its depth);
  // across a side face only the liquid resting on the bottom goes on (render/continued_faces.h).
  std::array<bool, 6> extend_faces{{true, true, true, true, false, false}};
  float continued_fade = 0.2f;  // m past a continued side face over which its edge goes over to a flat pool (0 = none)
  // --- ray / scene-depth-map intersection (paper §6) ---
  bool hierarchical_march = true;                           // exact per-pixel march over a min-depth pyramid; false: the
                                                            // fixed steps below, each hit refined by bisection
  float march_step_px = 2.f;                                // px, fixed march: the projection moves this much per step
  float march_step = 0.1f;                                  // m, fixed march: longest step (rays along the view direction)
  int max_march_steps = 400;                                // steps per secondary ray (then: colour where the ray left)
  int bisection_steps = 6;                                  // refinements of a surface crossing (false position) and of a
                                                            // fixed-march hit (bisection)
  bool discontinuity_bias = true;                           // take the far side's colour at depth discontinuities
  float discontinuity_threshold = 0.1f;                     // m, depth jump treated as a discontinuity
  float far_side_offset_px = 1.5f;                          // px, how far into the far side the colour is fetched
  float near_plane = 0.01f;                                 // m, rays closer to the camera plane end
  // --- smoke (quantity "density", 1/m) ---
  float smoke_extinction = 1.f;                             // multiplies the density to give extinction (1/m)
  float smoke_albedo = 0.8f;                                // scattering / extinction, 0..1
  Eigen::Vector3f smoke_rgb{0.9f, 0.9f, 0.92f};             // 0..1, scattering colour
  float smoke_ambient = 0.25f;                              // 0..1, ambient light fraction (unshadowed)
  float smoke_step_voxels = 0.5f;                           // voxels, ray-marching step
  int smoke_light_resolution = 64;                          // cells per axis (at most) of the light transmittance volume
  // --- light (both), in the left camera frame (x right, y down, z forward) ---
  Eigen::Vector3f light_direction{0.3f, -1.f, -0.3f};       // towards the light (normalised internally)
  Eigen::Vector3f light_rgb{1.f, 1.f, 1.f};                 // 0..1 per channel (radiance scale)

  // Empty when usable, else the first problem.
  std::string validate() const;
};

// The fluid of this frame: a dense grid in its own frame and the grid frame's pose in the left
// camera frame (p_camera = rotation * p_grid + translation).
struct FluidVolume {
  const VoxelGrid* grid = nullptr;  // quantity "level_set" (liquid) or "density" (smoke); null = no fluid
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
};

// Which EGL platform and OpenGL implementation the compositor runs on.
struct BackendInfo {
  std::string platform;        // "EGL device (hardware)", "Mesa surfaceless", "EGL device (software)"
  std::string device;          // the EGL device's extensions / DRM file, when a device was used
  std::string gl_vendor, gl_renderer, gl_version;
  bool hardware = false;       // false for Mesa's llvmpipe / software devices
  std::string summary() const;
};

// Which EGL platforms create() may try.
enum class EglPlatform {
  kAuto,         // hardware EGL device, then Mesa surfaceless, then software EGL device
  kDevice,       // EGL devices only (hardware first)
  kSurfaceless,  // Mesa surfaceless only
};
// "auto" / "device" / "surfaceless"; false for anything else.
bool parseEglPlatform(const std::string& name, EglPlatform* platform);

class Compositor {
 public:
  // Opens a headless EGL display and an OpenGL 4.3+ core context and compiles the shaders.
  // Returns null with *error saying what was tried and what is missing (no X server needed).
  static std::unique_ptr<Compositor> create(std::string* error, EglPlatform platform = EglPlatform::kAuto);
  ~Compositor();
  Compositor(const Compositor&) = delete;
  Compositor& operator=(const Compositor&) = delete;

  const BackendInfo& backend() const;

  // frame_rgb: CV_8UC3, RGB. scene_depth: CV_32FC1 (metres, z in the left camera) of the same
  // size, NaN / inf / <= 0 where nothing is known (treated as infinitely far); an empty Mat
  // means no scene geometry. camera: left rectified intrinsics, camera.width/height = frame
  // size. With no fluid (fluid.grid null or empty) *composite is an exact copy of the frame.
  // Returns false, with the reason in *error and *composite an exact copy of the frame, on bad
  // input (wrong type or size, invalid camera, grid with non-finite values or an unknown
  // quantity, invalid params) or a GL failure. Thread-safe (one render at a time); the
  // context is made current on the calling thread for the duration of the call.
  bool render(const cv::Mat& frame_rgb, const cv::Mat& scene_depth, const StereoCamera& camera,
              const FluidVolume& fluid, const CompositorParams& params, cv::Mat* composite,
              std::string* error = nullptr);
  // The same, and *fluid_depth (CV_32FC1, frame size; null = not wanted): z (m, left camera) of the
  // first liquid surface each pixel sees in front of the scene, NaN where it sees none (and
  // everywhere for smoke, or when no fluid was drawn).
  bool render(const cv::Mat& frame_rgb, const cv::Mat& scene_depth, const StereoCamera& camera,
              const FluidVolume& fluid, const CompositorParams& params, cv::Mat* composite, cv::Mat* fluid_depth,
              std::string* error);

 private:
  struct Impl;
  explicit Compositor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace render
}  // namespace fiv
