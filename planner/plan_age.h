// The planner's rule against stale plans: a trajectory is executed only if
// the observation it was planned from (the joint state read at the start of
// the policy call, and the depth frame perceived after it) is at most
// max_age old when the motion is sent. A slow link to the collision service
// or a stalled driver makes plans late; the world and the arm may have
// changed meanwhile, so a late plan is dropped and planned again from a new
// observation.
//
//   - a receding (MPPI) plan that is late is skipped; the next policy call
//     plans again from a fresh joint state. max_late_in_a_row late plans in
//     a row end the episode (DeadlineExceeded): the link cannot keep up.
//   - a discrete motion (approach, lift, retreat, place line; its command
//     has an id the policy waits on) that is late ends the episode at once
//     (DeadlineExceeded): the policy cannot plan it again.
#pragma once

#include <chrono>

#include "absl/status/statusor.h"

namespace scn::planner {

class PlanAgeGuard {
 public:
  using Clock = std::chrono::steady_clock;

  // max_age <= 0: every plan is executed (no limit).
  explicit PlanAgeGuard(std::chrono::milliseconds max_age, int max_late_in_a_row = 3)
      : max_age_(max_age), max_late_in_a_row_(max_late_in_a_row) {}

  // True: execute. False: a late receding plan, skipped. An error as above.
  // `age_s` receives the plan's age at `now` (s).
  absl::StatusOr<bool> Admit(Clock::time_point observed, bool discrete, double* age_s,
                             Clock::time_point now = Clock::now());

  int late_plans() const { return late_plans_; }

 private:
  std::chrono::milliseconds max_age_;
  int max_late_in_a_row_;
  int late_in_a_row_ = 0, late_plans_ = 0;
};

}  // namespace scn::planner
