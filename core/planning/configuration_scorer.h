// The one collision-scoring interface the planning algorithms use: robot
// configurations (arm, hand, fingers and an optional held object) and free
// object poses (a gripper or a held object placed alone) scored against the
// current scene, in batches. The planner never sees a checker or a channel:
// InProcessScorer adapts a RobotCollisionChecker in this process; a client of
// the collision service implements the same interface over its robot and
// pose queries (scene upload with X_WM, object upload giving a content id,
// QueryRobot with attached_object_id and X_HO, QueryPoses), W = B.
//
// Frames: B is the robot base; every cloud and pose given here is in B
// (scene clouds, poses X_BO), object clouds in their own frame O, X_HO the
// held object in the hand frame H. Units: radians and metres.
//
// Layouts: joints Q x 7 row-major double; poses n x 12 row-major float
// (collision_checker.h: R row-major, then the translation).
//
// Thread safety: Score* calls may run concurrently with each other; SetScene
// and AddObject must not run concurrently with anything on the same scorer.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/robot_checker.h"
#include "core/geometry/types.h"
#include "core/planning/thresholds.h"

namespace scn::planning {

// An object known to a scorer (a content id, a cache key): opaque to the
// planner, valid for the scorer that returned it.
struct ObjectHandle {
  std::string id;
  bool valid() const { return !id.empty(); }
};

// Q configurations to score. The result type is the engine's RobotResult
// (probabilities, out_of_volume, self_collision, within_limits; Q values).
struct ConfigurationQuery {
  const double* joints = nullptr;  // Q x 7, row-major, radians
  int64_t num_configs = 0;         // Q
  // Finger openings (m, in [0, 0.08]): none (fully open), one for all, or Q.
  const double* openings = nullptr;
  int64_t num_openings = 0;
  ObjectHandle held;             // optional object in the hand
  Pose X_HO = Pose::Identity();  // its pose in the hand frame H
  bool self_collision = true;
  // Also fill RobotResult::link_probabilities (Q x links, link1..link7,
  // hand, leftfinger, rightfinger, then the held object).
  bool return_links = false;
};

// R rollouts to check along their segments, cut at the first collision
// (core/engine/robot_query.h, RobotTrajectories: the layout, the
// interpolation, the collision rule and the answer), with the held object
// as a handle of this scorer.
struct TrajectoryScoringQuery : RobotTrajectories {
  ObjectHandle held;  // optional object in the hand, at X_HO
};

class ConfigurationScorer {
 public:
  virtual ~ConfigurationScorer() = default;

  // Replaces the scene: cloud_B is n x 3 float, the robot and any held or
  // target object already removed. InvalidArgument for a bad cloud.
  virtual absl::Status SetScene(const float* cloud_B, int64_t n) = 0;
  // Makes an object (n x 3 float in its frame O) known; the same cloud may
  // return the same handle.
  virtual absl::StatusOr<ObjectHandle> AddObject(const float* cloud_O, int64_t n) = 0;
  // Forgets an object (a held object once it is put down); NotFound for an
  // unknown handle. A service may keep it cached for other clients.
  virtual absl::Status ReleaseObject(const ObjectHandle& object) = 0;

  // Scores Q configurations into `result` (resized to Q; reuse it across
  // calls to avoid allocations). FailedPrecondition without a scene,
  // NotFound for an unknown held handle, InvalidArgument for bad joints or
  // openings; `result` is unchanged on error.
  virtual absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                           RobotResult* result) const = 0;
  // Checks R rollouts into `result` (R values per field). The default
  // interpolates every check and asks ScoreConfigurations once, then
  // reduces (a scorer that records questions keeps seeing configurations);
  // the in-process and service scorers override it with the engine's
  // cut-at-first-collision query, whose answers are the same. Errors as
  // ScoreConfigurations', and InvalidArgument for bad counts.
  virtual absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                         TrajectoryResult* result) const;
  // Scores n poses X_BO of `object` alone: probabilities and out_of_volume
  // (caller-owned, n each; out of volume scores 0).
  virtual absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                        float* probabilities, uint8_t* out_of_volume) const = 0;

  // The checker's own threshold: collision iff probability > it. The
  // planner's checks take theirs from ResolveThresholds, which starts here.
  virtual double threshold() const = 0;
  // Where threshold() comes from, for logs ("default_threshold": the
  // checker's calibrated one; a service scorer may report the model's
  // "planner_threshold").
  virtual std::string threshold_source() const { return "default_threshold"; }
  // The model's per-question operating points (0: none; `all` unused),
  // ResolveThresholds' `model`. A decorator forwards its inner scorer's.
  virtual ThresholdOverrides question_thresholds() const { return {}; }
};

// The in-process adapter: one checker, one RobotCollisionChecker, the
// scene volume at X_MB (the pose of B in the checker's model frame M).
class InProcessScorer : public ConfigurationScorer {
 public:
  InProcessScorer(std::shared_ptr<const RobotCollisionChecker> robot, const Pose& X_MB);

  absl::Status SetScene(const float* cloud_B, int64_t n) override;
  absl::StatusOr<ObjectHandle> AddObject(const float* cloud_O, int64_t n) override;
  absl::Status ReleaseObject(const ObjectHandle& object) override;
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override;
  absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                 TrajectoryResult* result) const override;
  absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                float* probabilities, uint8_t* out_of_volume) const override;
  double threshold() const override;

  const Pose& X_MB() const { return X_MB_; }

 private:
  absl::StatusOr<const ObjectEncoding*> Find(const ObjectHandle& handle) const;

  std::shared_ptr<const RobotCollisionChecker> robot_;
  Pose X_MB_;
  std::shared_ptr<const SceneEncoding> scene_;
  std::map<std::string, std::shared_ptr<const ObjectEncoding>> objects_;
  int64_t next_object_ = 1;
};

// The configurations a trajectory query checks, in order (sum W_r * C rows
// of 7 doubles, the engine's interpolation), and the reduction of their
// per-configuration answers to the trajectory answer: what the default
// ScoreTrajectories does, and what tests compare the engine's query with.
// InvalidArgument for negative counts or C < 1.
absl::StatusOr<std::vector<double>> InterpolateTrajectories(const RobotTrajectories& query);
TrajectoryResult ReduceTrajectories(const RobotTrajectories& query, const RobotResult& checks);

}  // namespace scn::planning
