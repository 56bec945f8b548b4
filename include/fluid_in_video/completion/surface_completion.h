// Surface completion (paper §3.4): a closed, watertight, two-manifold, outward-oriented triangle
// mesh from oriented points that all lie on the camera-facing side of the object (2.5-D).
//
// Method (chosen by measurement against CGAL's Poisson reconstruction, docs/completion.md):
//  1. viewingLinePoints(): the paper's extra points along the viewing lines of the silhouette
//     contour (rays from the camera centre through contour pixels, just behind the visible
//     surface, spaced like neighbouring points, normals perpendicular to the ray, outward).
//  2. solvePoissonIndicator(): screened Poisson (Kazhdan & Hoppe 2013) on a dense regular grid
//     whose domain encloses the points with room for the hidden side: the normals, weighted by
//     the area each sample stands for, are splatted trilinearly into a vector field V, and
//       minimise |grad chi - V|^2 + alpha * sum_i w_i (chi(p_i) - 1/2)^2,  chi = 0 on the border
//     is solved by Jacobi-preconditioned conjugate gradients (Eigen), coarse-to-fine.
//     chi ~ 1 inside, 0 outside; the surface is chi = iso (mean chi at the samples).
//  3. carveBySilhouette(): nodes that project onto background pixels of a camera are set
//     outside (shape prediction, §4.3), on the implicit function, so the result stays closed.
//  4. extractIsoSurface(): marching tetrahedra (6 Kuhn tetrahedra per cell, one vertex per
//     grid edge): the level set of a piecewise-linear function, hence closed, two-manifold and
//     consistently oriented whenever the border nodes are outside.
// completeSurface() chains 1, 2 and 4. ROS-free; OpenCV for the masks, Eigen for the solve.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"
#include "fluid_in_video/common/voxel_grid.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {
namespace completion {

struct OrientedPoints {
  std::vector<Eigen::Vector3f> points;   // metres, stereo_left_optical
  std::vector<Eigen::Vector3f> normals;  // unit, outward (towards the camera on the visible side)
  std::vector<float> weights;            // relative confidence, one per point, or empty (= 1)
  std::size_t size() const { return points.size(); }
  void append(const OrientedPoints& other);
};

struct ViewingLineParams {
  int contour_step = 2;         // pixels between sampled contour pixels
  double depth_fraction = 0.8;  // line length behind the contour depth, fraction of the local silhouette half-width
  int max_samples = 24;         // at most this many points per line (spacing grows beyond)
  double spacing_scale = 1.0;   // spacing along the line, in units of one contour step's width at that depth
  double first_offset = 1.0;    // first sample this many spacings behind the contour depth
  int depth_search_px = 6;      // pixels: how far from a contour pixel a visible point's depth is looked up
  double weight = 1.0;          // weight of each viewing-line point relative to a stereo point
  // Crease prior (beyond the paper): at a contour pixel where the visible surface meets the
  // silhouette as a straight face at an angle to the ray (a box edge) rather than curving
  // round to graze the ray (a smooth occluding contour), the hidden face is assumed to leave
  // the edge at a right angle to the visible face, over crease_length_factor times the usual
  // line length. Detected on the visible depth along the inward contour normal: the chords
  // contour -> probe and probe -> 2 probe (probe = crease_probe_fraction of the local
  // half-width) bend by less than crease_max_bend_deg (the median of the signed bends over +-3
  // neighbouring lines: depth noise adds to each |bend|, not to the sign's median; a
  // smooth contour's profile steepens like a square root: ~20 deg of bend on a sphere, 0 on a
  // plane) and the face is at least crease_min_angle_deg off the ray. It helps boxes and costs
  // smooth bodies a little (docs/completion.md).
  bool crease_prior = true;
  double crease_probe_fraction = 0.2;  // probe distance inward, fraction of the local half-width (>= 2 px)
  double crease_max_bend_deg = 5.0;    // degrees: chords bending less than this are a straight face
  double crease_min_angle_deg = 20.0;  // visible face at least this far off the ray
  double crease_length_factor = 2.0;   // hidden face length, in units of the smooth line length
  // Central-symmetry prior (beyond the paper; symmetryPoints): a silhouette that is point
  // symmetric about its centroid (IoU with its 180-degree rotation >= symmetry_min_iou: boxes,
  // ellipsoids, cylinders in any pose; not a walking person) is taken as a centrally symmetric
  // body, and the visible points reflected through its estimated centre become hidden-side points.
  bool symmetry_prior = true;
  double symmetry_min_iou = 0.85;   // silhouette point-symmetry needed (IoU with its 180-degree rotation)
  double symmetry_weight = 2.0;     // weight of a reflected point relative to a stereo point (docs/completion.md)
  double symmetry_min_behind = 0.01;  // m: a reflected point must lie this far behind the visible depth at its pixel
  std::string validate() const;
};

// Viewing-line points of the silhouette of `mask` (CV_8UC1, != 0 foreground) seen by the left
// (right = false) or right camera of `camera`, at the depth of the nearest visible point
// (`visible`, left-camera frame). Each line runs from just behind the contour depth over
// depth_fraction times the local half-width of the silhouette (the distance-transform radius
// where a walk inward from the contour pixel stops climbing, in metres at the contour depth):
// a round cross-section is about as deep as it is wide. Contour pixels with no visible point
// within depth_search_px are skipped. Empty mask or no visible point: empty result.
OrientedPoints viewingLinePoints(const cv::Mat& mask, const StereoCamera& camera, bool right,
                                 const std::vector<Eigen::Vector3f>& visible, const ViewingLineParams& params);

// Central-symmetry prior (beyond the paper). Per outer contour of the left silhouette `mask`:
// when the silhouette region is point symmetric about its centroid (IoU with its 180-degree
// rotation >= symmetry_min_iou), the body is taken as centrally symmetric about a centre c on
// the ray through the 3-D centroid of its rim (the contour points at their visible depth, as
// for the viewing lines) at the rim's mean depth, each rim point corrected to its body's
// centre: a crease rim (box edge: the edges that make a box's silhouette are symmetric about
// its centre) by 0, a smooth rim by rho^2 / z (a sphere of the local half-width rho at depth z
// is grazed rho^2 / z in front of its centre). Every visible point p (normal n) inside the
// region gives 2c - p with normal -n when that lands inside the silhouette and at least
// symmetry_min_behind behind the visible depth there. Exact for a box or an ellipsoid in any
// pose (their hidden faces are the reflections of the visible ones). `info` (optional): per
// contour, its IoU, centre and number of points.
struct SymmetryInfo {
  double iou = 0.0;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  std::size_t points = 0;
  double rim_depth = 0.0;       // m: mean depth of the rim points (before the per-line correction)
  double crease_fraction = 0.0; // of the rim lines classified as creases
  double bound_depth = 0.0;     // m: the smallest centre depth whose reflection does not contradict the view
  double fit_depth = 0.0;       // m: median centre depth of the smooth rim lines' osculating circles (0: too few)
  std::size_t smooth_fits = 0;  // rim lines with a usable circle
};
OrientedPoints symmetryPoints(const cv::Mat& mask, const StereoCamera& camera, const OrientedPoints& visible,
                              const ViewingLineParams& params, std::vector<SymmetryInfo>* info = nullptr);

struct PoissonParams {
  int resolution = 72;            // grid cells along the longest side of the solve domain
  double padding = 0.15;          // domain margin on every side, fraction of the points' extent
  double hidden_depth = 0.6;      // extra domain depth behind the points (away from the camera), fraction of their lateral extent
  double screening = 4.0;         // alpha, screening weight (Kazhdan & Hoppe use 4)
  double cg_tolerance = 1e-5;     // relative residual per level
  bool multigrid = true;          // CG preconditioned by a geometric multigrid V-cycle (false: by Jacobi, the first version)
  int threads = 1;                // threads of the multigrid's grid loops (0 = OpenCV's count)
  int cg_max_iterations = 400;    // per level
  int coarse_levels = 2;          // coarse-to-fine levels below the finest (each halves the resolution)
  std::size_t min_points = 20;    // fewer oriented points: error
  double planarity_ratio = 1e-3;  // smallest/largest principal extent below this: "coplanar" error
  std::string validate() const;
};

struct PoissonResult {
  VoxelGrid indicator;            // chi at the grid nodes (voxel centres), quantity "indicator"
  float iso = 0.5f;               // surface level (weighted mean chi at the samples)
  int iterations = 0;             // CG iterations, all levels
  double residual = 0.0;          // relative residual of the finest level
  std::string error;              // empty on success
};

// Solve the screened Poisson problem. `camera_centre` (left frame) says where the hidden side is:
// the domain is extended by hidden_depth away from it. Bad input (too few points, NaN point or
// normal, zero normal, coplanar points) returns an error and an empty grid, never throws.
PoissonResult solvePoissonIndicator(const OrientedPoints& input, const Eigen::Vector3f& camera_centre,
                                    const PoissonParams& params);

// Carving (§4.3): every node that projects inside the image of the left (right = false) or
// right camera onto a background pixel (mask == 0) is set to min(value, outside_value).
// Returns the number of carved nodes. An empty or all-background mask carves nothing and
// returns -1 (the caller logs it: carving by an empty silhouette would delete the object).
long carveBySilhouette(const cv::Mat& mask, const StereoCamera& camera, bool right, float outside_value,
                       VoxelGrid* indicator);

// Iso-surface chi = iso by marching tetrahedra, triangles oriented with chi > iso inside,
// vertex normals filled. Border nodes are treated as outside, so the mesh is always closed.
Mesh extractIsoSurface(const VoxelGrid& indicator, float iso);

// Iso-value for which the extracted surface encloses target_volume (m^3), by bisection on the
// iso-value within [lo, hi] (volume decreases as iso grows); the volume-preservation option of
// the shape-prediction stage (paper §8). *achieved gets the volume at the returned iso.
float isoForVolume(const VoxelGrid& indicator, double target_volume, float lo, float hi, int iterations,
                   double* achieved = nullptr);

struct SurfaceCompletionResult {
  Mesh mesh;                      // closed, outward, with normals; empty on error
  PoissonResult poisson;
  std::size_t viewing_line_points = 0;
  std::string error;              // empty on success
};

// Points (+ viewing-line points already appended by the caller, or none) to a closed mesh.
SurfaceCompletionResult completeSurface(const OrientedPoints& input, const Eigen::Vector3f& camera_centre,
                                        const PoissonParams& params);

}  // namespace completion
}  // namespace fiv
