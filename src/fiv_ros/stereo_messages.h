// The stereo stage's outputs as messages: the disparity image and the coloured point cloud.
#pragma once

#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <stereo_msgs/DisparityImage.h>

#include <vector>

namespace fiv {

// 32FC1 left-reference disparity (NaN = invalid) with f, T and the search range.
stereo_msgs::DisparityImage disparityToMsg(const cv::Mat1f& disparity, const StereoCamera& camera, int min_disparity,
                                           int max_disparity, const std_msgs::Header& header);

// x y z rgb normal_x normal_y normal_z per mesh vertex; rgb from `rgb` (CV_8UC3, RGB) at each
// vertex's pixel (vertex_pixels, one per vertex).
void meshToPointCloud(const Mesh& mesh, const cv::Mat& rgb, const std::vector<cv::Point>& vertex_pixels,
                      sensor_msgs::PointCloud2* cloud);

}  // namespace fiv
