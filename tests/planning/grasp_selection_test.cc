#include "core/planning/grasp_selection.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/planning/gripper.h"
#include "core/robot/kinematics.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

TargetSurface Surface(const std::vector<float>& pts, const std::vector<float>& nrm) {
  TargetSurface t;
  t.points_B = pts.data();
  t.normals_B = nrm.data();
  t.n = t.n_measured = static_cast<int64_t>(pts.size() / 3);
  return t;
}

// The 10 x 10 x 8 cm box at (0.5, 0, 0) that most tests grasp.
struct BoxTarget {
  std::vector<float> pts, nrm;
  BoxTarget() { testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm); }
  TargetSurface surface() const { return Surface(pts, nrm); }
};

using panda::JointVector;

JointVector Home() { return Eigen::Map<const JointVector>(panda::kInitialConfiguration); }

TEST(GraspSelectionTest, RankedReachablePairsInTwoBatches) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm);
  testing::FakeScorer scorer;
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 60;
  auto selector = GraspSelector::Create(scorer, o);
  ASSERT_TRUE(selector.ok()) << selector.status();
  EXPECT_EQ(scorer.objects.at(selector->gripper().id), 1024);
  GraspSelectionStats stats;
  auto plans = selector->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(plans.ok()) << plans.status();
  ASSERT_FALSE(plans->empty());
  EXPECT_EQ(scorer.pose_calls, 1);
  EXPECT_EQ(scorer.config_calls, 1);
  EXPECT_EQ(stats.poses_scored, (2 + o.approach_checks) * stats.candidates);
  EXPECT_EQ(stats.configurations_scored, 2 * stats.ik_pairs);
  EXPECT_LE(static_cast<int>(plans->size()), o.max_results);
  for (size_t i = 0; i < plans->size(); ++i) {
    const GraspPlan& p = (*plans)[i];
    if (i > 0) {
      EXPECT_GE(p.score, (*plans)[i - 1].score);
    }
    EXPECT_LT((p.q_grasp - p.q_pregrasp).cwiseAbs().maxCoeff(), 0.25);
    const Pose X_BT = panda::TcpPose(p.q_grasp);
    EXPECT_LT((X_BT.translation() - (p.grasp.X_BH * Gripper::X_HT()).translation()).norm(), 1e-4);
    EXPECT_LT((panda::TcpPose(p.q_pregrasp).translation() -
               (p.grasp.X_BH_pregrasp * Gripper::X_HT()).translation())
                  .norm(),
              1e-4);
  }
  // With the arm free everywhere, the best grasps come from above.
  EXPECT_LT(plans->front().grasp.X_BH.linear()(2, 2), -0.5);
}

TEST(GraspSelectionTest, CollidingGripperPosesAndArmsAreDropped) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm);
  testing::FakeScorer scorer;
  // Something tall stands on the -y side: gripper poses whose hand origin is
  // there collide; the arm collides whenever joint 1 is above -1.
  scorer.pose_probability = [](const Pose& X, const ObjectHandle&) {
    return X.translation().y() < -0.03 ? 0.9f : 0.1f;
  };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 60;
  auto selector = GraspSelector::Create(scorer, o);
  auto all = selector->Select(scorer, Home(), Surface(pts, nrm), 3);
  ASSERT_TRUE(all.ok());
  ASSERT_FALSE(all->empty());
  for (const GraspPlan& p : *all) {
    EXPECT_GE(p.grasp.X_BH.translation().y(), -0.03);
    EXPECT_GE(p.grasp.X_BH_pregrasp.translation().y(), -0.03);
    EXPECT_NEAR(p.max_probability, 0.1, 1e-6);
    EXPECT_NEAR(p.gripper_probability, 0.1, 1e-6);
    EXPECT_NEAR(p.arm_probability, 0.0, 1e-6);
  }
  // The arm's probability comes with the link that gave it.
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.3f; };
  auto linked = selector->Select(scorer, Home(), Surface(pts, nrm), 3);
  ASSERT_TRUE(linked.ok());
  ASSERT_FALSE(linked->empty());
  for (const GraspPlan& p : *linked) {
    EXPECT_NEAR(p.arm_probability, 0.3, 1e-6);
    EXPECT_EQ(p.arm_link, 8);
  }
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.8f; };
  GraspSelectionStats stats;
  auto blocked = selector->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(blocked.ok());
  EXPECT_TRUE(blocked->empty());
  // Every pair refused, each by the link that decided (the fake's left
  // finger).
  ASSERT_GT(stats.ik_pairs, 0);
  ASSERT_EQ(stats.arm_refused_by.size(), 1u);
  EXPECT_EQ(stats.arm_refused_by.at("leftfinger"), stats.ik_pairs);
  // The plans another way of judging the hand and fingers gives.
  auto plans_with = [&](GripperLinksInArmCheck mode, double gripper_threshold) {
    GraspSelectionOptions with = o;
    with.gripper_links = mode;
    with.gripper_threshold = gripper_threshold;
    auto s = GraspSelector::Create(scorer, with);
    EXPECT_TRUE(s.ok());
    auto plans = s->Select(scorer, Home(), Surface(pts, nrm), 3);
    EXPECT_TRUE(plans.ok());
    return plans.ok() ? *plans : std::vector<GraspPlan>{};
  };
  // Judging link1..link7 only, the finger's answer (the gripper's, checked
  // in step 1) no longer refuses them.
  const std::vector<GraspPlan> passed = plans_with(GripperLinksInArmCheck::kIgnored, 0.5);
  ASSERT_FALSE(passed.empty());
  for (const GraspPlan& p : passed) EXPECT_NEAR(p.arm_probability, 0.0, 1e-6);
  // Judged at the gripper-pose threshold (0.9 here), the finger's 0.8
  // passes; with the arm at 0.5 it is refused.
  const std::vector<GraspPlan> judged = plans_with(GripperLinksInArmCheck::kGripperThreshold, 0.9);
  ASSERT_FALSE(judged.empty());
  for (const GraspPlan& p : judged) EXPECT_NEAR(p.arm_probability, 0.8, 1e-6);
  EXPECT_TRUE(plans_with(GripperLinksInArmCheck::kArmThreshold, 0.9).empty());
}

