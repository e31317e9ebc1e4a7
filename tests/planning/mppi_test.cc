#include "core/planning/mppi.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

using panda::JointVector;
using testing::FakeScorer;

JointVector Home() { return Eigen::Map<const JointVector>(panda::kInitialConfiguration); }

// A box in joint space around (center[0], center[1]) in joints 0 and 1 (any
// value of the other joints): a wall across the straight line along joint 0.
struct JointBox {
  double c0, c1, h0, h1;
  bool Inside(const double* q) const {
    return std::abs(q[0] - c0) < h0 && std::abs(q[1] - c1) < h1;
  }
};

// True when some point of the polyline q0 -> trajectory (100 points a
// segment) lies inside the box.
bool Crosses(const JointBox& box, const JointVector& q0, const std::vector<JointVector>& traj) {
  JointVector a = q0;
  for (const JointVector& b : traj) {
    for (int s = 0; s <= 100; ++s) {
      const JointVector q = a + (b - a) * (s / 100.0);
      if (box.Inside(q.data())) return true;
    }
    a = b;
  }
  return false;
}

TEST(MppiTest, StraightLineCollidesAndMppiGoesAround) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 1.0;
  const JointBox box{q0[0] + 0.5, q0[1], 0.1, 0.05};
  FakeScorer scorer;
  scorer.config_probability = [&](const double* q, const ConfigurationQuery&) {
    return box.Inside(q) ? 1.f : 0.f;
  };
  // The greedy line alone (no noise) stops at the wall.
  MppiOptions greedy = testing::MppiAt();
  greedy.noise = 0;
  auto straight = MppiPlanner::Create(greedy);
  ASSERT_TRUE(straight.ok());
  auto line = straight->Plan(scorer, q0, {goal}, 0.08);
  ASSERT_TRUE(line.ok()) << line.status();
  EXPECT_GT(line->cost, 0.5);
  EXPECT_FALSE(Crosses(box, q0, line->trajectory));
  EXPECT_LT(line->collision_free_steps[0], greedy.horizon);

  // The sampler finds a way past it; executing each plan fully, it reaches
  // the goal within a few calls and never enters the box.
  auto mppi = MppiPlanner::Create(testing::MppiAt());
  ASSERT_TRUE(mppi.ok());
  JointVector q = q0;
  int calls = 0;
  double cost = (goal - q).norm();
  while (cost > 0.03 && calls < 20) {
    auto plan = mppi->Plan(scorer, q, {goal}, 0.08);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_FALSE(Crosses(box, q, plan->trajectory)) << "call " << calls;
    if (!plan->trajectory.empty()) q = plan->trajectory.back();
    cost = plan->cost;
    ++calls;
  }
  EXPECT_LT(cost, 0.03) << "after " << calls << " calls";
  EXPECT_LT(calls, 10);
}

TEST(MppiTest, CutAtFirstCollidingSegment) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 1.0;
  const double wall = q0[0] + 0.23;
  FakeScorer scorer;
  scorer.config_probability = [&](const double* q, const ConfigurationQuery&) {
    return q[0] > wall ? 0.9f : 0.f;
  };
  MppiOptions o = testing::MppiAt();
  o.noise = 0;
  o.rollouts = 3;
  auto mppi = MppiPlanner::Create(o);
  ASSERT_TRUE(mppi.ok());
  auto plan = mppi->Plan(scorer, q0, {goal}, 0.08);
  ASSERT_TRUE(plan.ok());
  // Waypoints at +0.05 ... +0.20 are free; the segment to +0.25 crosses the wall.
  ASSERT_EQ(plan->trajectory.size(), 4u);
  // Waypoints are the float32 values the trajectory query checked.
  EXPECT_NEAR(plan->trajectory.back()[0], q0[0] + 0.20, 1e-6);
  EXPECT_EQ(plan->collision_free_steps[0], 4);
  EXPECT_NEAR(plan->cost, 0.8, 1e-6);
  // A threshold above the wall's probability lets it through.
  o.collision_threshold = 0.95;
  auto lenient = MppiPlanner::Create(o);
  auto through = lenient->Plan(scorer, q0, {goal}, 0.08);
  ASSERT_TRUE(through.ok());
  EXPECT_EQ(through->trajectory.size(), 20u);
}

