#include "core/planning/configuration_scorer.h"

#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::planning {

InProcessScorer::InProcessScorer(std::shared_ptr<const RobotCollisionChecker> robot,
                                 const Pose& X_MB)
    : robot_(std::move(robot)), X_MB_(X_MB) {
  SCN_CHECK(robot_ != nullptr);
}

absl::Status InProcessScorer::SetScene(const float* cloud_B, int64_t n) {
  SCN_RETURN_IF_ERROR(ValidateCloud(cloud_B, n, robot_->checker().limits().max_cloud_points,
                                    "InProcessScorer::SetScene: scene cloud"));
  // The checker encodes in its model frame M: p_M = X_MB * p_B.
  std::vector<float> cloud_M(static_cast<size_t>(3 * n));
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 p_M = X_MB_ * Vec3(cloud_B[3 * i], cloud_B[3 * i + 1], cloud_B[3 * i + 2]);
    for (int k = 0; k < 3; ++k) cloud_M[3 * i + k] = static_cast<float>(p_M[k]);
  }
  SCN_ASSIGN_OR_RETURN(scene_, robot_->checker().EncodeScene(cloud_M.data(), n));
  return absl::OkStatus();
}

absl::StatusOr<ObjectHandle> InProcessScorer::AddObject(const float* cloud_O, int64_t n) {
  SCN_ASSIGN_OR_RETURN(std::shared_ptr<const ObjectEncoding> encoding,
                       robot_->checker().EncodeObject(cloud_O, n));
  ObjectHandle handle{absl::StrCat("object-", next_object_++)};
  objects_[handle.id] = std::move(encoding);
  return handle;
}

absl::Status InProcessScorer::ReleaseObject(const ObjectHandle& object) {
  if (objects_.erase(object.id) == 0) {
    return absl::NotFoundError(absl::StrCat("InProcessScorer: unknown object '", object.id, "'"));
  }
  return absl::OkStatus();
}

absl::StatusOr<const ObjectEncoding*> InProcessScorer::Find(const ObjectHandle& handle) const {
  const auto it = objects_.find(handle.id);
  if (it == objects_.end()) {
    return absl::NotFoundError(absl::StrCat("InProcessScorer: unknown object '", handle.id, "'"));
  }
  return it->second.get();
}

absl::Status InProcessScorer::ScoreConfigurations(const ConfigurationQuery& query,
                                                  RobotResult* result) const {
  if (scene_ == nullptr) {
    return absl::FailedPreconditionError("InProcessScorer: no scene (call SetScene first)");
  }
  RobotQuery q;
  q.joints = query.joints;
  q.num_configs = query.num_configs;
  q.openings = query.openings;
  q.num_openings = query.num_openings;
  q.X_MB = X_MB_;
  if (query.held.valid()) {
    SCN_ASSIGN_OR_RETURN(q.attached, Find(query.held));
    q.X_HO = query.X_HO;
  }
  q.self_collision = query.self_collision;
  q.return_links = query.return_links;
  return robot_->Check(*scene_, q, result);
}

absl::Status InProcessScorer::ScoreObjectPoses(const ObjectHandle& object, const float* poses_B,
                                               int64_t n, float* probabilities,
                                               uint8_t* out_of_volume) const {
  if (scene_ == nullptr) {
    return absl::FailedPreconditionError("InProcessScorer: no scene (call SetScene first)");
  }
  SCN_ASSIGN_OR_RETURN(const ObjectEncoding* encoding, Find(object));
  const CollisionChecker& checker = robot_->checker();
  SCN_RETURN_IF_ERROR(ValidatePoses(poses_B, n, checker.limits().max_poses_per_call));
  // X_MO = X_MB * X_BO, row by row into a per-thread buffer reused across calls.
  thread_local std::vector<float> poses_M;
  if (poses_M.size() < static_cast<size_t>(12 * n)) poses_M.resize(static_cast<size_t>(12 * n));
  for (int64_t i = 0; i < n; ++i) {
    PoseToRow12(X_MB_ * PoseFromRow12(poses_B + 12 * i), poses_M.data() + 12 * i);
  }
  return checker.ScorePoses(*scene_, *encoding, poses_M.data(), n, probabilities, out_of_volume);
}

double InProcessScorer::threshold() const {
  return robot_->checker().capabilities().default_threshold;
}

}  // namespace scn::planning
