#include "core/planning/mppi.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/status.h"

namespace scn::planning {
namespace {

constexpr int kJ = panda::kNumJoints;

double Clip(double v, int j) {
  return std::clamp(v, panda::kLowerLimits[j], panda::kUpperLimits[j]);
}

bool Finite(const panda::JointVector& q) { return q.allFinite(); }

// A waypoint joint as the trajectory query's float32, rounded toward the
// inside of the limits when the double was within them: a waypoint clipped
// onto a limit must not land an ulp beyond it and read as a limit violation.
float ToFloatWithinLimits(double v, int j) {
  float f = static_cast<float>(v);
  const double lo = panda::kLowerLimits[j], hi = panda::kUpperLimits[j];
  if (v >= lo && v <= hi) {
    if (f > hi) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    if (f < lo) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  }
  return f;
}

}  // namespace

absl::StatusOr<MppiPlanner> MppiPlanner::Create(const MppiOptions& o) {
  if (o.rollouts < 1 || o.horizon < 1 || o.checks_per_segment < 1) {
    return absl::InvalidArgumentError(
        "MppiPlanner: rollouts, horizon and checks_per_segment must be >= 1");
  }
  if (!(o.step > 0) || !(o.noise >= 0) || !(o.lambda > 0) || !(o.control_noise >= 0) ||
      !(o.collision_cost >= 0) ||
      !(o.smoothness >= 0)) {
    return absl::InvalidArgumentError(
        "MppiPlanner: step and lambda must be > 0; noise, control_noise, collision_cost and "
        "smoothness >= 0");
  }
  SCN_RETURN_IF_ERROR(ValidateThreshold(o.collision_threshold, "MppiPlanner", "collision_threshold"));
  return MppiPlanner(o);
}

MppiPlanner::MppiPlanner(const MppiOptions& o) : options_(o), rng_(o.seed) {
  // Every buffer sized once for the configured T, H, C: Plan allocates only
  // the returned trajectory.
  const size_t T = o.rollouts, H = o.horizon;
  waypoints_.resize((T + 1) * (H + 1) * kJ);
  rollout_joints_.resize((T + 1) * (H + 1) * kJ);
  rollout_counts_.resize(T + 1);
  free_steps_.resize(T + 1);
  check_steps_.assign(T + 1, static_cast<int>(H));
  mean_.resize(H * kJ);
  eps_.resize(T * H * kJ);
  costs_.resize(T);
}

double MppiPlanner::GoalDistance(const double* q, const std::vector<panda::JointVector>& goals,
                                 int* index) const {
  double best = std::numeric_limits<double>::infinity();
  for (size_t g = 0; g < goals.size(); ++g) {
    double d2 = 0;
    for (int j = 0; j < kJ; ++j) d2 += (q[j] - goals[g][j]) * (q[j] - goals[g][j]);
    if (d2 < best) {
      best = d2;
      if (index != nullptr) *index = static_cast<int>(g);
    }
  }
  return std::sqrt(best);
}

absl::Status MppiPlanner::CheckRollouts(const ConfigurationScorer& scorer, int first, int count,
                                        double opening, const ObjectHandle& held, const Pose& X_HO,
                                        MppiResult* result) {
  const int H = options_.horizon, C = options_.checks_per_segment;
  const int end = first + count;
  // Rollout i is its start and its first check_steps_[i] waypoints, in the
  // float32 layout of a trajectory query, rollouts back to back. The
  // waypoints take the float values back, so that a plan is exactly the
  // polyline that was checked (not one an ulp away, across an obstacle's
  // boundary).
  float* const row0 = &rollout_joints_[static_cast<size_t>(first) * (H + 1) * kJ];
  float* row = row0;
  for (int i = first; i < end; ++i) {
    double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
    for (int k = 0; k <= check_steps_[i]; ++k, row += kJ)
      for (int j = 0; j < kJ; ++j) {
        row[j] = ToFloatWithinLimits(w[k * kJ + j], j);
        if (k > 0) w[k * kJ + j] = row[j];  // q0 stays the caller's
      }
    rollout_counts_[i] = check_steps_[i];
  }
  TrajectoryScoringQuery query;
  query.joints = row0;
  query.waypoint_counts = &rollout_counts_[first];
  query.num_rollouts = count;
  query.checks_per_segment = C;
  query.opening = opening;
  query.held = held;
  query.X_HO = X_HO;
  query.self_collision = true;
  query.threshold = static_cast<float>(options_.collision_threshold);
  SCN_RETURN_IF_ERROR(scorer.ScoreTrajectories(query, &answers_));
  result->configurations_checked += answers_.checks_scored;
  ++result->scorer_calls;
  for (int i = first; i < end; ++i) {
    const int32_t hit = answers_.first_collision[i - first];
    free_steps_[i] = hit < 0 ? check_steps_[i] : hit / C;  // segments before the colliding one
  }
  return absl::OkStatus();
}

int MppiPlanner::BestWaypoint(int i, const std::vector<panda::JointVector>& goals,
                              double* cost) const {
  const int H = options_.horizon;
  const double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
  int best = 0;
  *cost = GoalDistance(w, goals, nullptr);
  for (int k = 1; k <= free_steps_[i]; ++k) {
    const double c = GoalDistance(w + k * kJ, goals, nullptr);
    if (c < *cost) {  // strict: the earliest of equal waypoints
      *cost = c;
      best = k;
    }
  }
  return best;
}

void MppiPlanner::Emit(int rollout, int end, const std::vector<panda::JointVector>& goals,
                       MppiResult* result) const {
  const int H = options_.horizon;
  const double* w = &waypoints_[static_cast<size_t>(rollout) * (H + 1) * kJ];
  result->trajectory.reserve(end);
  for (int k = 1; k <= end; ++k)
    result->trajectory.push_back(Eigen::Map<const panda::JointVector>(w + k * kJ));
  result->cost = GoalDistance(w + end * kJ, goals, &result->goal_index);
  result->collision_free_steps.assign(free_steps_.begin(), free_steps_.begin() + options_.rollouts);
}

absl::StatusOr<MppiResult> MppiPlanner::Plan(const ConfigurationScorer& scorer,
                                             const panda::JointVector& q0,
                                             const std::vector<panda::JointVector>& goals,
                                             double opening, const ObjectHandle& held,
                                             const Pose& X_HO) {
  if (goals.empty()) return absl::InvalidArgumentError("MppiPlanner::Plan: no goal configuration");
  if (!Finite(q0) || !std::isfinite(opening)) {
    return absl::InvalidArgumentError("MppiPlanner::Plan: q0 and opening must be finite");
  }
  for (size_t g = 0; g < goals.size(); ++g) {
    if (!panda::WithinLimits(goals[g], 1e-9)) {
      return absl::InvalidArgumentError("MppiPlanner::Plan: goal " + std::to_string(g) +
                                        " is outside the joint limits (or not finite)");
    }
  }
  MppiResult result;
  result.start_cost = GoalDistance(q0.data(), goals, &result.goal_index);
  absl::Status st = options_.method == MppiMethod::kBestOfN
                        ? PlanBestOfN(scorer, q0, goals, opening, held, X_HO, &result)
                        : PlanWeighted(scorer, q0, goals, opening, held, X_HO, &result);
  if (!st.ok()) return st;
  return result;
}

absl::Status MppiPlanner::PlanBestOfN(const ConfigurationScorer& scorer,
                                      const panda::JointVector& q0,
                                      const std::vector<panda::JointVector>& goals, double opening,
                                      const ObjectHandle& held, const Pose& X_HO,
                                      MppiResult* result) {
  const int T = options_.rollouts, H = options_.horizon;
  panda::JointVector d = goals[result->goal_index] - q0;
  const double norm = d.norm();
  if (norm < 1e-12) {  // already at the goal: nothing to plan
    result->cost = 0;
    return absl::OkStatus();
  }
  d /= norm;
  for (int i = 0; i < T; ++i) {
    panda::JointVector di = d;
    if (i > 0) {
      for (int j = 0; j < kJ; ++j) di[j] += rng_.Normal(0.0, options_.noise);
      const double n = di.norm();
      di = n > 1e-12 ? panda::JointVector(di / n) : d;
    }
    double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
    for (int j = 0; j < kJ; ++j) w[j] = q0[j];
    for (int k = 1; k <= H; ++k) {
      for (int j = 0; j < kJ; ++j)
        w[k * kJ + j] = Clip(w[(k - 1) * kJ + j] + options_.step * di[j], j);
    }
    check_steps_[i] = H;
    if (options_.skip_beyond_best) {  // the unconstrained lowest-cost waypoint
      double best = GoalDistance(w, goals, nullptr);
      int best_k = 0;
      for (int k = 1; k <= H; ++k) {
        const double c = GoalDistance(w + k * kJ, goals, nullptr);
        if (c < best) {
          best = c;
          best_k = k;
        }
      }
      check_steps_[i] = best_k;
    }
  }
  SCN_RETURN_IF_ERROR(CheckRollouts(scorer, 0, T, opening, held, X_HO, result));
  int best_i = 0, best_k = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int i = 0; i < T; ++i) {
    double c;
    const int k = BestWaypoint(i, goals, &c);
    if (c < best_cost) {
      best_cost = c;
      best_i = i;
      best_k = k;
    }
  }
  result->best_rollout = best_i;
  Emit(best_i, best_k, goals, result);
  return absl::OkStatus();
}