// The planner collides at the threshold it is given (ResolveThresholds'),
// not at the scorer's: a wall of 0.47 stops it at 0.45 and not at 0.5,
// under the same scorer; an unset threshold is refused.
TEST(MppiTest, CollidesAtTheGivenThreshold) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 1.0;
  const double wall = q0[0] + 0.23;
  testing::FakeScorer scorer;  // threshold 0.5, not consulted
  scorer.config_probability = [&](const double* q, const ConfigurationQuery&) {
    return q[0] > wall ? 0.47f : 0.f;
  };
  MppiOptions o = testing::MppiAt(0.5);
  o.noise = 0;
  o.rollouts = 3;
  auto lenient = MppiPlanner::Create(o);
  o.collision_threshold = 0.45;
  auto strict = MppiPlanner::Create(o);
  ASSERT_TRUE(lenient.ok() && strict.ok());
  auto through = lenient->Plan(scorer, q0, {goal}, 0.08);
  auto stopped = strict->Plan(scorer, q0, {goal}, 0.08);
  ASSERT_TRUE(through.ok() && stopped.ok());
  EXPECT_EQ(through->trajectory.size(), 20u);
  EXPECT_EQ(stopped->trajectory.size(), 4u);
  o.collision_threshold = 1.5;
  EXPECT_EQ(MppiPlanner::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MppiPlanner::Create(MppiOptions{}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MppiTest, ClippedAtLowestCostWaypoint) {
  const JointVector q0 = Home();
  JointVector near_goal = q0, far_goal = q0;
  near_goal[0] += 0.12;
  far_goal[2] += 1.5;
  FakeScorer scorer;
  MppiOptions o = testing::MppiAt();
  o.noise = 0;
  o.rollouts = 2;
  auto mppi = MppiPlanner::Create(o);
  auto plan = mppi->Plan(scorer, q0, {far_goal, near_goal}, 0.08);
  ASSERT_TRUE(plan.ok());
  // Toward the nearest goal: +0.05, +0.10 (0.02 from it); +0.15 is farther.
  ASSERT_EQ(plan->trajectory.size(), 2u);
  EXPECT_EQ(plan->goal_index, 1);
  EXPECT_NEAR(plan->cost, 0.02, 1e-6);  // float32 waypoints
  EXPECT_NEAR(plan->start_cost, 0.12, 1e-9);
  // At the goal already: an empty plan.
  auto at = mppi->Plan(scorer, near_goal, {near_goal}, 0.08);
  ASSERT_TRUE(at.ok());
  EXPECT_TRUE(at->trajectory.empty());
}

TEST(MppiTest, OneBatchedCallWithHeldObjectAndLimits) {
  JointVector q0 = Home();
  q0[0] = panda::kUpperLimits[0] - 0.02;
  JointVector goal = q0;
  goal[0] = panda::kUpperLimits[0];
  goal[1] += 1.0;
  FakeScorer scorer;
  auto held = scorer.AddObject(nullptr, 10);
  ASSERT_TRUE(held.ok());
  MppiOptions o = testing::MppiAt();
  o.noise = 0.3;
  o.skip_beyond_best = false;  // every segment of every rollout
  auto mppi = MppiPlanner::Create(o);
  auto plan = mppi->Plan(scorer, q0, {goal}, 0.03, *held, Pose::Identity());
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(scorer.config_calls, 1);
  EXPECT_EQ(scorer.configs_scored, 200 * 40 * 10);
  EXPECT_EQ(plan->configurations_checked, 200 * 40 * 10);
  EXPECT_EQ(scorer.last_held.id, held->id);
  const auto& w = mppi->rollouts();
  ASSERT_EQ(w.size(), 201u * 41 * 7);  // T samples and the weighted mean's slot
  for (size_t i = 0; i < 200u * 41 * 7; i += 7) EXPECT_TRUE(panda::WithinLimits(&w[i], 1e-12));
  // An unknown held object is the scorer's error.
  EXPECT_EQ(mppi->Plan(scorer, q0, {goal}, 0.03, ObjectHandle{"nope"}).status().code(),
            absl::StatusCode::kNotFound);
}

TEST(MppiTest, SkippingBeyondTheBestWaypointChangesNothing) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 0.9;
  goal[2] -= 0.3;
  const JointBox box{q0[0] + 0.4, q0[1], 0.1, 0.04};
  FakeScorer full_scorer, skip_scorer;
  for (FakeScorer* s : {&full_scorer, &skip_scorer}) {
    s->config_probability = [&](const double* q, const ConfigurationQuery&) {
      return box.Inside(q) ? 1.f : 0.f;
    };
  }
  MppiOptions o = testing::MppiAt();
  o.seed = 4;
  o.skip_beyond_best = false;
  auto full = MppiPlanner::Create(o);
  o.skip_beyond_best = true;
  auto skip = MppiPlanner::Create(o);
  JointVector q = q0;
  for (int call = 0; call < 5; ++call) {
    auto a = full->Plan(full_scorer, q, {goal}, 0.08);
    auto b = skip->Plan(skip_scorer, q, {goal}, 0.08);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a->trajectory.size(), b->trajectory.size()) << "call " << call;
    for (size_t k = 0; k < a->trajectory.size(); ++k) EXPECT_EQ(a->trajectory[k], b->trajectory[k]);
    EXPECT_EQ(a->best_rollout, b->best_rollout);
    EXPECT_EQ(a->cost, b->cost);
    EXPECT_LT(b->configurations_checked, a->configurations_checked);
    EXPECT_EQ(b->scorer_calls, 1);
    if (!a->trajectory.empty()) q = a->trajectory.back();
  }
  // The goal about 1 rad away, 2 rad of horizon: about half the checks.
  EXPECT_LT(skip_scorer.configs_scored, 0.7 * full_scorer.configs_scored);
}

