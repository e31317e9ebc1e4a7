// Stage 4: the table plane by RANSAC (pcl::SACSegmentation), then the split
// of the cloud into table points, points below the table and points above it
// (the objects).
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::perception {

// The plane n . p + offset = 0 in B; n is unit length and points to the side
// the camera is on (up, for a table seen from above).
struct Plane {
  Vec3 normal_B = Vec3::UnitZ();
  double offset_m = 0;
  double SignedDistance(const Vec3& p_B) const { return normal_B.dot(p_B) + offset_m; }
};

struct TablePlaneOptions {
  // RANSAC inlier band (m): points within it fit the plane, and are the
  // table. Noise-free renders need a few millimetres; depth noise of sigma
  // at range needs about 3 sigma.
  double distance_threshold_m = 0.008;
  // Points at most this far (m) above the plane are still the table (or a
  // table-coloured sliver no grasp can use); higher ones are the objects.
  // Defaults to the inlier band when <= 0.
  double object_min_height_m = 0.0;
  int max_iterations = 1000;
  double probability = 0.99;  // RANSAC's stopping confidence
  // The plane's normal must lie within max_tilt_rad of this axis (B), so a
  // wall or a box side is never taken for the table. max_tilt_rad <= 0: any
  // orientation.
  Vec3 expected_normal_B = Vec3::UnitZ();
  double max_tilt_rad = 0.26;  // 15 degrees
  // Refit the plane by least squares on the RANSAC inliers.
  bool refine = true;
  // RANSAC (and the refit) run on at most this many points, every k-th row
  // of the input (deterministic); the split then classifies every point.
  // A table of 150k points is over-determined many times; 0: use all.
  int max_fit_points = 20000;
};

struct TablePlaneResult {
  Plane table_B;
  std::vector<int32_t> table_index;  // |distance| <= threshold (or <= object_min_height above)
  std::vector<int32_t> below_index;  // more than the threshold below the plane
  std::vector<int32_t> above_index;  // higher than object_min_height_m: the objects
  PointCloud above_B;                // rows above_index of the input
  int64_t num_input = 0;
  int64_t num_fit_points = 0;      // points RANSAC saw
  int64_t num_ransac_inliers = 0;  // among them
};

// cloud_B: n x 3 in B; viewpoint_B: the camera's position (orients the
// normal). Errors: InvalidArgument for bad options or a non-finite input;
// NotFound when fewer than 3 points are given or no plane within the tilt
// limit is found.
absl::StatusOr<TablePlaneResult> FindTablePlane(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                                const TablePlaneOptions& options = {});

}  // namespace scn::perception
