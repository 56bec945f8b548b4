// The stereo stage's outputs as messages (the disparity image, the coloured point cloud) and an
// oriented point cloud back to points and normals (completion's input:=points).
#pragma once

#include "fluid_in_video/common/background_geometry.h"
#include "fluid_in_video/common/mesh.h"
#include "fluid_in_video/common/stereo_camera.h"

#include <opencv2/core.hpp>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <stereo_msgs/DisparityImage.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace fiv {

// 32FC1 left-reference disparity (NaN = invalid) with f, T and the search range.
stereo_msgs::DisparityImage disparityToMsg(const cv::Mat1f& disparity, const StereoCamera& camera, int min_disparity,
                                           int max_disparity, const std_msgs::Header& header);
// Back: the disparity (copied), f, T and min_disparity of a 32FC1 message into a background's
// geometry. False with the reason when the encoding is not 32FC1 or f or T is not > 0.
bool msgToBackgroundDisparity(const stereo_msgs::DisparityImage& msg, BackgroundGeometry* geometry, std::string* why);

// x y z rgb normal_x normal_y normal_z per mesh vertex; rgb from `rgb` (CV_8UC3, RGB) at each
// vertex's pixel (vertex_pixels, one per vertex).
void meshToPointCloud(const Mesh& mesh, const cv::Mat& rgb, const std::vector<cv::Point>& vertex_pixels,
                      sensor_msgs::PointCloud2* cloud);

// x y z + normal_x normal_y normal_z of a cloud. Points with a non-finite coordinate and points
// with a non-finite or zero normal (a depth sensor's pixels without a return, is_dense false) are
// left out and counted. False with the reason when the cloud has no normals or cannot be read.
struct CloudRead {
  std::size_t nan_points = 0;   // left out: a coordinate NaN / Inf
  std::size_t nan_normals = 0;  // left out: the normal NaN / Inf / zero
};
bool pointCloudToOrientedPoints(const sensor_msgs::PointCloud2& cloud, std::vector<Eigen::Vector3f>* points,
                                std::vector<Eigen::Vector3f>* normals, CloudRead* read, std::string* why);

}  // namespace fiv