TEST(MppiTest, DeterministicBySeed) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 1.0;
  const JointBox box{q0[0] + 0.5, q0[1], 0.1, 0.05};
  FakeScorer scorer;
  scorer.config_probability = [&](const double* q, const ConfigurationQuery&) {
    return box.Inside(q) ? 1.f : 0.f;
  };
  auto run = [&](uint64_t seed) {
    MppiOptions o = testing::MppiAt();
    o.seed = seed;
    auto mppi = MppiPlanner::Create(o);
    return mppi->Plan(scorer, q0, {goal}, 0.08)->trajectory;
  };
  const auto a = run(7), b = run(7), c = run(8);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
  bool differs = a.size() != c.size();
  for (size_t i = 0; !differs && i < a.size(); ++i) differs = a[i] != c[i];
  EXPECT_TRUE(differs);
}

TEST(MppiTest, WeightedReachesGoalAndAvoidsCollisions) {
  const JointVector q0 = Home();
  JointVector goal = q0;
  goal[0] += 0.6;
  goal[3] += 0.3;
  const JointBox box{q0[0] + 0.3, q0[1], 0.05, 0.03};
  FakeScorer scorer;
  scorer.config_probability = [&](const double* q, const ConfigurationQuery&) {
    return box.Inside(q) ? 1.f : 0.f;
  };
  MppiOptions o = testing::MppiAt();
  o.method = MppiMethod::kWeighted;
  o.rollouts = 100;
  o.horizon = 20;
  auto mppi = MppiPlanner::Create(o);
  ASSERT_TRUE(mppi.ok());
  JointVector q = q0;
  double cost = (goal - q).norm();
  for (int call = 0; call < 40 && cost > 0.03; ++call) {
    auto plan = mppi->Plan(scorer, q, {goal}, 0.08);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_EQ(plan->scorer_calls, 2);  // the samples, then the updated mean
    EXPECT_FALSE(Crosses(box, q, plan->trajectory));
    // Execute a few waypoints, as a 20 Hz loop would between calls.
    if (!plan->trajectory.empty())
      q = plan->trajectory[std::min<size_t>(4, plan->trajectory.size() - 1)];
    cost = (goal - q).norm();
  }
  EXPECT_LT(cost, 0.03);
}

TEST(MppiTest, RejectsBadInput) {
  MppiOptions o = testing::MppiAt();
  o.rollouts = 0;
  EXPECT_EQ(MppiPlanner::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = testing::MppiAt();
  o.step = 0;
  EXPECT_FALSE(MppiPlanner::Create(o).ok());
  auto mppi = MppiPlanner::Create(testing::MppiAt());
  FakeScorer scorer;
  EXPECT_EQ(mppi->Plan(scorer, Home(), {}, 0.08).status().code(),
            absl::StatusCode::kInvalidArgument);
  JointVector bad = Home();
  bad[3] = 1.0;  // joint 4 must be negative
  EXPECT_EQ(mppi->Plan(scorer, Home(), {bad}, 0.08).status().code(),
            absl::StatusCode::kInvalidArgument);
  JointVector nan = Home();
  nan[0] = std::nan("");
  EXPECT_FALSE(mppi->Plan(scorer, nan, {Home()}, 0.08).ok());
  EXPECT_EQ(scorer.config_calls, 0);
}

}  // namespace
}  // namespace scn::planning
