#include "core/geometry/pose_rows.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace scn {

Pose PoseFromRow12(const float* row) {
  Pose X = Pose::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = row[r * 3 + c];
  X.translation() = Vec3(row[9], row[10], row[11]);
  return X;
}

void PoseToRow12(const Pose& X, float* row) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) row[r * 3 + c] = static_cast<float>(X.linear()(r, c));
  for (int k = 0; k < 3; ++k) row[9 + k] = static_cast<float>(X.translation()(k));
}

absl::Status ValidateCloud(const float* cloud, int64_t n, int64_t max_points, const char* what) {
  if (n <= 0) return absl::InvalidArgumentError(absl::StrFormat("%s cloud is empty", what));
  if (n > max_points)
    return absl::InvalidArgumentError(
        absl::StrFormat("%s cloud has %d points, the limit is %d", what, n, max_points));
  if (cloud == nullptr) return absl::InvalidArgumentError(absl::StrFormat("%s cloud is null", what));
  for (int64_t i = 0; i < n * 3; ++i) {
    if (!std::isfinite(cloud[i]))
      return absl::InvalidArgumentError(
          absl::StrFormat("%s cloud point %d has a NaN or infinite coordinate", what, i / 3));
  }
  return absl::OkStatus();
}

absl::Status ValidatePoseCount(const float* poses, int64_t n, int64_t max_poses) {
  if (n < 0) return absl::InvalidArgumentError("negative pose count");
  if (n > max_poses)
    return absl::InvalidArgumentError(
        absl::StrFormat("%d poses in one call, the limit is %d", n, max_poses));
  if (n > 0 && poses == nullptr) return absl::InvalidArgumentError("poses are null");
  return absl::OkStatus();
}

absl::Status ValidatePoses(const float* poses, int64_t n, int64_t max_poses) {
  if (absl::Status st = ValidatePoseCount(poses, n, max_poses); !st.ok()) return st;
  constexpr double kTol = 1e-3;
  for (int64_t i = 0; i < n; ++i) {
    const float* p = poses + i * 12;
    for (int k = 0; k < 12; ++k)
      if (!std::isfinite(p[k]))
        return absl::InvalidArgumentError(
            absl::StrFormat("pose %d has a NaN or infinite value", i));
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = p[r * 3 + c];
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (err > kTol)
      return absl::InvalidArgumentError(absl::StrFormat(
          "pose %d: rotation is not orthonormal (max |R^T R - I| = %.3g > %.0e)", i, err, kTol));
    if (R.determinant() <= 0)
      return absl::InvalidArgumentError(
          absl::StrFormat("pose %d: rotation has determinant <= 0 (a reflection)", i));
  }
  return absl::OkStatus();
}

Aabb ModelVolume() {
  return Aabb{Vec3(kModelVolumeMin_M[0], kModelVolumeMin_M[1], kModelVolumeMin_M[2]),
              Vec3(kModelVolumeMax_M[0], kModelVolumeMax_M[1], kModelVolumeMax_M[2])};
}

bool CentroidInVolume(const float* p, const Vec3& c, const Aabb& volume_M, double* t_M) {
  bool in = true;
  for (int r = 0; r < 3; ++r) {
    const double tr = static_cast<double>(p[9 + r]) + static_cast<double>(p[3 * r]) * c.x() +
                      static_cast<double>(p[3 * r + 1]) * c.y() +
                      static_cast<double>(p[3 * r + 2]) * c.z();
    const double t = static_cast<double>(static_cast<float>(tr));
    if (t_M != nullptr) t_M[r] = t;
    if (!(t >= volume_M.min[r] && t < volume_M.max[r])) {
      in = false;
      if (t_M == nullptr) return false;
    }
  }
  return in;
}

}  // namespace scn
