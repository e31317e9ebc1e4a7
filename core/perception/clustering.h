// Stage 5: objects as Euclidean clusters (pcl::EuclideanClusterExtraction):
// points joined when closer than a tolerance, groups kept by size.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::perception {

struct ClusterOptions {
  // Neighbour distance (m) that joins two points into one object. It must
  // exceed the pixel footprint at range (about 3 mm at 1.8 m for a 616 px
  // focal length, more on slanted surfaces) and stay below the gap between
  // objects.
  double tolerance_m = 0.01;
  int min_points = 50;      // smaller groups are noise or slivers
  int max_points = 100000;  // larger groups are not one tabletop object
};

struct Cluster {
  std::vector<int32_t> index;  // rows of the input, ascending
  Vec3 centroid_B = Vec3::Zero();
  Aabb bounds_B;
};

struct ClusterResult {
  // Largest first (ties: the smaller first row first), so the order is
  // deterministic for a given cloud.
  std::vector<Cluster> clusters;
  std::vector<int32_t> unclustered_index;  // rows in no kept cluster
  int64_t num_input = 0;
};

// cloud_B: n x 3 in B (the points above the table). Errors: InvalidArgument
// for a tolerance that is not finite and > 0, min_points < 1 or
// max_points < min_points, or a non-finite point. An empty cloud gives no
// clusters.
absl::StatusOr<ClusterResult> ExtractClusters(const PointCloud& cloud_B,
                                              const ClusterOptions& options = {});

}  // namespace scn::perception
