#include "core/planning/thresholds.h"

#include <gtest/gtest.h>

#include "core/planning/rearrangement_policy.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

TEST(ThresholdsTest, NoOverridesGiveTheScorersEverywhere) {
  auto t = ResolveThresholds({}, 0.4, "planner_threshold");
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->object_pose, 0.4);
  EXPECT_EQ(t->gripper_pose, 0.4);
  EXPECT_EQ(t->configuration, 0.4);
  EXPECT_EQ(t->mppi, 0.4);
  EXPECT_EQ(t->source, "planner_threshold");
}

// The planner's rules: --threshold for every check, --robot-threshold for
// the arm checks (MPPI's too), --grasp-gripper-threshold and
// --mppi-threshold for theirs alone.
TEST(ThresholdsTest, OverridesInheritInOrder) {
  ThresholdOverrides o;
  o.all = 0.3;
  auto all = ResolveThresholds(o, 0.5, "default_threshold");
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->object_pose, 0.3);
  EXPECT_EQ(all->gripper_pose, 0.3);
  EXPECT_EQ(all->mppi, 0.3);
  EXPECT_EQ(all->source, "options");
  o.configuration = 0.2;
  auto arm = ResolveThresholds(o, 0.5, "default_threshold");
  ASSERT_TRUE(arm.ok());
  EXPECT_EQ(arm->object_pose, 0.3);
  EXPECT_EQ(arm->gripper_pose, 0.3);
  EXPECT_EQ(arm->configuration, 0.2);
  EXPECT_EQ(arm->mppi, 0.2);
  o.gripper_pose = 0.6;
  o.mppi = 0.7;
  auto each = ResolveThresholds(o, 0.5, "default_threshold");
  ASSERT_TRUE(each.ok());
  EXPECT_EQ(each->gripper_pose, 0.6);
  EXPECT_EQ(each->configuration, 0.2);
  EXPECT_EQ(each->mppi, 0.7);
}

// The model's per-question points stand in for inheriting: under the
// user's flag for that question, and not at all under a flag for every check.
TEST(ThresholdsTest, TheModelsPerQuestionPointsComeBetweenTheUserAndTheOneThreshold) {
  ThresholdOverrides model;
  model.gripper_pose = 0.6;
  model.mppi = 0.35;
  auto t = ResolveThresholds({}, 0.4, "planner_threshold", model);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->object_pose, 0.4);
  EXPECT_EQ(t->gripper_pose, 0.6);
  EXPECT_EQ(t->configuration, 0.4);
  EXPECT_EQ(t->mppi, 0.35);
  ThresholdOverrides user;
  user.gripper_pose = 0.5;
  t = ResolveThresholds(user, 0.4, "planner_threshold", model);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->gripper_pose, 0.5);
  EXPECT_EQ(t->mppi, 0.35);
  // A user's arm threshold is MPPI's too (the flag's rule), over the model's.
  user.configuration = 0.3;
  t = ResolveThresholds(user, 0.4, "planner_threshold", model);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->configuration, 0.3);
  EXPECT_EQ(t->mppi, 0.3);
  ThresholdOverrides every;
  every.all = 0.45;
  t = ResolveThresholds(every, 0.4, "planner_threshold", model);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->gripper_pose, 0.45);
  EXPECT_EQ(t->mppi, 0.45);
  model.configuration = 1.0;
  EXPECT_EQ(ResolveThresholds({}, 0.4, "x", model).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ThresholdsTest, RefusesOutOfRange) {
  ThresholdOverrides o;
  o.mppi = 1.0;
  EXPECT_EQ(ResolveThresholds(o, 0.5, "x").status().code(), absl::StatusCode::kInvalidArgument);
  o.mppi = -0.1;
  EXPECT_EQ(ResolveThresholds(o, 0.5, "x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ResolveThresholds({}, 0.0, "x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ResolveThresholds({}, 1.0, "x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(ValidateThreshold(kUnsetThreshold, "T", "t").ok());
  EXPECT_TRUE(ValidateThreshold(0.5, "T", "t").ok());
}

// The policy resolves once against its scorer and hands the results down:
// whatever the module options held is replaced.
TEST(ThresholdsTest, PolicyPassesResolvedThresholdsDown) {
  testing::FakeScorer scorer;  // threshold 0.5
  PolicyOptions o;
  o.thresholds.configuration = 0.35;
  o.mppi.collision_threshold = 0.9;  // replaced
  auto policy = RearrangementPolicy::Create(&scorer, o);
  ASSERT_TRUE(policy.ok()) << policy.status();
  EXPECT_EQ(policy->thresholds().object_pose, 0.5);
  EXPECT_EQ(policy->thresholds().configuration, 0.35);
  EXPECT_EQ(policy->thresholds().mppi, 0.35);
  EXPECT_EQ(policy->thresholds().source, "default_threshold");
  o.thresholds.all = 1.5;
  EXPECT_EQ(RearrangementPolicy::Create(&scorer, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::planning
