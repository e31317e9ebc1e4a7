#include "core/planning/configuration_scorer.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

absl::StatusOr<std::vector<double>> InterpolateTrajectories(const RobotTrajectories& query) {
  if (query.num_rollouts < 0 || query.checks_per_segment < 1)
    return absl::InvalidArgumentError("trajectories: negative rollout count or C < 1");
  if (query.num_rollouts > 0 && (query.joints == nullptr || query.waypoint_counts == nullptr))
    return absl::InvalidArgumentError("trajectories: joints or waypoint counts are missing");
  constexpr int kJ = panda::kNumJoints;
  const int C = query.checks_per_segment;
  std::vector<double> checks;
  const float* row = query.joints;
  for (int64_t r = 0; r < query.num_rollouts; ++r) {
    const int32_t W = query.waypoint_counts[r];
    if (W < 0) return absl::InvalidArgumentError("trajectories: a negative waypoint count");
    for (int32_t k = 0; k < W; ++k, row += kJ) {
      for (int s = 1; s <= C; ++s) {
        checks.resize(checks.size() + kJ);
        TrajectoryCheck(row, row + kJ, s, C, &checks[checks.size() - kJ]);
      }
    }
    row += kJ;  // past the rollout's last waypoint
  }
  return checks;
}

TrajectoryResult ReduceTrajectories(const RobotTrajectories& query, const RobotResult& checks) {
  TrajectoryResult out;
  const int64_t R = query.num_rollouts;
  out.first_collision.assign(R, -1);
  out.cause.assign(R, static_cast<uint8_t>(CollisionCause::kNone));
  out.max_probability.assign(R, 0.f);
  out.checks_scored = static_cast<int64_t>(checks.probabilities.size());
  size_t row = 0;
  for (int64_t r = 0; r < R; ++r) {
    const int64_t n = static_cast<int64_t>(query.waypoint_counts[r]) * query.checks_per_segment;
    for (int64_t k = 0; k < n; ++k) {
      const float p = checks.probabilities[row + k];
      if (query.return_step_probabilities) out.step_probabilities.push_back(p);
      CollisionCause cause = CollisionCause::kNone;
      if (p > query.threshold)
        cause = CollisionCause::kScene;
      else if (!checks.self_collision.empty() && checks.self_collision[row + k] != 0)
        cause = CollisionCause::kSelf;
      else if (checks.within_limits[row + k] == 0)
        cause = CollisionCause::kLimits;
      if (cause != CollisionCause::kNone) {
        out.first_collision[r] = static_cast<int32_t>(k);
        out.cause[r] = static_cast<uint8_t>(cause);
        break;
      }
      out.max_probability[r] = std::max(out.max_probability[r], p);
    }
    row += n;
  }
  return out;
}

absl::Status ConfigurationScorer::ScoreTrajectories(const TrajectoryScoringQuery& query,
                                                    TrajectoryResult* result) const {
  SCN_ASSIGN_OR_RETURN(std::vector<double> checks, InterpolateTrajectories(query));
  TrajectoryResult out;
  if (!checks.empty()) {
    ConfigurationQuery c;
    c.joints = checks.data();
    c.num_configs = static_cast<int64_t>(checks.size()) / panda::kNumJoints;
    c.openings = &query.opening;
    c.num_openings = 1;
    c.held = query.held;
    c.X_HO = query.X_HO;
    c.self_collision = query.self_collision;
    RobotResult scores;
    SCN_RETURN_IF_ERROR(ScoreConfigurations(c, &scores));
    out = ReduceTrajectories(query, scores);
  } else {
    out = ReduceTrajectories(query, RobotResult{});
  }
  *result = std::move(out);
  return absl::OkStatus();
}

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

absl::Status InProcessScorer::ScoreTrajectories(const TrajectoryScoringQuery& query,
                                                TrajectoryResult* result) const {
  if (scene_ == nullptr) {
    return absl::FailedPreconditionError("InProcessScorer: no scene (call SetScene first)");
  }
  TrajectoryQuery q;
  static_cast<RobotTrajectories&>(q) = query;
  q.X_MB = X_MB_;
  if (query.held.valid()) {
    SCN_ASSIGN_OR_RETURN(q.attached, Find(query.held));
  }
  return robot_->CheckTrajectories(*scene_, q, result);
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