// A bar the approach line crosses but neither end touches: hand origins
// between 0.19 and 0.23 m high collide. Top-down grasps of the 8 cm box put
// the hand below the bar at the grasp and above it at the pre-grasp (the
// checks along the line are at most a third of 0.1 m apart, less than the
// bar's 4 cm).
TEST(GraspSelectionTest, TheApproachBetweenPreGraspAndGraspIsChecked) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm);
  testing::FakeScorer scorer;
  auto in_bar = [](double z) { return z > 0.19 && z < 0.23; };
  scorer.pose_probability = [&](const Pose& X, const ObjectHandle&) {
    return in_bar(X.translation().z()) ? 0.9f : 0.1f;
  };
  auto crosses = [&](const GraspPlan& p) {
    const double a = p.grasp.X_BH.translation().z(), b = p.grasp.X_BH_pregrasp.translation().z();
    return std::min(a, b) < 0.23 && std::max(a, b) > 0.19;
  };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 80;
  o.max_results = 50;
  o.approach_checks = 0;
  auto ends_only = GraspSelector::Create(scorer, o);
  auto unchecked = ends_only->Select(scorer, Home(), Surface(pts, nrm), 3);
  ASSERT_TRUE(unchecked.ok()) << unchecked.status();
  int crossing = 0;
  for (const GraspPlan& p : *unchecked) crossing += crosses(p);
  EXPECT_GT(crossing, 0);
  o.approach_checks = 2;
  auto along = GraspSelector::Create(scorer, o);
  GraspSelectionStats stats;
  auto checked = along->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(checked.ok()) << checked.status();
  EXPECT_EQ(stats.poses_scored, 4 * stats.candidates);
  for (const GraspPlan& p : *checked) EXPECT_FALSE(crosses(p));
  o.approach_checks = -1;
  EXPECT_FALSE(GraspSelector::Create(scorer, o).ok());
}

TEST(GraspSelectionTest, GripperThresholdAppliesToTheGripperCheckOnly) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm);
  testing::FakeScorer scorer;  // threshold 0.5
  scorer.pose_probability = [](const Pose&, const ObjectHandle&) { return 0.6f; };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 40;
  GraspSelectionStats stats;
  auto strict = GraspSelector::Create(scorer, o);
  auto none = strict->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_EQ(stats.gripper_free, 0);  // 0.6 > 0.5
  o.gripper_threshold = 0.65;
  auto lenient = GraspSelector::Create(scorer, o);
  auto some = lenient->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(some.ok());
  EXPECT_GT(stats.gripper_free, 0);
  EXPECT_FALSE(some->empty());
  // The arm check keeps its own threshold (0.5).
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.6f; };
  auto blocked = lenient->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
  ASSERT_TRUE(blocked.ok());
  EXPECT_TRUE(blocked->empty());
  EXPECT_GT(stats.ik_pairs, 0);
}

