#include "client/collision_service.h"

#include "absl/strings/str_cat.h"

namespace scn::client {

absl::Status CollisionService::CheckArray(const char* call, const char* what, const float* data,
                                          int64_t n) {
  if (n < 0)
    return absl::InvalidArgumentError(
        absl::StrCat(call, ": a negative count of ", what, " (", n, ")"));
  if (n > 0 && data == nullptr)
    return absl::InvalidArgumentError(absl::StrCat(call, ": ", n, " ", what, " but no array"));
  return absl::OkStatus();
}

absl::StatusOr<UploadResult> CollisionService::UploadScene(const float* cloud_W, int64_t n,
                                                           const Pose* X_WM,
                                                           const std::string& checker) {
  if (absl::Status s = CheckArray("UploadScene", "points", cloud_W, n); !s.ok()) return s;
  return DoUploadScene(cloud_W, n, X_WM, checker);
}

absl::StatusOr<UploadResult> CollisionService::UploadObject(const float* cloud_O, int64_t n,
                                                            const std::string& checker) {
  if (absl::Status s = CheckArray("UploadObject", "points", cloud_O, n); !s.ok()) return s;
  return DoUploadObject(cloud_O, n, checker);
}

absl::StatusOr<QueryResult> CollisionService::QueryPoses(const std::string& scene_id,
                                                         const std::string& object_id,
                                                         const float* poses_W, int64_t n,
                                                         std::optional<float> threshold) {
  if (absl::Status s = CheckArray("QueryPoses", "poses", poses_W, n); !s.ok()) return s;
  return DoQueryPoses(scene_id, object_id, poses_W, n, threshold);
}

absl::StatusOr<QueryResult> CollisionService::QueryRobot(const std::string& scene_id,
                                                         const RobotQuery& query,
                                                         std::optional<float> threshold) {
  return DoQueryRobot(scene_id, query, threshold);
}

absl::StatusOr<TrajectoryQueryResult> CollisionService::QueryTrajectories(
    const std::string& scene_id, const TrajectoryRequest& query, std::optional<float> threshold) {
  const RobotTrajectories& t = query.rollouts;
  if (t.num_rollouts < 0)
    return absl::InvalidArgumentError(
        absl::StrCat("QueryTrajectories: a negative count of rollouts (", t.num_rollouts, ")"));
  if (t.num_rollouts > 0 && (t.waypoint_counts == nullptr || t.joints == nullptr))
    return absl::InvalidArgumentError(
        absl::StrCat("QueryTrajectories: ", t.num_rollouts, " rollouts but no arrays"));
  for (int64_t r = 0; r < t.num_rollouts; ++r)
    if (t.waypoint_counts[r] < 0)
      return absl::InvalidArgumentError(
          absl::StrCat("QueryTrajectories: rollout ", r, " has a negative waypoint count"));
  return DoQueryTrajectories(scene_id, query, threshold);
}

absl::StatusOr<int> CollisionService::Release(const std::vector<std::string>& ids,
                                              std::vector<std::string>* not_found) {
  return DoRelease(ids, not_found);
}

absl::StatusOr<ServerInfo> CollisionService::GetServerInfo() { return DoGetServerInfo(); }

}  // namespace scn::client
