#include "core/planning/policy_transition.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace scn::planning {
namespace {

TEST(PolicyTransitionTest, EveryCauseNameParsesBackToItsCause) {
  std::set<std::string> names;
  for (size_t i = 0; i < std::size(kTransitionCauses); ++i) {
    const TransitionCause cause = kTransitionCauses[i];
    EXPECT_EQ(static_cast<size_t>(cause), i) << "kTransitionCauses in declaration order";
    const std::string name = TransitionCauseName(cause);
    EXPECT_NE(name, "?");
    EXPECT_TRUE(names.insert(name).second) << name << " names two causes";
    const absl::StatusOr<TransitionCause> parsed = ParseTransitionCause(name);
    ASSERT_TRUE(parsed.ok()) << parsed.status();
    EXPECT_EQ(*parsed, cause);
  }
}

// The names are what report.json files hold: renaming one breaks every
// reader of old reports.
TEST(PolicyTransitionTest, CauseNamesAreStable) {
  EXPECT_STREQ(TransitionCauseName(TransitionCause::kNoGraspFound), "no_grasp_found");
  EXPECT_STREQ(TransitionCauseName(TransitionCause::kGraspMissed), "grasp_missed");
  EXPECT_STREQ(TransitionCauseName(TransitionCause::kNoPlacementFound), "no_placement_found");
  EXPECT_STREQ(TransitionCauseName(TransitionCause::kNoProgress), "no_progress");
}

TEST(PolicyTransitionTest, EveryStateNameParsesBackToItsState) {
  for (PolicyState state : kPolicyStates) {
    const absl::StatusOr<PolicyState> parsed = ParsePolicyState(PolicyStateName(state));
    ASSERT_TRUE(parsed.ok()) << parsed.status();
    EXPECT_EQ(*parsed, state);
  }
}

TEST(PolicyTransitionTest, UnknownNamesAreInvalidArguments) {
  for (const std::string name : {"", "no grasp found", "No_Grasp_Found", "?"}) {
    const absl::StatusOr<TransitionCause> cause = ParseTransitionCause(name);
    EXPECT_EQ(cause.status().code(), absl::StatusCode::kInvalidArgument) << name;
  }
  EXPECT_EQ(ParsePolicyState("Reach").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(ParseTransitionCause("reason").status().message().find("'reason'"), std::string::npos);
}

}  // namespace
}  // namespace scn::planning