// approach_threshold judges the pre-grasp and the approach's poses; the
// grasp pose keeps gripper_threshold.
TEST(GraspSelectionTest, TheApproachThresholdJudgesTheApproachOnly) {
  BoxTarget box;
  testing::FakeScorer scorer;
  scorer.pose_probability = [](const Pose&, const ObjectHandle&) { return 0.5f; };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 40;
  o.gripper_threshold = 0.6;
  GraspSelectionStats stats;
  auto same = GraspSelector::Create(scorer, o);
  auto all = same->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(all.ok());
  EXPECT_GT(stats.gripper_free, 0);  // 0.5 <= 0.6 everywhere
  o.approach_threshold = 0.4;
  auto strict = GraspSelector::Create(scorer, o);
  auto none = strict->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(stats.gripper_free, 0);  // every approach pose at 0.5 > 0.4
  // 0.5 low, at the grasps, and free higher up, where the pre-grasps and
  // the approach of grasps from above lie: those pass on the grasp's 0.6.
  scorer.pose_probability = [](const Pose& X, const ObjectHandle&) {
    return X.translation().z() < 0.2 ? 0.5f : 0.0f;
  };
  auto grasp_only = strict->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(grasp_only.ok());
  EXPECT_GT(stats.gripper_free, 0);
  o.approach_threshold = 1.5;
  EXPECT_FALSE(GraspSelector::Create(scorer, o).ok());
}

// probability_weight 0 ranks by the grasp's shape and reach alone: a
// checker that calls the grasps from above likelier (yet free) no longer
// puts the side grasps first.
TEST(GraspSelectionTest, TheProbabilityWeightSetsWhatTheRankingTakesFromTheChecks) {
  BoxTarget box;
  testing::FakeScorer scorer;
  scorer.pose_probability = [](const Pose& X, const ObjectHandle&) {
    return X.linear()(2, 2) < -0.7 ? 0.45f : 0.0f;  // the hand's approach axis pointing down
  };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 80;
  o.max_results = 50;
  auto first_approach_z = [&](double weight) {
    o.probability_weight = weight;
    auto selector = GraspSelector::Create(scorer, o);
    EXPECT_TRUE(selector.ok());
    auto plans = selector->Select(scorer, Home(), box.surface(), 3);
    EXPECT_TRUE(plans.ok());
    EXPECT_FALSE(plans->empty());
    return plans->empty() ? 0.0 : plans->front().grasp.X_BH.linear()(2, 2);
  };
  EXPECT_GT(first_approach_z(1.0), -0.7);  // the probability outweighs the approach term
  EXPECT_LT(first_approach_z(0.0), -0.7);  // from above, as the shape score prefers
  o.probability_weight = -1;
  EXPECT_FALSE(GraspSelector::Create(scorer, o).ok());
}

// Where the best-ranked candidates are out of reach, IK down the ranking
// (ik_until_pairs) finds pairs on the next ones; the best max_ik alone
// find none.
// Two boxes in one target, one in reach and one 1.5 m out, beyond the arm,
// whose grasps score lowest so that they rank first.
struct FarBoxRanksFirst {
  std::vector<float> pts, nrm;
  testing::FakeScorer scorer;
  FarBoxRanksFirst() {
    std::vector<float> far_pts, far_nrm;
    testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &pts, &nrm);
    testing::BoxCloud(1.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.08), 200, 5, &far_pts, &far_nrm);
    pts.insert(pts.end(), far_pts.begin(), far_pts.end());
    nrm.insert(nrm.end(), far_nrm.begin(), far_nrm.end());
    scorer.pose_probability = [](const Pose& X, const ObjectHandle&) {
      return X.translation().x() > 1.0 ? 0.0f : 0.3f;
    };
  }
};

TEST(GraspSelectionTest, IkGoesDownTheRankingUntilItFindsPairs) {
  FarBoxRanksFirst target;
  auto& pts = target.pts;
  auto& nrm = target.nrm;
  auto& scorer = target.scorer;
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 80;
  o.max_ik = 4;
  o.ik_batches = 1;  // the best max_ik alone
  o.probability_weight = 10;
  for (const bool until_pairs : {false, true}) {
    SCOPED_TRACE(until_pairs ? "IK until pairs" : "the best max_ik only");
    o.ik_until_pairs = until_pairs;
    auto selector = GraspSelector::Create(scorer, o);
    ASSERT_TRUE(selector.ok()) << selector.status();
    GraspSelectionStats stats;
    auto plans = selector->Select(scorer, Home(), Surface(pts, nrm), 3, &stats);
    ASSERT_TRUE(plans.ok()) << plans.status();
    ASSERT_GT(stats.gripper_free, 2 * o.max_ik);
    if (!until_pairs) {
      EXPECT_EQ(stats.ik_pairs, 0);
      EXPECT_TRUE(plans->empty());
    } else {
      EXPECT_EQ(stats.ik_pairs, o.max_ik);
      ASSERT_FALSE(plans->empty());
      for (const GraspPlan& p : *plans) EXPECT_LT(p.grasp.X_BH.translation().x(), 1.0);
    }
  }
  o.ik_until_pairs = true;
  o.max_ik_tries = -1;
  EXPECT_FALSE(GraspSelector::Create(scorer, o).ok());
}

