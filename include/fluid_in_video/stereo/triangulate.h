// Triangulation of a left-reference disparity map (paper §3.3): depth, oriented points and the
// 2.5-D visible mesh. ROS-free; the graph-cut node and the SGBM adapter share this code.
//
// Vertices are the valid (finite, in front of the camera) pixels lifted with
// StereoCamera::unproject at z = depthFromDisparity(d), i.e. the intersection of the rays of
// corresponding pixels of a rectified pair. Triangles link adjacent pixels (two per 2x2 cell,
// the other diagonal when only that split avoids a discontinuity); a triangle is dropped when
// any two of its vertices differ by max_disparity_jump pixels or more. Triangles are
// counter-clockwise seen from the camera, so normals (area weighted) face the camera; a vertex
// in no triangle gets the unit vector towards the camera. Every vertex has visible = 1.
// Pixels within boundary_erosion of an invalid pixel (the foreground silhouette, holes; not
// the image border) get no vertex: their footprint mixes the object and what is behind it, so
// their disparity is unreliable and their triangles would bridge the depth discontinuity of
// the silhouette (the bridging triangles' vertices lie next to the mask border; figures in
// docs/stereo.md).
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>

#include <string>

namespace fiv {
namespace stereo {

struct TriangulationParams {
  double max_disparity_jump = 1.0;  // pixels: neighbours this far apart in disparity are not linked
  int boundary_erosion = 1;         // pixels: valid pixels this close (8-neighbourhood steps) to an invalid one
                                    // are not meshed (the silhouette's mixed pixels; 0 = mesh them)
  double min_depth = 0.05;          // metres: nearer points are invalid
  double max_depth = 100.0;         // metres: farther points are invalid
  std::string validate() const;
};

// CV_32FC1 depth (metres), NaN where the disparity is invalid or gives a depth outside range.
cv::Mat1f disparityToDepth(const cv::Mat1f& disparity, const StereoCamera& camera, const TriangulationParams& params);

// The visible mesh. *pixel_of_vertex (optional) receives the (x, y) pixel of each vertex, and
// *vertex_of_pixel (optional) the vertex index per pixel (-1 = none).
Mesh disparityToMesh(const cv::Mat1f& disparity, const StereoCamera& camera, const TriangulationParams& params,
                     std::vector<cv::Point>* pixel_of_vertex = nullptr, cv::Mat1i* vertex_of_pixel = nullptr);

// Keeps the disparity only where mask != 0 (NaN elsewhere); used by the SGBM adapter.
cv::Mat1f maskDisparity(const cv::Mat1f& disparity, const cv::Mat& mask);

}  // namespace stereo
}  // namespace fiv
