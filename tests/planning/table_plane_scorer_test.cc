#include "core/planning/table_plane_scorer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/robot/kinematics.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

constexpr int kJ = panda::kNumJoints;

panda::JointVector Initial() {
  return Eigen::Map<const panda::JointVector>(panda::kInitialConfiguration);
}
// Reaching forward with the hand down: the TCP about 0.26 m above the
// base's height; with the shoulder 0.5 rad further forward it is 4 cm below.
panda::JointVector Above() {
  panda::JointVector q;
  q << 0, 0.5, 0, -1.5, 0, 1.8, 0.785;
  return q;
}
panda::JointVector Low() {
  panda::JointVector q = Above();
  q[1] += 0.5;
  return q;
}

// A plane over a wide table around the base, at height z.
TablePlane PlaneAt(double z) {
  TablePlane plane;
  plane.z_B = z;
  plane.min_x_B = -2;
  plane.max_x_B = 2;
  plane.min_y_B = -2;
  plane.max_y_B = 2;
  return plane;
}

// The lowest vertex of learned link k's built-in triangulated surface at q
// (its vertices lie on the true primitives, so the true lowest point is at
// or below it).
double LowestZ(const panda::JointVector& q, int learned_link) {
  const auto X_BF = panda::ForwardKinematics(q, panda::kMaxOpening);
  const auto model = panda::LinkCollisionModel::BuiltIn();
  const panda::Link link = panda::kLearnedLinks[learned_link];
  const Pose& X_BL = X_BF[panda::LinkFrameIndex(link)];
  double lowest = std::numeric_limits<double>::infinity();
  const auto& vertices = model.shape(link).mesh_L.vertices;
  for (int64_t i = 0; i < vertices.rows(); ++i)
    lowest = std::min(lowest, (X_BL * Vec3(vertices.row(i).transpose())).z());
  return lowest;
}

TEST(TablePlaneTest, ALinkCountsWhenItsLowestPointIsBelowThePlaneOverTheTable) {
  const panda::JointVector q = Initial();
  const auto X_BF = panda::ForwardKinematics(q, panda::kMaxOpening);
  EXPECT_EQ(LinksBelowTable(X_BF.data(), PlaneAt(-1.0)), 0u);
  // Just above the lowest point of the left finger's triangulated boxes:
  // the finger is below, and so is every link whose surface goes lower.
  constexpr int kLeftFinger = 8;
  const double finger_low = LowestZ(q, kLeftFinger);
  TablePlane plane = PlaneAt(finger_low + 0.01);
  plane.tolerance_m = 0;
  const uint32_t bits = LinksBelowTable(X_BF.data(), plane);
  EXPECT_NE(bits & (1u << kLeftFinger), 0u);
  for (int k = 0; k < panda::kNumLearnedLinks; ++k) {
    // The triangulated capsules lie inside the true ones, so a link whose
    // mesh dips below the plane is below it; one more than 2 cm above is not.
    if (LowestZ(q, k) < plane.z_B) {
      EXPECT_NE(bits & (1u << k), 0u) << "link " << k;
    }
    if (LowestZ(q, k) > plane.z_B + 0.02) {
      EXPECT_EQ(bits & (1u << k), 0u) << "link " << k;
    }
  }
  // The same height, the table elsewhere: nothing is over it.
  plane.min_x_B = 5;
  plane.max_x_B = 6;
  EXPECT_EQ(LinksBelowTable(X_BF.data(), plane), 0u);
  // The tolerance: a plane 5 mm above the lowest point with 1 cm of
  // tolerance is not reached.
  plane = PlaneAt(finger_low + 0.005);
  plane.tolerance_m = 0.01;
  EXPECT_EQ(LinksBelowTable(X_BF.data(), plane) & (1u << kLeftFinger), 0u);
}

TEST(TablePlaneTest, FromCloudTakesTheCloudsExtentAndRefusesBadInput) {
  const std::vector<float> cloud = {0.1f, -0.2f, 0.f, 0.5f, 0.3f, 0.01f, 0.3f, 0.0f, -0.01f};
  auto plane = TablePlane::FromCloud(cloud, 0.0);
  ASSERT_TRUE(plane.has_value());
  EXPECT_FLOAT_EQ(plane->min_x_B, 0.1f);
  EXPECT_FLOAT_EQ(plane->max_x_B, 0.5f);
  EXPECT_FLOAT_EQ(plane->min_y_B, -0.2f);
  EXPECT_FLOAT_EQ(plane->max_y_B, 0.3f);
  EXPECT_FALSE(TablePlane::FromCloud({}, 0.0).has_value());
  EXPECT_FALSE(TablePlane::FromCloud(cloud, std::nan("")).has_value());
  std::vector<float> bad = cloud;
  bad[4] = std::nanf("");
  EXPECT_FALSE(TablePlane::FromCloud(bad, 0.0).has_value());
}

