// Collision queries for Franka Panda configurations through any
// CollisionChecker: joint configurations in, per-link and per-configuration
// collision probabilities out, in one batched engine call.
//
// Each learned link (panda::kLearnedLinks: link1..link7, hand, two fingers)
// is sampled once into a link-frame cloud and encoded as an object; a
// configuration places every link by forward kinematics, and an attached
// object (an ObjectEncoding of the same checker, held in the hand at X_HO)
// rides along as one more link. Self-collision comes from the published
// capsules (panda::SelfCollisionChecker), not from the checker.
//
// Frames: M the checker's model frame, B the robot base, L a link frame,
// H the hand, O the attached object's cloud frame. Link poses given to the
// checker are X_ML = X_MB * X_BL and X_MO = X_MB * X_BH * X_HO.
// Units: radians and metres.
//
// Thread safety: const methods may be called concurrently.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"
#include "core/engine/robot_query.h"
#include "core/geometry/types.h"

namespace scn {

namespace panda {
class LinkCollisionModel;
class SelfCollisionChecker;
}  // namespace panda

class RobotCollisionChecker {
 public:
  // Samples `points_per_link` points on each learned link of `links`
  // (area-weighted, `seed`) and encodes them with `checker`.
  // InvalidArgument for points_per_link < 1; the checker's status when it
  // cannot encode a link (naming the link).
  static absl::StatusOr<std::unique_ptr<RobotCollisionChecker>> Create(
      std::shared_ptr<const CollisionChecker> checker, const panda::LinkCollisionModel& links,
      int points_per_link = 1024, uint64_t seed = 0);
  ~RobotCollisionChecker();

  // Scores Q configurations: validate, forward kinematics, one ScoreLinks
  // call, reduction, self-collision. On error `result` is left unchanged.
  absl::Status Check(const SceneEncoding& scene, const RobotQuery& query,
                     RobotResult* result) const;

  // The same in pieces, for callers that merge many queries into one engine
  // call (the service's batcher):
  //  1. ValidateQuery: InvalidArgument naming the first NaN joint, bad
  //     opening or NaN frame.
  absl::Status ValidateQuery(const RobotQuery& query) const;
  //  2. LinkPoses: Q x NumLinks(query) x 12 pose rows (collision_checker.h
  //     layout) into caller-owned `poses`; the query must be valid.
  void LinkPoses(const RobotQuery& query, float* poses) const;
  //  3. The link encodings to score those rows with (attached object last).
  std::vector<const ObjectEncoding*> LinkEncodings(const RobotQuery& query) const;
  //  4. Summarize: from the Q x L link scores, the per-configuration result.
  void Summarize(const RobotQuery& query, const float* link_probabilities,
                 const uint8_t* link_out_of_volume, RobotResult* result) const;

  // Trajectory queries (robot_query.h, RobotTrajectories): interpolates
  // each rollout's segments, places every link once per check, and scores
  // the rollouts segment by segment (one engine call per wave: the next
  // segment of every rollout that has not collided yet), so a rollout costs
  // nothing after its first colliding segment. Answers equal Check's on the
  // same configurations, reduced. InvalidArgument for bad counts, NaN
  // joints, a bad opening or threshold, or non-finite frames;
  // ResourceExhausted when one segment of every rollout exceeds the
  // checker's max_poses_per_call link poses. `result` is unchanged on error.
  absl::Status CheckTrajectories(const SceneEncoding& scene, const TrajectoryQuery& query,
                                 TrajectoryResult* result) const;
  absl::Status ValidateTrajectories(const TrajectoryQuery& query) const;
  // sum W_r * C of a valid query.
  static int64_t NumChecks(const RobotTrajectories& trajectories);

  // Links scored per configuration: the learned links, plus one when an
  // object is attached.
  int NumLinks(const RobotQuery& query) const;
  // "link1" ... "rightfinger", then "attached".
  static std::vector<std::string> LinkNames();
  // The name of RobotResult's link column `column` (LinkNames()' entry),
  // "unknown link" outside them.
  static std::string LinkColumnName(int column);

  const CollisionChecker& checker() const { return *checker_; }
  int points_per_link() const { return points_per_link_; }

 private:
  RobotCollisionChecker() = default;
  // LinkPoses of `num_configs` configurations from their forward-kinematics
  // frames X_BF (num_configs x panda::kNumFrames) into `poses`
  // (num_configs x NumLinks x 12); only the query's frames and attachment
  // are read.
  void LinkPosesFromFrames(const RobotQuery& query, const Pose* X_BF, int64_t num_configs,
                           float* poses) const;
  // Per configuration: the largest probability over the links in the volume
  // (0 and out_of_volume = 1 when none is).
  static void ReduceLinks(int64_t num_configs, int num_links, const float* link_probabilities,
                          const uint8_t* link_out_of_volume, float* probabilities,
                          uint8_t* out_of_volume);
  std::shared_ptr<const CollisionChecker> checker_;
  std::vector<std::shared_ptr<const ObjectEncoding>> links_;
  std::unique_ptr<panda::SelfCollisionChecker> self_collision_;
  int points_per_link_ = 0;
};

}  // namespace scn