absl::Status MppiPlanner::PlanWeighted(const ConfigurationScorer& scorer,
                                       const panda::JointVector& q0,
                                       const std::vector<panda::JointVector>& goals, double opening,
                                       const ObjectHandle& held, const Pose& X_HO,
                                       MppiResult* result) {
  const int T = options_.rollouts, H = options_.horizon;
  if (!mean_valid_) {  // start from the straight line to the nearest goal
    panda::JointVector d = goals[result->goal_index] - q0;
    const double norm = d.norm();
    if (norm > 1e-12) d *= options_.step / norm;
    for (int k = 0; k < H; ++k)
      for (int j = 0; j < kJ; ++j) mean_[k * kJ + j] = d[j];
    mean_valid_ = true;
  }
  // Rollout i: controls mean + eps_i (rollout 0 the mean itself).
  auto roll = [&](int i, const double* eps) {
    double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
    for (int j = 0; j < kJ; ++j) w[j] = q0[j];
    for (int k = 1; k <= H; ++k) {
      for (int j = 0; j < kJ; ++j) {
        const double u = mean_[(k - 1) * kJ + j] + (eps ? eps[(k - 1) * kJ + j] : 0.0);
        w[k * kJ + j] = Clip(w[(k - 1) * kJ + j] + u, j);
      }
    }
  };
  for (int i = 0; i < T; ++i) {
    double* e = &eps_[static_cast<size_t>(i) * H * kJ];
    for (int m = 0; m < H * kJ; ++m) e[m] = i == 0 ? 0.0 : rng_.Normal(0.0, options_.control_noise);
    roll(i, e);
  }
  SCN_RETURN_IF_ERROR(CheckRollouts(scorer, 0, T, opening, held, X_HO, result));
  double min_cost = std::numeric_limits<double>::infinity();
  int best_i = 0, best_k = 0;
  double best_cut = std::numeric_limits<double>::infinity();
  for (int i = 0; i < T; ++i) {
    const double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
    const double* e = &eps_[static_cast<size_t>(i) * H * kJ];
    double s = options_.collision_cost * (H - free_steps_[i]);
    for (int k = 1; k <= H; ++k) s += GoalDistance(w + k * kJ, goals, nullptr);
    for (int k = 1; k < H; ++k) {
      for (int j = 0; j < kJ; ++j) {
        const double du =
            (mean_[k * kJ + j] + e[k * kJ + j]) - (mean_[(k - 1) * kJ + j] + e[(k - 1) * kJ + j]);
        s += options_.smoothness * du * du;
      }
    }
    costs_[i] = s;
    min_cost = std::min(min_cost, s);
    double cut;
    const int k = BestWaypoint(i, goals, &cut);
    if (cut < best_cut) {
      best_cut = cut;
      best_i = i;
      best_k = k;
    }
  }
  double total = 0;
  for (int i = 0; i < T; ++i) {
    costs_[i] = std::exp(-(costs_[i] - min_cost) / options_.lambda);  // now the weight
    total += costs_[i];
  }
  for (int i = 0; i < T; ++i) {
    const double w = costs_[i] / total;
    const double* e = &eps_[static_cast<size_t>(i) * H * kJ];
    for (int m = 0; m < H * kJ; ++m) mean_[m] += w * e[m];
  }
  // The updated mean in slot T, checked on its own.
  roll(T, nullptr);
  SCN_RETURN_IF_ERROR(CheckRollouts(scorer, T, 1, opening, held, X_HO, result));
  double mean_cut;
  const int mean_k = BestWaypoint(T, goals, &mean_cut);
  if (mean_cut <= best_cut) {
    result->best_rollout = -1;
    Emit(T, mean_k, goals, result);
  } else {
    result->best_rollout = best_i;
    Emit(best_i, best_k, goals, result);
  }
  // Shift the mean by one step for the next call (the last step repeated).
  std::copy(mean_.begin() + kJ, mean_.end(), mean_.begin());
  return absl::OkStatus();
}

}  // namespace scn::planning
