// Surface normals of a cloud (pcl::NormalEstimation: the smallest-eigenvalue
// direction of each point's neighbourhood covariance), oriented towards the
// camera, for grasp sampling on the observed cloud.
#pragma once

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::perception {

struct NormalOptions {
  // Neighbourhood: the points within radius_m (> 0), or, with k > 0, the k
  // nearest instead. 1.5 cm holds about 20 points at the pixel footprint of
  // a camera 1.5-2 m away.
  double radius_m = 0.015;
  int k = 0;
};

struct NormalResult {
  PointCloud normals_B;  // n x 3 unit vectors in B, row i for point i; each n . (viewpoint - p) >= 0
  // Points with too few neighbours for a normal (fewer than 3); their row is
  // the direction to the camera instead.
  int64_t num_fallback = 0;
};

// cloud_B: n x 3 in B; viewpoint_B: the camera position in B. Errors:
// InvalidArgument for a non-finite cloud or viewpoint, or a bad
// neighbourhood (radius not finite and > 0 with k = 0, or k < 0).
absl::StatusOr<NormalResult> EstimateNormals(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                             const NormalOptions& options = {});

}  // namespace scn::perception