TEST(TablePlaneScorerTest, ConfigurationsBelowThePlaneCollideWhateverTheCheckerSays) {
  testing::FakeScorer inner;
  inner.config_probability = [](const double*, const ConfigurationQuery&) { return 0.1f; };
  TablePlaneScorer scorer(&inner);
  std::vector<double> q(2 * kJ);
  Eigen::Map<panda::JointVector>(q.data()) = Above();
  Eigen::Map<panda::JointVector>(q.data() + kJ) = Low();
  constexpr int kLeftFinger = 8;
  for (int k = 0; k < panda::kNumLearnedLinks; ++k) ASSERT_GT(LowestZ(Above(), k), 0.02);
  ASSERT_LT(LowestZ(Low(), kLeftFinger), -0.02);
  ASSERT_GT(LowestZ(Low(), 0), 0.02);  // link1 stays above
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 2;
  query.return_links = true;
  RobotResult r;
  // No plane: the checker's answer.
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &r).ok());
  EXPECT_FLOAT_EQ(r.probabilities[1], 0.1f);
  scorer.SetTable(PlaneAt(0.0));
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &r).ok());
  EXPECT_FLOAT_EQ(r.probabilities[0], 0.1f);
  EXPECT_FLOAT_EQ(r.probabilities[1], 1.f);
  EXPECT_EQ(r.out_of_volume[1], 0);
  EXPECT_FLOAT_EQ(r.link_probabilities[10 + kLeftFinger], 1.f);
  EXPECT_FLOAT_EQ(r.link_probabilities[10 + 0], 0.f);  // link1 keeps the checker's answer
  EXPECT_FLOAT_EQ(r.link_probabilities[kLeftFinger], 0.1f);
  EXPECT_EQ(scorer.checks_below_table(), 1);
  // The table elsewhere: nothing changes.
  TablePlane away = PlaneAt(0.0);
  away.min_y_B = 3;
  away.max_y_B = 4;
  scorer.SetTable(away);
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &r).ok());
  EXPECT_FLOAT_EQ(r.probabilities[1], 0.1f);
}

// The reference: every interpolated check scored as the checker says, a
// check below the plane at probability 1, reduced by the interface's rule.
TrajectoryResult Reference(const testing::FakeScorer& inner, const TablePlane& plane,
                           const TrajectoryScoringQuery& query) {
  auto checks = InterpolateTrajectories(query);
  EXPECT_TRUE(checks.ok());
  ConfigurationQuery c;
  c.joints = checks->data();
  c.num_configs = static_cast<int64_t>(checks->size()) / kJ;
  c.openings = &query.opening;
  c.num_openings = 1;
  RobotResult scores;
  EXPECT_TRUE(inner.ScoreConfigurations(c, &scores).ok());
  for (int64_t i = 0; i < c.num_configs; ++i) {
    const auto X_BF = panda::ForwardKinematics(
        Eigen::Map<const panda::JointVector>(checks->data() + kJ * i), query.opening);
    if (LinksBelowTable(X_BF.data(), plane) != 0) scores.probabilities[i] = 1.f;
  }
  return ReduceTrajectories(query, scores);
}

TEST(TablePlaneScorerTest, TrajectoriesAreCutAtTheirFirstCheckBelowThePlaneExactly) {
  testing::FakeScorer inner;
  // The checker calls a collision where joint 1 passes 0.2 (a cut of its
  // own, to compete with the plane's), and grows its probability with
  // joint 2 otherwise.
  inner.config_probability = [](const double* q, const ConfigurationQuery&) {
    return q[0] > 0.2 ? 0.9f : static_cast<float>(0.3 + 0.1 * std::tanh(q[1]));
  };
  TablePlaneScorer scorer(&inner);
  // Rollouts from Above() lowering the hand at different rates (the
  // shoulder forward), some also turning joint 1 past the checker's cut.
  const int R = 6, W = 8, C = 4;
  std::vector<float> joints;
  std::vector<int32_t> counts;
  for (int r = 0; r < R; ++r) {
    const int waypoints = r == 5 ? 0 : W;  // one rollout without waypoints
    counts.push_back(waypoints);
    for (int k = 0; k <= waypoints; ++k) {
      panda::JointVector q = Above();
      q[1] += 0.07 * k * (r % 3);
      if (r >= 3) q[0] += 0.06 * k;
      for (int j = 0; j < kJ; ++j) joints.push_back(static_cast<float>(q[j]));
    }
  }
  TrajectoryScoringQuery query;
  query.joints = joints.data();
  query.waypoint_counts = counts.data();
  query.num_rollouts = R;
  query.checks_per_segment = C;
  query.threshold = 0.5f;
  query.return_step_probabilities = true;
  const TablePlane plane = PlaneAt(0.0);
  scorer.SetTable(plane);
  TrajectoryResult got;
  const int64_t before = inner.configs_scored;
  ASSERT_TRUE(scorer.ScoreTrajectories(query, &got).ok());
  const int64_t asked = inner.configs_scored - before;
  const TrajectoryResult want = Reference(inner, plane, query);
  EXPECT_EQ(got.first_collision, want.first_collision);
  EXPECT_EQ(got.cause, want.cause);
  EXPECT_EQ(got.max_probability, want.max_probability);
  EXPECT_EQ(got.step_probabilities, want.step_probabilities);
  // The plane cut some rollouts, and the checker was asked for less than
  // every check.
  int plane_cuts = 0;
  for (int r = 0; r < R; ++r) plane_cuts += want.first_collision[r] >= 0 && r % 3 != 0;
  EXPECT_GT(plane_cuts, 0);
  EXPECT_GT(scorer.checks_below_table(), 0);
  EXPECT_LT(asked, static_cast<int64_t>((R - 1) * W * C));
  // Without step probabilities the other answers are the same.
  query.return_step_probabilities = false;
  TrajectoryResult plain;
  ASSERT_TRUE(scorer.ScoreTrajectories(query, &plain).ok());
  EXPECT_EQ(plain.first_collision, want.first_collision);
  EXPECT_EQ(plain.max_probability, want.max_probability);
  EXPECT_TRUE(plain.step_probabilities.empty());
  // No plane: the checker's own answer.
  scorer.SetTable(std::nullopt);
  TrajectoryResult forwarded;
  ASSERT_TRUE(scorer.ScoreTrajectories(query, &forwarded).ok());
  TrajectoryResult direct;
  ASSERT_TRUE(inner.ScoreTrajectories(query, &direct).ok());
  EXPECT_EQ(forwarded.first_collision, direct.first_collision);
}

}  // namespace
}  // namespace scn::planning
