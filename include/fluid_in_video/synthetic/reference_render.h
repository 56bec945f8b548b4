// A reference picture of a fluid in a synthetic scene: the left view of a frame with a liquid
// surface mesh ray-traced exactly into the scene's own analytic geometry (SceneRenderer::castRay:
// the very surfaces, shading and shadows of the frame), to score the compositor against.
// Recursive Whitted rays: Fresnel (exact unpolarised dielectric) reflection and Snell refraction
// at the mesh (smooth normals), total internal reflection, Beer-Lambert absorption along the path
// inside, rays meeting the true scene geometry (not a depth map), the mesh's own reflections and
// refractions included; the light's highlight at the first surface as the compositor draws it.
// Only std, Eigen, OpenCV core and fiv types here (CGAL's AABB tree stays in the .cpp).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/synthetic/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace synthetic {

struct ReferenceRenderParams {
  double ior = 1.33;                                  // index of refraction of the liquid
  Eigen::Vector3d absorption{1.5, 0.45, 0.25};        // 1/m per RGB channel (Beer-Lambert)
  double reflection_scale = 1.0;                      // multiplies the Fresnel reflectance
  double specular = 0.35;                             // highlight strength, grey levels / 255
  double shininess = 300.0;                           // Phong exponent of the highlight
  Eigen::Vector3d light_direction{0.3, -1.0, -0.3};   // towards the light, left camera frame (normalised here)
  Eigen::Vector3d light_rgb{1.0, 1.0, 1.0};
  int max_depth = 8;                                  // interface crossings and reflections followed per ray
  int supersample = 2;                                // rays per pixel side (box filter, as the scene's images)
  std::string validate() const;                       // empty when usable
};

struct ReferenceRender {
  cv::Mat rgb;             // CV_8UC3 RGB: the frame's noise-free left radiance (its exposure) with the liquid
  cv::Mat fluid_mask;      // CV_8UC1, 255 where the pixel centre's ray meets the liquid before the scene
  cv::Mat occluded_mask;   // CV_8UC1, 255 where it meets a moving object first and the liquid behind it
  cv::Mat fluid_depth;     // CV_32FC1, z (m) of that first liquid hit, NaN elsewhere
};

// The left view of `frame` (rendered by `scene`: its time, objects and exposure) with `liquid`
// (closed, outward, left camera frame). An empty liquid mesh gives the noise-free frame. Returns
// false with *error on invalid params or an open mesh.
bool renderReference(const SceneRenderer& scene, const Frame& frame, const Mesh& liquid,
                     const ReferenceRenderParams& params, ReferenceRender* out, std::string* error = nullptr);

}  // namespace synthetic
}  // namespace fiv
