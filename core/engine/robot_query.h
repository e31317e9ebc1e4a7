// The robot query and its result: one set of types for the engine, the
// service and its client, so no layer copies them field by field. Plain data,
// no proto and no engine code, so the service's client can use them without
// linking the engine.
//
// A query is the configurations (RobotConfigurations, the same wherever it
// travels) plus two things each layer says its own way: where the robot base
// stands (the engine: X_MB in the checker's model frame; the service and its
// client: X_WB in the client's world) and which object rides in the hand (an
// encoding, a cached entry, an uploaded id).
//
// Frames: M the checker's model frame, W the client's world, B the robot
// base, H the hand, O the attached object's cloud frame. Units: radians and
// metres.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/types.h"
#include "core/robot/panda_model.h"

namespace scn {

class ObjectEncoding;

// Q Panda configurations and what to compute for them. The arrays belong to
// the caller and must outlive the call they are passed to.
struct RobotConfigurations {
  const double* joints = nullptr;  // Q x 7, row-major, radians
  int64_t num_configs = 0;         // Q
  // Finger openings (m, each in [0, 0.08]): none (fully open), one for all
  // configurations, or Q.
  const double* openings = nullptr;
  int64_t num_openings = 0;
  Pose X_HO = Pose::Identity();  // the attached object in the hand, when one is attached
  bool self_collision = true;    // run the capsule self-collision check
  bool return_links = false;     // fill RobotResult::link_* (Q x L)
};

// The engine's query (RobotCollisionChecker): the configurations, the base in
// the checker's model frame and an optional attached object, an encoding made
// by the same checker and held rigidly in the hand at X_HO.
struct RobotQuery : RobotConfigurations {
  Pose X_MB = Pose::Identity();
  const ObjectEncoding* attached = nullptr;
};

// Scores per configuration (and per link when asked for). Pose queries fill
// probabilities and out_of_volume only, one value per pose.
struct RobotResult {
  // Q values: the largest link probability over the links inside the
  // checker's volume; out_of_volume = 1 (probability 0) when no link is.
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
  // Q values: self-collision (only with RobotConfigurations::self_collision)
  // and whether the configuration respects the joint limits (always).
  std::vector<uint8_t> self_collision;
  std::vector<uint8_t> within_limits;
  // With return_links: Q x num_links, configuration-major, in
  // RobotCollisionChecker::LinkNames() order (the attached object last when
  // present).
  int num_links = 0;
  std::vector<float> link_probabilities;
  std::vector<uint8_t> link_out_of_volume;
};

// R rollouts checked along straight joint-space segments, cut at their
// first collision (RobotCollisionChecker::CheckTrajectories). Rollout r is a
// start configuration and W_r >= 0 waypoints; segment k runs from waypoint
// k - 1 (the start for k = 0) to waypoint k and is checked at C
// configurations q = a + (s / C) (b - a), s = 1..C, computed in double from
// the float32 values (its end included, its start not). Rollout r has
// W_r * C checks numbered in order from 0. A check collides when its
// probability exceeds `threshold`, it self-collides (with self_collision) or
// it leaves the joint limits: RobotResult's per-configuration answers on the
// same configurations, reduced.
struct RobotTrajectories {
  // (R + sum W_r) x 7 float32, radians: rollout 0's start and waypoints,
  // then rollout 1's, ... (float32: the service's wire layout, so a decoded
  // request is used in place).
  const float* joints = nullptr;
  const int32_t* waypoint_counts = nullptr;  // R values W_r >= 0
  int64_t num_rollouts = 0;                  // R
  int checks_per_segment = 1;                // C >= 1
  double opening = 0.08;                     // finger opening for every check, m in [0, 0.08]
  Pose X_HO = Pose::Identity();              // the attached object in the hand
  bool self_collision = true;
  float threshold = 0.5f;           // collision iff probability > threshold
  bool return_step_probabilities = false;
};

// Check s (1..C) of the segment from waypoint a to waypoint b (7 float32
// joints each), as RobotTrajectories defines it: q = a + (s / C) (b - a),
// in double. Every layer that checks trajectories (the engine, the scorer
// interface's default, the planner's table plane) computes its checks
// here, so they agree to the bit.
inline void TrajectoryCheck(const float* a, const float* b, int s, int C, double* q) {
  const double t = static_cast<double>(s) / C;
  for (int j = 0; j < panda::kNumJoints; ++j) {
    const double aj = a[j], bj = b[j];
    q[j] = aj + t * (bj - aj);
  }
}

// The engine's trajectory query: as RobotQuery, the base in the checker's
// model frame and an optional attached encoding of the same checker.
struct TrajectoryQuery : RobotTrajectories {
  Pose X_MB = Pose::Identity();
  const ObjectEncoding* attached = nullptr;
};

// Why a rollout's first colliding check collides (the first that applies).
enum class CollisionCause : uint8_t { kNone = 0, kScene = 1, kSelf = 2, kLimits = 3 };

// R values per field.
struct TrajectoryResult {
  std::vector<int32_t> first_collision;  // check index, -1 when none collides
  std::vector<uint8_t> cause;            // CollisionCause
  // The largest probability among the checks before the first collision
  // (all checks when none collides); 0 for none.
  std::vector<float> max_probability;
  // With return_step_probabilities: rollout r's checks 0..first_collision[r]
  // (all W_r * C when none collides), rollouts back to back.
  std::vector<float> step_probabilities;
  int64_t checks_scored = 0;  // configurations scored against the scene
  // Where the engine's time went: interpolation, kinematics, self-collision
  // and limits; and the checker's scoring.
  double kinematics_seconds = 0;
  double scoring_seconds = 0;
};

}  // namespace scn
