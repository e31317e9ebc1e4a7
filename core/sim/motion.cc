// Kinematic execution: the arm moves one control tick at a time toward the
// current waypoint on a straight joint-space line, as fast as the slowest
// joint allows within its velocity limit (scaled). The executed path is
// checked densely: a check whenever the motion since the last check could
// have moved some robot point by check_step_m or a joint by check_step_rad.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/sim/internal/motion_state.h"
#include "core/sim/workcell.h"

namespace scn::sim {

absl::Status Workcell::StartTrajectory(const std::vector<Waypoint>& waypoints,
                                       double velocity_scale) {
  if (motion_) return absl::FailedPreconditionError("ExecuteTrajectory: a motion is running");
  if (waypoints.empty() || waypoints.size() > 100000) {
    return absl::InvalidArgumentError("ExecuteTrajectory: need 1 to 100000 waypoints");
  }
  if (!(velocity_scale > 0 && velocity_scale <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ExecuteTrajectory: velocity_scale must be in (0, 1], got ", velocity_scale));
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (!w.q.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("ExecuteTrajectory: waypoint ", i, " is not finite"));
    }
    for (int j = 0; j < panda::kNumJoints; ++j) {
      if (w.q[j] < panda::kLowerLimits[j] || w.q[j] > panda::kUpperLimits[j]) {
        return absl::InvalidArgumentError(absl::StrCat(
            "ExecuteTrajectory: waypoint ", i, " joint ", j + 1, " = ", w.q[j], " rad is outside [",
            panda::kLowerLimits[j], ", ", panda::kUpperLimits[j], "]"));
      }
    }
    if (!(w.tolerance_rad >= 0) || !std::isfinite(w.tolerance_rad)) {
      return absl::InvalidArgumentError(
          absl::StrCat("ExecuteTrajectory: waypoint ", i, " has a bad tolerance"));
    }
  }
  motion_ = std::make_unique<Motion>();
  motion_->waypoints = waypoints;
  motion_->waypoints.back().precise = true;
  motion_->velocity_scale = velocity_scale;
  last_status_ = MotionStatus::kMoving;
  return absl::OkStatus();
}

MotionProgress Workcell::Advance(double duration_s) {
  const auto t0 = std::chrono::steady_clock::now();
  MotionProgress progress;
  if (!motion_) {
    progress.status = last_status_;
    return progress;
  }
  Motion& m = *motion_;
  progress.num_waypoints = static_cast<int>(m.waypoints.size());
  const double dt = 1.0 / options_.control_rate_hz;
  m.carry_s += std::max(0.0, duration_s);
  int ticks = static_cast<int>(std::floor(m.carry_s / dt + 1e-9));
  m.carry_s = std::max(0.0, m.carry_s - ticks * dt);

  bool stop = false;
  auto check = [&](const panda::JointVector& q) {
    ++progress.checks;
    ++metrics_.checks;
    m.unchecked.setZero();
    if (RecordContacts(Check(q, finger_left_, finger_right_), &progress.new_contacts)) stop = true;
  };
  auto fits = [&](const panda::JointVector& dq_abs) {
    return DisplacementBound(dq_abs) <= options_.check_step_m &&
           dq_abs.maxCoeff() <= options_.check_step_rad;
  };

  MotionStatus end = MotionStatus::kMoving;
  for (int t = 0; t < ticks && end == MotionStatus::kMoving; ++t) {
    const Waypoint& wp = m.waypoints[m.index];
    const panda::JointVector delta = wp.q - q_;
    double need_s = 0;  // time the slowest joint needs at its limit
    for (int j = 0; j < panda::kNumJoints; ++j)
      need_s =
          std::max(need_s, std::abs(delta[j]) / (panda::kVelocityLimits[j] * m.velocity_scale));
    const panda::JointVector q_next =
        need_s <= dt ? wp.q : panda::JointVector(q_ + delta * (dt / need_s));
    const panda::JointVector step_abs = (q_next - q_).cwiseAbs();

    panda::JointVector q_stop = q_next;
    if (!fits(m.unchecked + step_abs)) {
      if (m.unchecked.maxCoeff() > 0) check(q_);
      if (stop) q_stop = q_;
      // Sub-steps of this tick, each within the check step.
      const double n_bound = DisplacementBound(step_abs) / options_.check_step_m;
      const double n_rad = step_abs.maxCoeff() / options_.check_step_rad;
      const int n = std::max(1, static_cast<int>(std::ceil(std::max(n_bound, n_rad))));
      for (int s = 1; s < n && !stop; ++s) {
        const panda::JointVector q_s = q_ + (q_next - q_) * (double(s) / n);
        check(q_s);
        if (stop) q_stop = q_s;
      }
      m.unchecked = step_abs / n;
    } else {
      m.unchecked += step_abs;
    }
    dq_ = (q_stop - q_) / dt;
    q_ = q_stop;
    time_s_ += dt;
    ++sequence_;
    if (stop) {
      end = MotionStatus::kCollided;
      break;
    }
    const bool last = m.index + 1 == static_cast<int>(m.waypoints.size());
    const double error = (q_ - wp.q).cwiseAbs().maxCoeff();
    if (error == 0 || (!wp.precise && !last && error < wp.tolerance_rad)) ++m.index;
    if (m.index == static_cast<int>(m.waypoints.size())) {
      check(q_);  // the final configuration is always checked
      end = stop ? MotionStatus::kCollided : MotionStatus::kReached;
    } else if (m.unchecked.maxCoeff() > 0 && !fits(m.unchecked)) {
      check(q_);
      if (stop) end = MotionStatus::kCollided;
    }
  }
  progress.waypoint_index = std::min(m.index, progress.num_waypoints - 1);
  progress.status = end;
  if (end != MotionStatus::kMoving) {
    motion_.reset();
    dq_.setZero();
    last_status_ = end;
  }
  AddComputeTime(t0);
  return progress;
}

void Workcell::Stop() {
  if (!motion_) return;
  // Whatever moved since the last check is checked before the arm rests.
  if (motion_->unchecked.maxCoeff() > 0) {
    ++metrics_.checks;
    RecordContacts(Check(q_, finger_left_, finger_right_), nullptr);
  }
  motion_.reset();
  dq_.setZero();
  last_status_ = MotionStatus::kStopped;
}

absl::StatusOr<MotionProgress> Workcell::ExecuteTrajectory(const std::vector<Waypoint>& waypoints,
                                                           double velocity_scale) {
  if (absl::Status s = StartTrajectory(waypoints, velocity_scale); !s.ok()) return s;
  MotionProgress total;
  total.num_waypoints = static_cast<int>(waypoints.size());
  while (true) {
    MotionProgress p = Advance(0.1);
    total.checks += p.checks;
    total.new_contacts.insert(total.new_contacts.end(), p.new_contacts.begin(),
                              p.new_contacts.end());
    total.waypoint_index = p.waypoint_index;
    total.status = p.status;
    if (p.status != MotionStatus::kMoving) break;
  }
  return total;
}

}  // namespace scn::sim
