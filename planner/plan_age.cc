#include "planner/plan_age.h"

#include "absl/strings/str_format.h"

namespace scn::planner {

absl::StatusOr<bool> PlanAgeGuard::Admit(Clock::time_point observed, bool discrete, double* age_s,
                                         Clock::time_point now) {
  const double age = std::chrono::duration<double>(now - observed).count();
  *age_s = age;
  if (max_age_.count() <= 0 || now - observed <= max_age_) {
    late_in_a_row_ = 0;
    return true;
  }
  ++late_plans_;
  const double limit_ms = static_cast<double>(max_age_.count());
  if (discrete) {
    return absl::DeadlineExceededError(absl::StrFormat(
        "a discrete motion planned %.0f ms ago, over --max-plan-age-ms %.0f: not executed (the "
        "policy cannot plan it again)",
        1000 * age, limit_ms));
  }
  if (++late_in_a_row_ >= max_late_in_a_row_) {
    return absl::DeadlineExceededError(absl::StrFormat(
        "%d plans in a row older than --max-plan-age-ms %.0f (the last %.0f ms): none executed",
        late_in_a_row_, limit_ms, 1000 * age));
  }
  return false;
}

}  // namespace scn::planner
