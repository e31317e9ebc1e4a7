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
  const size_t T = o.rollouts, H = o.horizon, C = o.checks_per_segment;
  waypoints_.resize((T + 1) * (H + 1) * kJ);
  checks_.resize((T + 1) * H * C * kJ);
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
  // Rollouts' checks packed one after another: rollout i's segments
  // [0, check_steps_[i]).
  double* const c0 = &checks_[static_cast<size_t>(first) * H * C * kJ];
  double* c = c0;
  for (int i = first; i < end; ++i) {
    const double* w = &waypoints_[static_cast<size_t>(i) * (H + 1) * kJ];
    for (int k = 0; k < check_steps_[i]; ++k) {
      const double* a = w + k * kJ;
      const double* b = a + kJ;
      for (int s = 1; s <= C; ++s, c += kJ) {
        const double t = static_cast<double>(s) / C;
        for (int j = 0; j < kJ; ++j) c[j] = a[j] + t * (b[j] - a[j]);
      }
    }
  }
  ConfigurationQuery query;
  query.joints = c0;
  query.num_configs = (c - c0) / kJ;
  query.openings = &opening;
  query.num_openings = 1;
  query.held = held;
  query.X_HO = X_HO;
  query.self_collision = true;
  SCN_RETURN_IF_ERROR(scorer.ScoreConfigurations(query, &scores_));
  result->configurations_checked += query.num_configs;
  ++result->scorer_calls;
  const float thr = static_cast<float>(options_.collision_threshold);
  size_t r = 0;  // the rollout's first check in the packed results
  for (int i = first; i < end; ++i) {
    const int n = check_steps_[i];
    int free = n;
    for (int k = 0; k < n && free == n; ++k) {
      for (int s = 0; s < C; ++s) {
        const size_t row = r + static_cast<size_t>(k) * C + s;
        const bool self = !scores_.self_collision.empty() && scores_.self_collision[row] != 0;
        if (scores_.probabilities[row] > thr || self || scores_.within_limits[row] == 0) {
          free = k;
          break;
        }
      }
    }
    free_steps_[i] = free;
    r += static_cast<size_t>(n) * C;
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
