// Inverse kinematics of the Franka Panda TCP: damped least squares
// (Levenberg-Marquardt with error-dependent damping) on the geometric
// Jacobian, joint limits enforced by projection after every step, with
// seeded random restarts.
//
// Frames and units: the target is X_BT, the TCP pose in the base frame B
// (metres, radians). Solutions are joint angles in radians, inside the joint
// limits. SolveIk is deterministic for given inputs and options, does not
// allocate per iteration and is safe to call concurrently.
#pragma once

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"

namespace scn::panda {

struct IkOptions {
  // Convergence: TCP position error (m) and rotation error (rad, angle of
  // R_target * R^T) below both tolerances.
  double position_tolerance = 1e-5;
  double rotation_tolerance = 1e-5;
  // Iterations per attempt; an attempt also stops early when it stalls.
  int max_iterations = 100;
  // Attempts after the one from the seed, each from a configuration drawn
  // uniformly inside the limits. An unreachable target costs all of them:
  // about 4 ms with the defaults on one core.
  int max_restarts = 200;
  // When the attempt from the seed fails, restarts continue until this many
  // solutions were found (or restarts run out); the one closest to the seed
  // (Euclidean in joint space) is returned.
  int solutions_to_compare = 2;
  // Seed of the restart generator.
  uint64_t random_seed = 0;
};

struct IkSolution {
  JointVector q = JointVector::Zero();  // inside the joint limits
  double position_error = 0;            // m, at q
  double rotation_error = 0;            // rad, at q
  int attempts = 0;                     // 1 when the seed's attempt succeeded
  int iterations = 0;                   // over all attempts
};

// Solves for a configuration whose TCP pose is X_BT_target, starting from
// `seed` (clamped into the limits). Errors: InvalidArgument for a non-finite
// target or seed or a target whose rotation is not a rotation (|R^T R - I| above
// 1e-4; the rotation is re-orthonormalised); NotFound when no attempt converges
// (unreachable, or not found within the restarts).
absl::StatusOr<IkSolution> SolveIk(const Pose& X_BT_target, const JointVector& seed,
                                   const IkOptions& options = {});

}  // namespace scn::panda