// Further IK batches go down the ranking only when the ones before left no
// plan: out of reach first, they find the box in reach; where the first
// batch has a plan they change nothing.
TEST(GraspSelectionTest, NextIkBatchOnlyWhenTheOnesBeforeLeftNoPlan) {
  FarBoxRanksFirst target;
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 80;
  o.max_ik = 4;
  o.probability_weight = 10;
  auto select = [&](int batches, const TargetSurface& surface, GraspSelectionStats* stats) {
    o.ik_batches = batches;
    auto selector = GraspSelector::Create(target.scorer, o);
    EXPECT_TRUE(selector.ok()) << selector.status();
    auto plans = selector->Select(target.scorer, Home(), surface, 3, stats);
    EXPECT_TRUE(plans.ok()) << plans.status();
    return plans.ok() ? *plans : std::vector<GraspPlan>{};
  };
  const TargetSurface two_boxes = Surface(target.pts, target.nrm);
  GraspSelectionStats one, many;
  EXPECT_TRUE(select(1, two_boxes, &one).empty());
  const std::vector<GraspPlan> found = select(40, two_boxes, &many);
  ASSERT_FALSE(found.empty());
  for (const GraspPlan& p : found) EXPECT_LT(p.grasp.X_BH.translation().x(), 1.0);
  EXPECT_EQ(one.ik_pairs, 0);
  EXPECT_GT(many.ik_pairs, 0);
  EXPECT_LE(many.ik_pairs, o.max_ik * 40);

  // The box in reach alone: the first batch has plans, so more batches
  // give the same plans from the same configurations scored.
  const BoxTarget box;
  GraspSelectionStats first, more;
  const std::vector<GraspPlan> a = select(1, box.surface(), &first);
  const std::vector<GraspPlan> b = select(5, box.surface(), &more);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k].q_grasp.isApprox(b[k].q_grasp));
  EXPECT_EQ(first.configurations_scored, more.configurations_scored);

  o.ik_batches = 0;
  EXPECT_FALSE(GraspSelector::Create(target.scorer, o).ok());
}

// A robot threshold (MPPI's) for the arm check; the gripper poses keep
// the scorer's.
TEST(GraspSelectionTest, ConfigurationThresholdAppliesToTheArmCheckOnly) {
  const BoxTarget box;
  testing::FakeScorer scorer;  // threshold 0.5
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.45f; };
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 40;
  GraspSelectionStats stats;
  auto plain = GraspSelector::Create(scorer, o);
  auto kept = plain->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(kept.ok());
  EXPECT_FALSE(kept->empty());  // 0.45 <= 0.5
  o.configuration_threshold = 0.4;
  auto strict = GraspSelector::Create(scorer, o);
  auto none = strict->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_GT(stats.ik_pairs, 0);
  EXPECT_EQ(stats.arm_free, 0);
  // Gripper poses at 0.45 still pass: their check keeps 0.5.
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.1f; };
  scorer.pose_probability = [](const Pose&, const ObjectHandle&) { return 0.45f; };
  auto some = strict->Select(scorer, Home(), box.surface(), 3, &stats);
  ASSERT_TRUE(some.ok());
  EXPECT_FALSE(some->empty());
  o.configuration_threshold = -0.1;
  EXPECT_FALSE(GraspSelector::Create(scorer, o).ok());
}

// The caller's hook runs once, after the gripper batch and before the arm
// batch (where the policy swaps the target out of the scene); its error
// stops the selection.
TEST(GraspSelectionTest, TheArmSceneHookRunsBetweenTheBatches) {
  const BoxTarget box;
  testing::FakeScorer scorer;
  GraspSelectionOptions o = testing::GraspAt();
  o.sampler.num_candidates = 40;
  auto selector = GraspSelector::Create(scorer, o);
  ASSERT_TRUE(selector.ok());
  int calls = 0, poses_before = -1, configs_before = -1;
  auto hook = [&]() {
    ++calls;
    poses_before = scorer.pose_calls;
    configs_before = scorer.config_calls;
    return absl::OkStatus();
  };
  auto plans = selector->Select(scorer, Home(), box.surface(), 3, nullptr, hook);
  ASSERT_TRUE(plans.ok()) << plans.status();
  EXPECT_FALSE(plans->empty());
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(poses_before, 1);
  EXPECT_EQ(configs_before, 0);
  EXPECT_EQ(scorer.config_calls, 1);
  auto failing = [] { return absl::UnavailableError("scene upload failed"); };
  EXPECT_EQ(selector->Select(scorer, Home(), box.surface(), 3, nullptr, failing).status().code(),
            absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace scn::planning
