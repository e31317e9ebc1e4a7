// The 12-float pose rows every batched query uses, their validation, and the
// one out-of-volume rule every checker applies to them.
//
// Layout of a pose row X_MO (row-major float32):
//   [R00 R01 R02 R10 R11 R12 R20 R21 R22 tx ty tz]  (R row-major, then t)
#pragma once

#include <cstdint>

#include "absl/status/status.h"
#include "core/geometry/types.h"

namespace scn {

// Row of the pose array as an Isometry (no validation).
Pose PoseFromRow12(const float* row);
void PoseToRow12(const Pose& X, float* row);

// InvalidArgument naming the first bad point: n <= 0, n > max_points, a
// null cloud or a NaN/inf coordinate. `what` names the cloud ("scene").
absl::Status ValidateCloud(const float* cloud, int64_t n, int64_t max_points, const char* what);
// InvalidArgument naming the first bad row: n < 0, n > max_poses, null
// rows, NaN/inf values, or a rotation that is not orthonormal
// (max |R^T R - I| > 1e-3) or has det <= 0.
absl::Status ValidatePoses(const float* poses, int64_t n, int64_t max_poses);
// The count part of ValidatePoses alone (n < 0, n > max_poses, null rows),
// for rows whose values were validated before.
absl::Status ValidatePoseCount(const float* poses, int64_t n, int64_t max_poses);

// The learned model's table volume in M, metres: x [-0.5, 0.5],
// y [-0.8, 0.8], z [-0.06, 0.30] (table top at z = 0). The default volume of
// every checker, so that all methods answer the same queries.
inline constexpr double kModelVolumeMin_M[3] = {-0.5, -0.8, -0.06};
inline constexpr double kModelVolumeMax_M[3] = {0.5, 0.8, 0.30};
Aabb ModelVolume();

// The out-of-volume rule of every checker: the object centroid c (in O)
// placed by the pose row X_MO, t = R c + t computed in double and rounded
// to float (as the model's pose input is), is in the volume iff
// min <= t < max on every axis. When `t_M` is given it receives t (the
// float-rounded values), in or out.
bool CentroidInVolume(const float* pose_row, const Vec3& centroid_O, const Aabb& volume_M,
                      double* t_M = nullptr);
// The same rule for a position already computed: min <= t < max on every
// axis (core/training's pair inputs use it for their X_MQ positions).
inline bool PointInVolume(const double* t_M, const Aabb& volume_M) {
  for (int r = 0; r < 3; ++r)
    if (!(t_M[r] >= volume_M.min[r] && t_M[r] < volume_M.max[r])) return false;
  return true;
}

}  // namespace scn
