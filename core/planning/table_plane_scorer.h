// The perceived table as exact geometry in front of any collision checker.
//
// A cloud checker answers from points it sees: a link wholly under the
// table top sits below a thin layer of table points (marching cubes makes
// a sheet of it, FCL then finds no overlap), and a link outside a learned
// checker's volume scores 0. Neither is a question a cloud can answer, but
// the planner knows the table as a plane (perception's fit), so it tests
// that exactly, for every checker alike: a robot configuration collides
// when any arm link, the hand or a finger reaches below the plane over the
// perceived table. The decorator applies the rule to every configuration
// and trajectory check before or after the inner scorer answers; object
// poses (grasp selection's gripper, placement's held object) pass
// unchanged, since the grasp sampler already tests the gripper against the
// plane and a placed object rests on it by design.
//
// The links' shapes are the built-in primitives (panda::LinkCollisionModel::
// BuiltIn(): capsules for link1..link7 and the hand, boxes for the fingers),
// which contain the collision meshes to 2 mm. link0 is the base on its
// stand and is not tested.
//
// Frames: B the robot base; the plane is z_B = z_m over the table's extent
// in the xy of B. Units: metres.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/geometry/types.h"
#include "core/planning/forwarding_scorer.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

struct TablePlane {
  double z_B = 0;  // the table top's height in B (m)
  // The table's extent in B's xy (m): a link point counts when it lies
  // over it, grown by the shape's radius.
  double min_x_B = 0, max_x_B = 0, min_y_B = 0, max_y_B = 0;
  // A link collides when its lowest point is more than this below z_B (m):
  // the plane fit's own error, so that a finger resting on the top is not
  // called a collision.
  double tolerance_m = 0.002;

  // The plane through z_B over the xy bounds of a perceived table cloud
  // (n x 3 in B); nullopt for an empty or non-finite cloud or z_B.
  static std::optional<TablePlane> FromCloud(const std::vector<float>& table_B, double z_B);
};

// Links of one configuration below the plane: X_BF holds the kNumFrames
// frames of forward kinematics (panda::ForwardKinematics). Bit k of the
// answer is set when learned link k (panda::kLearnedLinks order: link1..
// link7, hand, left finger, right finger) reaches below it.
uint32_t LinksBelowTable(const Pose* X_BF, const TablePlane& plane);

class TablePlaneScorer : public ForwardingScorer {
 public:
  explicit TablePlaneScorer(ConfigurationScorer* inner) : ForwardingScorer(inner) {}

  // The plane to test (nullopt: none, everything forwarded unchanged).
  // Not concurrently with Score* calls, as SetScene.
  void SetTable(std::optional<TablePlane> plane) { plane_ = plane; }
  const std::optional<TablePlane>& table() const { return plane_; }

  // The inner scorer's answer, then every configuration with a link below
  // the plane collides: probability 1, in the volume; with return_links,
  // those links' probabilities 1.
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override;
  // Each rollout's checks are tested against the plane first; the inner
  // scorer is asked only up to the segment of a rollout's first check below
  // it, and that check collides (CollisionCause::kScene) unless the inner
  // scorer found an earlier collision. max_probability and the step
  // probabilities cover the checks before the first collision, as the
  // interface says.
  absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                 TrajectoryResult* result) const override;

  // Checks (configurations and trajectory checks) this scorer called
  // colliding because of the plane, since it was made.
  int64_t checks_below_table() const { return below_; }

 private:
  std::optional<TablePlane> plane_;
  mutable std::atomic<int64_t> below_{0};
};

}  // namespace scn::planning
