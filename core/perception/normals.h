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
  // Edge-aware refinement (0: off, PCL's normals as they are). A first pass
  // at seed_radius_m, then this many passes each refitting every point's
  // normal over its radius_m neighbours whose current normal lies within
  // refine_angle_deg of its own: on a small face the neighbourhood no
  // longer mixes in the face across an edge (a 2 cm side's normals lean
  // 25 degrees or more toward the top at 1.5 cm), while a flat face keeps
  // the full neighbourhood's averaging. A point with fewer than 3 agreeing
  // neighbours keeps its normal.
  int refine_passes = 0;
  double seed_radius_m = 0.006;
  double refine_angle_deg = 30;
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
