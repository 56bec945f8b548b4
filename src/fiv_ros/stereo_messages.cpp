#include "fiv_ros/stereo_messages.h"

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

namespace fiv {

stereo_msgs::DisparityImage disparityToMsg(const cv::Mat1f& d, const StereoCamera& cam, int dmin, int dmax,
                                           const std_msgs::Header& header) {
  stereo_msgs::DisparityImage msg;
  msg.header = header;
  cv_bridge::CvImage(header, sensor_msgs::image_encodings::TYPE_32FC1, d).toImageMsg(msg.image);
  msg.f = static_cast<float>(cam.fx);
  msg.T = static_cast<float>(cam.baseline);
  msg.min_disparity = static_cast<float>(dmin);
  msg.max_disparity = static_cast<float>(dmax);
  msg.delta_d = 1.0f / 16.0f;
  msg.valid_window.x_offset = 0;
  msg.valid_window.y_offset = 0;
  msg.valid_window.width = d.cols;
  msg.valid_window.height = d.rows;
  return msg;
}

bool msgToBackgroundDisparity(const stereo_msgs::DisparityImage& msg, BackgroundGeometry* g, std::string* why) {
  if (msg.image.encoding != sensor_msgs::image_encodings::TYPE_32FC1 || !(msg.f > 0) || !(msg.T > 0)) {
    *why = "encoding " + msg.image.encoding + ", f or T not > 0";
    return false;
  }
  g->disparity = cv_bridge::toCvCopy(msg.image)->image;
  g->camera.fx = msg.f;
  g->camera.baseline = msg.T;
  g->min_disparity = static_cast<int>(msg.min_disparity);
  return true;
}

void meshToPointCloud(const Mesh& mesh, const cv::Mat& rgb, const std::vector<cv::Point>& pix,
                      sensor_msgs::PointCloud2* cloud) {
  using sensor_msgs::PointField;
  sensor_msgs::PointCloud2Modifier mod(*cloud);
  mod.setPointCloud2Fields(7, "x", 1, PointField::FLOAT32, "y", 1, PointField::FLOAT32, "z", 1, PointField::FLOAT32,
                           "rgb", 1, PointField::FLOAT32, "normal_x", 1, PointField::FLOAT32, "normal_y", 1,
                           PointField::FLOAT32, "normal_z", 1, PointField::FLOAT32);
  mod.resize(mesh.positions.size());
  cloud->height = 1;
  cloud->width = static_cast<std::uint32_t>(mesh.positions.size());
  cloud->is_dense = true;
  sensor_msgs::PointCloud2Iterator<float> x(*cloud, "x"), nx(*cloud, "normal_x");
  sensor_msgs::PointCloud2Iterator<std::uint8_t> c(*cloud, "rgb");
  for (std::size_t i = 0; i < mesh.positions.size(); ++i, ++x, ++nx, ++c) {
    x[0] = mesh.positions[i].x();
    x[1] = mesh.positions[i].y();
    x[2] = mesh.positions[i].z();
    nx[0] = mesh.normals[i].x();
    nx[1] = mesh.normals[i].y();
    nx[2] = mesh.normals[i].z();
    const cv::Vec3b v = rgb.at<cv::Vec3b>(pix[i]);
    c[0] = v[2];  // packed rgb float: b g r (little endian)
    c[1] = v[1];
    c[2] = v[0];
    c[3] = 0;
  }
}

bool pointCloudToOrientedPoints(const sensor_msgs::PointCloud2& cloud, std::vector<Eigen::Vector3f>* points,
                                std::vector<Eigen::Vector3f>* normals, CloudRead* read, std::string* why) {
  points->clear();
  normals->clear();
  *read = CloudRead();
  bool has_normals = false;
  for (const auto& f : cloud.fields) has_normals |= f.name == "normal_x";
  if (!has_normals) {
    *why = "PointCloud2 without normal_x/normal_y/normal_z fields";
    return false;
  }
  try {
    sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), n(cloud, "normal_x");
    for (; x != x.end(); ++x, ++n) {
      const Eigen::Vector3f p(x[0], x[1], x[2]), nn(n[0], n[1], n[2]);
      if (!p.allFinite()) {
        ++read->nan_points;
      } else if (!nn.allFinite() || nn.squaredNorm() < 1e-12f) {
        ++read->nan_normals;
      } else {
        points->push_back(p);
        normals->push_back(nn);
      }
    }
  } catch (const std::exception& e) {
    points->clear();
    normals->clear();
    *why = std::string("unreadable PointCloud2: ") + e.what();
    return false;
  }
  return true;
}

}  // namespace fiv
