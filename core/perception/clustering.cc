#include "core/perception/clustering.h"

#include <pcl/PointIndices.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include "core/perception/pcl_cloud.h"

namespace scn::perception {

absl::StatusOr<ClusterResult> ExtractClusters(const PointCloud& cloud_B,
                                              const ClusterOptions& options) {
  if (!std::isfinite(options.tolerance_m) || options.tolerance_m <= 0 || options.min_points < 1 ||
      options.max_points < options.min_points) {
    return absl::InvalidArgumentError(
        "ExtractClusters: tolerance_m > 0, min_points >= 1 and max_points >= min_points required");
  }
  if (!cloud_B.allFinite()) return absl::InvalidArgumentError("ExtractClusters: non-finite point");
  ClusterResult result;
  result.num_input = cloud_B.rows();
  if (cloud_B.rows() == 0) return result;

  std::vector<pcl::PointIndices> groups;
  try {
    const auto cloud = internal::ToPcl(cloud_B);
    auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(options.tolerance_m);
    ec.setMinClusterSize(options.min_points);
    ec.setMaxClusterSize(options.max_points);
    ec.setSearchMethod(tree);
    ec.setInputCloud(cloud);
    ec.extract(groups);
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("ExtractClusters: PCL: ") + e.what());
  }

  std::vector<uint8_t> used(size_t(cloud_B.rows()), 0);
  for (const pcl::PointIndices& g : groups) {
    Cluster c;
    c.index.assign(g.indices.begin(), g.indices.end());
    std::sort(c.index.begin(), c.index.end());
    Vec3 sum = Vec3::Zero();
    c.bounds_B.min = Vec3::Constant(std::numeric_limits<double>::infinity());
    c.bounds_B.max = -c.bounds_B.min;
    for (int32_t i : c.index) {
      const Vec3 p = cloud_B.row(i).transpose().cast<double>();
      sum += p;
      c.bounds_B.min = c.bounds_B.min.cwiseMin(p);
      c.bounds_B.max = c.bounds_B.max.cwiseMax(p);
      used[size_t(i)] = 1;
    }
    c.centroid_B = sum / double(c.index.size());
    result.clusters.push_back(std::move(c));
  }
  std::sort(result.clusters.begin(), result.clusters.end(), [](const Cluster& a, const Cluster& b) {
    if (a.index.size() != b.index.size()) return a.index.size() > b.index.size();
    return a.index.front() < b.index.front();
  });
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    if (!used[size_t(i)]) result.unclustered_index.push_back(int32_t(i));
  }
  return result;
}

}  // namespace scn::perception
