#include "core/planning/placement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/planning/gripper.h"
#include "core/robot/kinematics.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

using panda::JointVector;

// Holding an object from above: the hand pointing down over (0.5, 0, 0.3),
// the object 4 cm below the TCP; it rested at (0.5, 0, 0.03).
struct HeldFromAbove {
  absl::StatusOr<panda::IkSolution> ik;
  Pose X_BO_rest = Pose(Eigen::Translation3d(0.5, 0.0, 0.03));
  Pose X_HO = Pose::Identity();
  HeldFromAbove() {
    Pose X_BT = Pose::Identity();
    X_BT.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
    X_BT.translation() = Vec3(0.5, 0.0, 0.3);
    ik = panda::SolveIk(X_BT, Eigen::Map<const JointVector>(panda::kInitialConfiguration));
    if (!ik.ok()) return;
    const Pose X_BH = panda::ForwardKinematics(ik->q)[static_cast<int>(panda::Frame::kHand)];
    X_HO = X_BH.inverse() * Pose(Eigen::Translation3d(0.5, 0.0, 0.3 - 0.04));
  }
};

TEST(PlacementTest, LowestFreePlacesAwayFromTheCurrentOne) {
  testing::FakeScorer scorer;
  auto held = scorer.AddObject(nullptr, 100);
  const HeldFromAbove h;
  ASSERT_TRUE(h.ik.ok());
  const auto& ik = h.ik;
  const Pose &X_BO_rest = h.X_BO_rest, &X_HO = h.X_HO;
  // The object collides on the table's +y half and below 3 cm of lift.
  scorer.pose_probability = [](const Pose& X, const ObjectHandle&) {
    return X.translation().y() > 0 || X.translation().z() < 0.06 ? 0.9f : 0.f;
  };
  PlacementOptions o = testing::PlacementAt();
  o.num_samples = 2000;
  o.max_candidates = 30;
  PlacementStats stats;
  auto places = SelectPlacements(scorer, ik->q, *held, X_HO, X_BO_rest, 0.04, o, 5, &stats);
  ASSERT_TRUE(places.ok()) << places.status();
  ASSERT_FALSE(places->empty());
  EXPECT_EQ(scorer.pose_calls, 1);
  EXPECT_EQ(scorer.config_calls, 1);
  EXPECT_EQ(scorer.last_held.id, held->id);
  double last_z = -1;
  for (const Placement& p : *places) {
    const Vec3 t = p.X_BO.translation();
    EXPECT_LE(t.y(), 0);
    EXPECT_GE(t.z(), 0.06);
    EXPECT_GT((t.head<2>() - X_BO_rest.translation().head<2>()).norm(), 0.25);
    EXPECT_GE(t.z(), last_z);
    last_z = t.z();
    // The arm at q holds the object exactly there.
    const Pose X_BH_q = panda::ForwardKinematics(p.q)[static_cast<int>(panda::Frame::kHand)];
    EXPECT_LT(((X_BH_q * X_HO).translation() - t).norm(), 1e-4);
    EXPECT_TRUE(panda::WithinLimits(p.q));
  }
  // The lowest free heights are near the collision boundary.
  EXPECT_LT(places->front().X_BO.translation().z(), 0.06 + 0.03);
  // Arms that collide are dropped.
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.7f; };
  auto none = SelectPlacements(scorer, ik->q, *held, X_HO, X_BO_rest, 0.04, o, 5);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  // The arm check follows the configuration threshold (MPPI's, which must
  // accept the goal), the object poses their own 0.5.
  scorer.config_probability = [](const double*, const ConfigurationQuery&) { return 0.45f; };
  auto at_scorer = SelectPlacements(scorer, ik->q, *held, X_HO, X_BO_rest, 0.04, o, 5);
  ASSERT_TRUE(at_scorer.ok());
  EXPECT_FALSE(at_scorer->empty());
  o.configuration_threshold = 0.4;
  auto at_robot = SelectPlacements(scorer, ik->q, *held, X_HO, X_BO_rest, 0.04, o, 5, &stats);
  ASSERT_TRUE(at_robot.ok());
  EXPECT_TRUE(at_robot->empty());
  EXPECT_GT(stats.object_free, 0);
  o.configuration_threshold = 1.5;
  EXPECT_EQ(SelectPlacements(scorer, ik->q, *held, X_HO, X_BO_rest, 0.04, o, 5).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// With clearance_m and a scene, the placements that keep the held object
// clear of every scene point come first; the rest follow, lowest first.
TEST(PlacementTest, PlacementsClearOfTheSceneComeFirst) {
  testing::FakeScorer scorer;
  auto held = scorer.AddObject(nullptr, 100);
  const HeldFromAbove h;
  ASSERT_TRUE(h.ik.ok());
  // A wall of scene points along x = 0.45 over the whole table's width: a
  // place within 5 cm + 3 cm of it in x is not clear.
  std::vector<float> wall;
  for (int k = 0; k <= 160; ++k) wall.insert(wall.end(), {0.45f, -0.8f + 0.01f * k, 0.05f});
  PlacementScene scene;
  scene.points_B = wall.data();
  scene.n = static_cast<int64_t>(wall.size() / 3);
  scene.object_radius_m = 0.05;
  PlacementOptions o = testing::PlacementAt();
  o.num_samples = 2000;
  o.max_candidates = 30;
  o.clearance_m = 0.03;
  PlacementStats stats;
  auto select = [&] {
    return SelectPlacements(scorer, h.ik->q, *held, h.X_HO, h.X_BO_rest, 0.04, o, 5, &stats,
                            &scene);
  };
  auto places = select();
  ASSERT_TRUE(places.ok()) << places.status();
  ASSERT_FALSE(places->empty());
  EXPECT_GT(stats.clear, 0);
  EXPECT_LT(stats.clear, stats.samples);
  for (const Placement& p : *places) {
    EXPECT_GE(std::abs(p.X_BO.translation().x() - 0.45), 0.08 - 1e-6);
    EXPECT_TRUE(p.clear);
  }
  // Without the rule the lowest free places lie anywhere, the wall's
  // neighbourhood among them.
  o.clearance_m = 0;
  o.max_results = 100;
  auto anywhere = select();
  ASSERT_TRUE(anywhere.ok());
  int near_wall = 0;
  for (const Placement& p : *anywhere) {
    near_wall += std::abs(p.X_BO.translation().x() - 0.45) < 0.08;
    EXPECT_FALSE(p.clear);
  }
  EXPECT_GT(near_wall, 0);
  // A scene with nothing in it leaves every free place clear.
  o.clearance_m = 0.03;
  scene.n = 0;
  auto empty = select();
  ASSERT_TRUE(empty.ok());
  ASSERT_FALSE(empty->empty());
  for (const Placement& p : *empty) EXPECT_TRUE(p.clear);
  o.clearance_m = -0.01;
  EXPECT_FALSE(select().ok());
}

TEST(PlacementTest, RejectsBadInput) {
  testing::FakeScorer scorer;
  const JointVector q = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
  EXPECT_EQ(SelectPlacements(scorer, q, {}, Pose::Identity(), Pose::Identity(), 0.04,
                             testing::PlacementAt(), 0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  auto held = scorer.AddObject(nullptr, 1);
  PlacementOptions o = testing::PlacementAt();
  o.num_samples = 0;
  EXPECT_FALSE(
      SelectPlacements(scorer, q, *held, Pose::Identity(), Pose::Identity(), 0.04, o, 0).ok());
  EXPECT_EQ(SelectPlacements(scorer, q, ObjectHandle{"x"}, Pose::Identity(), Pose::Identity(), 0.04,
                             testing::PlacementAt(), 0)
                .status()
                .code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace scn::planning
