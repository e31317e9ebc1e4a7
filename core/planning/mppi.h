// Sampling-based joint-space motion planning toward a set of goal
// configurations, checked by a ConfigurationScorer.
//
// kBestOfN (default; the paper's sampler as its reference code runs it):
// rollout i follows the straight joint-space ray from q0 along
// d_i = normalize(d + N(0, noise^2 I)), d the unit direction to the goal
// nearest q0 (rollout 0 purely greedy, d_0 = d), `step` radians a waypoint,
// each waypoint clipped to the joint limits. Every segment is checked at
// `checks_per_segment` interpolated points (its end included) with the held
// object attached, all T rollouts in ONE trajectory query
// (ConfigurationScorer::ScoreTrajectories: the scorer interpolates and
// stops checking a rollout at its first collision); a check
// collides when its probability exceeds the threshold (the scorer's, the
// one grasp and placement selection use, unless collision_threshold is
// set), it
// self-collides or it leaves the limits. A rollout is cut before its first
// colliding segment and then at its lowest-cost waypoint (cost = joint L2
// distance to the nearest goal); the best rollout is the plan.
//
// kWeighted (Williams et al.): a mean control sequence U (H joint steps) is
// kept across calls; T perturbed sequences U + eps_i (eps ~ N(0, sigma^2),
// sigma = control_noise) are rolled out and checked in one call; cost
// S_i = sum_k dist(q_ik) + collision_cost per step from the first
// collision on + smoothness * sum_k |u_ik - u_i(k-1)|^2; weights
// w = softmax(-(S - min S) / lambda); U <- U + sum_i w_i eps_i; the mean
// is rolled out and checked (a second, H * C call) and cut like a best-of-N
// rollout; the plan is the mean's unless the best sample (cut the same way)
// ends closer to a goal, which keeps the robot moving while the mean is
// still blocked. U is shifted by one step for the next call.
//
// Frames and units: joint space, radians. A planner owns its buffers
// (allocated for the configured T, H, C once) and its random stream: Plan
// is not thread-safe; use one planner per thread.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/random.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/thresholds.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

enum class MppiMethod { kBestOfN, kWeighted };

struct MppiOptions {
  MppiMethod method = MppiMethod::kBestOfN;
  int rollouts = 200;                 // T
  int horizon = 40;                   // H waypoints per rollout
  double step = 0.05;                 // rad between waypoints (joint-space L2)
  double noise = 0.08;                // best-of-N: std-dev of the direction perturbation
  int checks_per_segment = 10;        // C interpolated checks per segment
  // Probability above which a check collides, in (0, 1]
  // (Thresholds::mppi of ResolveThresholds; unset: Create refuses). One
  // threshold for the policy's arm checks: placements selected at one
  // threshold and planned toward at a lower one were unreachable (their
  // goal configurations "collided").
  double collision_threshold = kUnsetThreshold;
  // Best-of-N only: check each rollout only up to its lowest-cost waypoint
  // (ignoring collisions). Exact: a rollout is cut at its lowest-cost free
  // waypoint, and nothing beyond the unconstrained lowest-cost one can be
  // that, so the plan is the same as with every segment checked, from fewer
  // configurations (about half when the goal is one horizon away or less).
  bool skip_beyond_best = true;
  // Weighted MPPI only.
  double lambda = 1.0;           // temperature
  double control_noise = 0.02;   // rad, std-dev of a per-step perturbation
  double collision_cost = 10.0;  // per step from the first collision on
  double smoothness = 1.0;       // weight of sum |u_k - u_(k-1)|^2
  uint64_t seed = 0;
};

struct MppiResult {
  // The plan: waypoints after q0 (L x 7 as JointVectors), empty when no
  // rollout got closer to a goal than q0 without colliding.
  std::vector<panda::JointVector> trajectory;
  double start_cost = 0;  // distance from q0 to the nearest goal
  double cost = 0;        // distance from the plan's end to the nearest goal
  int best_rollout = -1;  // the rollout returned; -1: the weighted method's mean
  int goal_index = -1;    // the goal nearest the plan's end
  int64_t configurations_checked = 0;  // scored by the scorer (cut at first collisions)
  int scorer_calls = 0;
  // Per rollout: waypoints before the first colliding segment among those
  // checked (T values; with skip_beyond_best at most the checked ones).
  std::vector<int> collision_free_steps;
};

