#include "core/engine/collision_checker.h"

#include <vector>

#include "absl/strings/str_format.h"
#include "core/common/status.h"

namespace scn {
namespace {

// The link list and the configuration count of a ScoreLinks call.
absl::Status CheckLinkCall(const ObjectEncoding* const* links, int num_links, int64_t num_configs,
                           int64_t max_poses_per_call) {
  if (num_links <= 0 || links == nullptr) return absl::InvalidArgumentError("no links given");
  for (int l = 0; l < num_links; ++l)
    if (links[l] == nullptr)
      return absl::InvalidArgumentError(absl::StrFormat("link %d has no encoding", l));
  if (num_configs < 0 || num_configs > max_poses_per_call / num_links)
    return absl::InvalidArgumentError("too many configurations in one call");
  return absl::OkStatus();
}

}  // namespace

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
  return ScoreValidatedPoses(scene, object, poses, n, probabilities, out_of_volume);
}

absl::Status CollisionChecker::ScoreValidatedPoses(const SceneEncoding& scene,
                                                   const ObjectEncoding& object, const float* poses,
                                                   int64_t n, float* probabilities,
                                                   uint8_t* out_of_volume) const {
  auto st = ValidatePoseCount(poses, n, limits_.max_poses_per_call);
  if (!st.ok()) return st;
  if (n > 0 && (probabilities == nullptr || out_of_volume == nullptr))
    return absl::InvalidArgumentError("output buffers are null");
  return DoScorePoses(scene, object, poses, n, probabilities, out_of_volume);
}

absl::Status CollisionChecker::ScoreLinks(const SceneEncoding& scene,
                                          const ObjectEncoding* const* links, int num_links,
                                          const float* poses, int64_t num_configs,
                                          float* probabilities, uint8_t* out_of_volume) const {
  SCN_RETURN_IF_ERROR(CheckLinkCall(links, num_links, num_configs, limits_.max_poses_per_call));
  auto st = ValidatePoses(poses, num_configs * num_links, limits_.max_poses_per_call);
  if (!st.ok()) return st;
  return ScoreValidatedLinks(scene, links, num_links, poses, num_configs, probabilities,
                             out_of_volume);
}

absl::Status CollisionChecker::ScoreValidatedLinks(const SceneEncoding& scene,
                                                   const ObjectEncoding* const* links,
                                                   int num_links, const float* poses,
                                                   int64_t num_configs, float* probabilities,
                                                   uint8_t* out_of_volume) const {
  SCN_RETURN_IF_ERROR(CheckLinkCall(links, num_links, num_configs, limits_.max_poses_per_call));
  if (num_configs > 0 && poses == nullptr) return absl::InvalidArgumentError("poses are null");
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
