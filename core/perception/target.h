// Stage 6: picks the target object among the clusters. Its points become the
// object cloud (in B, and centred for the collision service's object
// encoding), every other observed point in the workspace the scene cloud;
// the object cloud gets normals for grasp sampling.
#pragma once

#include <cstdint>
#include <optional>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/perception/clustering.h"
#include "core/perception/normals.h"

namespace scn::perception {

struct TargetOptions {
  // Which cluster: cluster_index >= 0 picks that one (ClusterResult order,
  // largest first); otherwise the cluster whose centroid is nearest to
  // near_point_B; with neither, the largest.
  int cluster_index = -1;
  std::optional<Vec3> near_point_B;
  // Points above the table in no cluster (too small) join the scene cloud:
  // they may be real obstacles, and a collision check should see them.
  bool scene_includes_unclustered = true;
  NormalOptions normals;
};

struct TargetResult {
  int cluster_index = -1;
  PointCloud object_cloud_B;  // the target's points, m x 3 in B
  // The same points about their centroid: object_cloud_O = object_cloud_B - p_BO,
  // frame O = B translated to the centroid (X_BO has no rotation).
  PointCloud object_cloud_O;
  Pose X_BO = Pose::Identity();
  PointCloud normals_B;  // m x 3 unit normals of object_cloud_B, towards the camera
  int64_t num_normal_fallback = 0;
  PointCloud scene_cloud_B;  // other clusters, the table (and unclustered points), in B
};

// objects_B: the points above the table that `clusters` indexes; table_B:
// the table's points; viewpoint_B: the camera position. Errors: NotFound
// when there is no cluster; InvalidArgument for cluster_index out of range,
// a non-finite near_point_B, or clusters that do not index objects_B; the
// normal stage's errors.
absl::StatusOr<TargetResult> SelectTarget(const PointCloud& objects_B,
                                          const ClusterResult& clusters, const PointCloud& table_B,
                                          const Vec3& viewpoint_B,
                                          const TargetOptions& options = {});

}  // namespace scn::perception