class MppiPlanner {
 public:
  // InvalidArgument for rollouts < 1, horizon < 1, checks_per_segment < 1,
  // non-positive step, negative noise, lambda <= 0.
  static absl::StatusOr<MppiPlanner> Create(const MppiOptions& options = {});

  // Plans from q0 toward the nearest of `goals` (G >= 1, within limits).
  // `opening`: the finger opening during the motion (m); `held`/`X_HO`: an
  // object in the hand (ConfigurationQuery). InvalidArgument for no goals or
  // non-finite inputs; the scorer's status when it fails.
  absl::StatusOr<MppiResult> Plan(const ConfigurationScorer& scorer, const panda::JointVector& q0,
                                  const std::vector<panda::JointVector>& goals, double opening,
                                  const ObjectHandle& held = {},
                                  const Pose& X_HO = Pose::Identity());

  // Rollout waypoints of the last call, (T + 1) x (H + 1) x 7 (row 0 of
  // each rollout is q0): the T samples, then the weighted method's mean
  // (unused by best-of-N). For pictures.
  const std::vector<double>& rollouts() const { return waypoints_; }
  // Forgets the weighted method's mean (a new goal, a new state).
  void Reset() { mean_valid_ = false; }
  const MppiOptions& options() const { return options_; }

 private:
  explicit MppiPlanner(const MppiOptions& options);
  // Checks rollouts [first, first + count) of waypoints_ in one trajectory
  // query (ConfigurationScorer::ScoreTrajectories, cut at each rollout's
  // first collision) and sets their free_steps_ (leading collision-free
  // segments).
  absl::Status CheckRollouts(const ConfigurationScorer& scorer, int first, int count,
                             double opening, const ObjectHandle& held, const Pose& X_HO,
                             MppiResult* result);
  // The nearest goal's distance and index.
  double GoalDistance(const double* q, const std::vector<panda::JointVector>& goals,
                      int* index) const;
  // Cuts rollout i at its lowest-cost waypoint among the free ones; returns
  // that waypoint index (0: q0) and its cost.
  int BestWaypoint(int i, const std::vector<panda::JointVector>& goals, double* cost) const;
  absl::Status PlanBestOfN(const ConfigurationScorer& scorer, const panda::JointVector& q0,
                           const std::vector<panda::JointVector>& goals, double opening,
                           const ObjectHandle& held, const Pose& X_HO, MppiResult* result);
  absl::Status PlanWeighted(const ConfigurationScorer& scorer, const panda::JointVector& q0,
                            const std::vector<panda::JointVector>& goals, double opening,
                            const ObjectHandle& held, const Pose& X_HO, MppiResult* result);
  void Emit(int rollout, int end, const std::vector<panda::JointVector>& goals,
            MppiResult* result) const;

  MppiOptions options_;
  Rng rng_;
  // Rollout slots: T samples, then (weighted) the updated mean in slot T.
  std::vector<double> waypoints_;  // (T + 1) x (H + 1) x 7
  // The rollouts as one trajectory query: (T + 1) x (H + 1) x 7 float32
  // rows (each rollout's start and checked waypoints, packed) and T + 1
  // waypoint counts; its answers reused across calls.
  std::vector<float> rollout_joints_;
  std::vector<int32_t> rollout_counts_;
  TrajectoryResult answers_;
  std::vector<int> free_steps_;    // T + 1
  std::vector<int> check_steps_;   // T + 1: segments checked per rollout (H unless skipped)
  // Weighted method state: mean H x 7, perturbations T x H x 7, costs T.
  std::vector<double> mean_, eps_, costs_;
  bool mean_valid_ = false;
};

}  // namespace scn::planning
