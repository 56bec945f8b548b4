// Planes found one after another in a point cloud (private to the core: PCL in the header).
// Each round: PCL RANSAC on the points left, least squares on its inliers, the inliers within
// `threshold` of the refined plane; visit(plane, inliers) then returns the distance within which
// the plane's points leave the search (<= 0: stop). Stops also when RANSAC finds no plane, it
// has fewer than 3 inliers, fewer than min_points remain, or more() is false. PCL draws its
// samples with std::rand: seed it first.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <cstddef>
#include <vector>

namespace fiv {
namespace internal {

template <typename More, typename Visit>
void planesInTurn(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, double threshold, int max_iterations,
                  std::size_t min_points, More more, Visit visit) {
  std::vector<int> remaining(cloud->size());
  for (std::size_t i = 0; i < remaining.size(); ++i) remaining[i] = int(i);
  while (more() && remaining.size() >= min_points) {
    pcl::SampleConsensusModelPlane<pcl::PointXYZ>::Ptr model(
        new pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, remaining));
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, threshold);
    ransac.setMaxIterations(max_iterations);
    if (!ransac.computeModel()) return;
    std::vector<int> inliers;
    ransac.getInliers(inliers);
    if (inliers.size() < 3) return;
    Eigen::VectorXf coeff, refined;
    ransac.getModelCoefficients(coeff);
    model->optimizeModelCoefficients(inliers, coeff, refined);  // least squares on the inliers
    model->selectWithinDistance(refined, threshold, inliers);
    const double leave = visit(refined, inliers);
    if (!(leave > 0)) return;
    if (leave != threshold) model->selectWithinDistance(refined, leave, inliers);
    std::vector<char> in(cloud->size(), 0);
    for (int i : inliers) in[std::size_t(i)] = 1;
    std::vector<int> rest;
    rest.reserve(remaining.size());
    for (int i : remaining)
      if (!in[std::size_t(i)]) rest.push_back(i);
    remaining.swap(rest);
  }
}

}  // namespace internal
}  // namespace fiv
