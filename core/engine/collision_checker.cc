#include "core/engine/collision_checker.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_format.h"

namespace scn {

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

absl::Status ValidatePoses(const float* poses, int64_t n, int64_t max_poses) {
  if (n < 0) return absl::InvalidArgumentError("negative pose count");
  if (n > max_poses)
    return absl::InvalidArgumentError(
        absl::StrFormat("%d poses in one call, the limit is %d", n, max_poses));
  if (n > 0 && poses == nullptr) return absl::InvalidArgumentError("poses are null");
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

absl::StatusOr<std::shared_ptr<const SceneEncoding>> CollisionChecker::EncodeScene(
    const float* cloud_M, int64_t n) const {
  auto st = ValidateCloud(cloud_M, n, limits_.max_cloud_points, "scene");
  if (!st.ok()) return st;
  return DoEncodeScene(cloud_M, n);
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> CollisionChecker::EncodeObject(
    const float* cloud_O, int64_t n) const {
  auto st = ValidateCloud(cloud_O, n, limits_.max_cloud_points, "object");
  if (!st.ok()) return st;
  return DoEncodeObject(cloud_O, n);
}

absl::Status CollisionChecker::ScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                                          const float* poses, int64_t n, float* probabilities,
                                          uint8_t* out_of_volume) const {
  auto st = ValidatePoses(poses, n, limits_.max_poses_per_call);
  if (!st.ok()) return st;
  if (n > 0 && (probabilities == nullptr || out_of_volume == nullptr))
    return absl::InvalidArgumentError("output buffers are null");
  return DoScorePoses(scene, object, poses, n, probabilities, out_of_volume);
}

absl::Status CollisionChecker::ScoreLinks(const SceneEncoding& scene,
                                          const ObjectEncoding* const* links, int num_links,
                                          const float* poses, int64_t num_configs,
                                          float* probabilities, uint8_t* out_of_volume) const {
  if (num_links <= 0 || links == nullptr) return absl::InvalidArgumentError("no links given");
  for (int l = 0; l < num_links; ++l)
    if (links[l] == nullptr)
      return absl::InvalidArgumentError(absl::StrFormat("link %d has no encoding", l));
  if (num_configs < 0 || num_configs > limits_.max_poses_per_call / num_links)
    return absl::InvalidArgumentError("too many configurations in one call");
  auto st = ValidatePoses(poses, num_configs * num_links, limits_.max_poses_per_call);
  if (!st.ok()) return st;
  if (num_configs > 0 && (probabilities == nullptr || out_of_volume == nullptr))
    return absl::InvalidArgumentError("output buffers are null");
  return DoScoreLinks(scene, links, num_links, poses, num_configs, probabilities, out_of_volume);
}

absl::Status CollisionChecker::DoScoreLinks(const SceneEncoding& scene,
                                            const ObjectEncoding* const* links, int num_links,
                                            const float* poses, int64_t num_configs,
                                            float* probabilities, uint8_t* out_of_volume) const {
  std::vector<float> link_poses(num_configs * 12), p(num_configs);
  std::vector<uint8_t> f(num_configs);
  for (int l = 0; l < num_links; ++l) {
    for (int64_t q = 0; q < num_configs; ++q)
      std::copy_n(poses + (q * num_links + l) * 12, 12, &link_poses[q * 12]);
    auto st = DoScorePoses(scene, *links[l], link_poses.data(), num_configs, p.data(), f.data());
    if (!st.ok()) return st;
    for (int64_t q = 0; q < num_configs; ++q) {
      probabilities[q * num_links + l] = p[q];
      out_of_volume[q * num_links + l] = f[q];
    }
  }
  return absl::OkStatus();
}

}  // namespace scn
