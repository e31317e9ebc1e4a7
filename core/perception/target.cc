#include "core/perception/target.h"

#include <limits>

#include "absl/strings/str_format.h"
#include "core/perception/depth_to_cloud.h"

namespace scn::perception {

absl::StatusOr<TargetResult> SelectTarget(const PointCloud& objects_B,
                                          const ClusterResult& clusters, const PointCloud& table_B,
                                          const Vec3& viewpoint_B, const TargetOptions& options) {
  const int n = int(clusters.clusters.size());
  if (n == 0) return absl::NotFoundError("SelectTarget: no object cluster");
  for (const Cluster& c : clusters.clusters) {
    for (int32_t i : c.index) {
      if (i < 0 || i >= objects_B.rows()) {
        return absl::InvalidArgumentError("SelectTarget: a cluster indexes outside objects_B");
      }
    }
  }
  for (int32_t i : clusters.unclustered_index) {
    if (i < 0 || i >= objects_B.rows()) {
      return absl::InvalidArgumentError("SelectTarget: unclustered index outside objects_B");
    }
  }
  int pick = 0;
  if (options.cluster_index >= 0) {
    if (options.cluster_index >= n) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "SelectTarget: cluster_index %d, but %d clusters", options.cluster_index, n));
    }
    pick = options.cluster_index;
  } else if (options.near_point_B.has_value()) {
    if (!options.near_point_B->allFinite()) {
      return absl::InvalidArgumentError("SelectTarget: near_point_B is not finite");
    }
    double best = std::numeric_limits<double>::infinity();
    for (int c = 0; c < n; ++c) {
      const double d = (clusters.clusters[c].centroid_B - *options.near_point_B).squaredNorm();
      if (d < best) {
        best = d;
        pick = c;
      }
    }
  }

  TargetResult result;
  result.cluster_index = pick;
  const Cluster& target = clusters.clusters[pick];
  result.object_cloud_B = SelectRows(objects_B, target.index);
  result.X_BO.translation() = target.centroid_B;
  result.object_cloud_O =
      result.object_cloud_B.rowwise() - target.centroid_B.cast<float>().transpose();
  absl::StatusOr<NormalResult> normals =
      EstimateNormals(result.object_cloud_B, viewpoint_B, options.normals);
  if (!normals.ok()) return normals.status();
  result.normals_B = std::move(normals->normals_B);
  result.num_normal_fallback = normals->num_fallback;

  std::vector<int32_t> rest;
  for (int c = 0; c < n; ++c) {
    if (c == pick) continue;
    rest.insert(rest.end(), clusters.clusters[c].index.begin(), clusters.clusters[c].index.end());
  }
  if (options.scene_includes_unclustered) {
    rest.insert(rest.end(), clusters.unclustered_index.begin(), clusters.unclustered_index.end());
  }
  result.scene_cloud_B.resize(int64_t(rest.size()) + table_B.rows(), 3);
  result.scene_cloud_B.topRows(int64_t(rest.size())) = SelectRows(objects_B, rest);
  result.scene_cloud_B.bottomRows(table_B.rows()) = table_B;
  return result;
}

}  // namespace scn::perception
