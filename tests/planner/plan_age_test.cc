// planner/plan_age.h: a young plan runs; a late receding plan is skipped
// and three in a row end the episode; a late discrete motion ends it at
// once; no limit admits everything.
#include "planner/plan_age.h"

#include <gtest/gtest.h>

namespace scn::planner {
namespace {

using namespace std::chrono_literals;
using Clock = PlanAgeGuard::Clock;

TEST(PlanAgeGuard, AdmitsAYoungPlanAndSkipsALateOne) {
  PlanAgeGuard guard(100ms);
  const Clock::time_point t = Clock::now();
  double age = 0;
  EXPECT_EQ(guard.Admit(t, false, &age, t + 99ms).value(), true);
  EXPECT_NEAR(age, 0.099, 1e-9);
  EXPECT_EQ(guard.Admit(t, false, &age, t + 101ms).value(), false);
  EXPECT_NEAR(age, 0.101, 1e-9);
  EXPECT_EQ(guard.late_plans(), 1);
}

TEST(PlanAgeGuard, ThreeLatePlansInARowEndTheEpisode) {
  PlanAgeGuard guard(100ms, 3);
  const Clock::time_point t = Clock::now();
  double age = 0;
  EXPECT_FALSE(guard.Admit(t, false, &age, t + 200ms).value());
  EXPECT_TRUE(guard.Admit(t, false, &age, t + 10ms).value());  // the run starts again
  EXPECT_FALSE(guard.Admit(t, false, &age, t + 200ms).value());
  EXPECT_FALSE(guard.Admit(t, false, &age, t + 200ms).value());
  const absl::StatusOr<bool> third = guard.Admit(t, false, &age, t + 200ms);
  EXPECT_EQ(third.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(third.status().message().find("3 plans in a row"), std::string::npos)
      << third.status();
}

TEST(PlanAgeGuard, ALateDiscreteMotionEndsTheEpisodeAtOnce) {
  PlanAgeGuard guard(100ms);
  const Clock::time_point t = Clock::now();
  double age = 0;
  const absl::StatusOr<bool> late = guard.Admit(t, true, &age, t + 150ms);
  EXPECT_EQ(late.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(late.status().message().find("150 ms ago"), std::string::npos) << late.status();
}

TEST(PlanAgeGuard, NoLimitAdmitsEveryPlan) {
  PlanAgeGuard guard(0ms);
  const Clock::time_point t = Clock::now();
  double age = 0;
  EXPECT_TRUE(guard.Admit(t, true, &age, t + 3600s).value());
  EXPECT_EQ(guard.late_plans(), 0);
}

}  // namespace
}  // namespace scn::planner
