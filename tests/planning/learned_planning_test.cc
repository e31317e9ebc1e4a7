// The planning algorithms with the real in-process scorer: the shipped
// learned model behind RobotCollisionChecker and InProcessScorer, on a
// synthetic table scene. Skips when the model file is absent.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/engine/learned_checker.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/mppi.h"
#include "core/robot/ik.h"
#include "core/robot/link_geometry.h"
#include "scn_shipped_model.h"

namespace scn::planning {
namespace {

constexpr const char* kModel = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;

TEST(LearnedPlanningTest, MppiPlanIsFreeWhenScoredAgain) {
  if (!std::filesystem::exists(kModel)) GTEST_SKIP() << "no model at " << kModel;
  auto learned = LearnedChecker::Load(kModel);
  ASSERT_TRUE(learned.ok()) << learned.status();
  std::shared_ptr<const CollisionChecker> checker = *std::move(learned);
  auto robot = RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn(), 256);
  ASSERT_TRUE(robot.ok()) << robot.status();
  const Pose X_MB(Eigen::Translation3d(-0.55, 0.0, 0.0));
  InProcessScorer scorer(*std::move(robot), X_MB);
  // The table top (2 cm grid over the model volume's table) and a 10 cm box
  // standing on it, in B.
  std::vector<float> scene_B;
  auto add = [&](const Vec3& p_M) {
    const Vec3 p_B = X_MB.inverse() * p_M;
    scene_B.insert(scene_B.end(), {float(p_B.x()), float(p_B.y()), float(p_B.z())});
  };
  for (double x = -0.5; x < 0.5; x += 0.02)
    for (double y = -0.8; y < 0.8; y += 0.02) add(Vec3(x, y, 0));
  for (double u = -0.05; u <= 0.05; u += 0.01)
    for (double v = 0; v <= 0.1; v += 0.01) {
      add(Vec3(0.1 + u, -0.25, v));
      add(Vec3(0.1 + u, -0.15, v));
      add(Vec3(0.05, -0.2 + u, v));
      add(Vec3(0.15, -0.2 + u, v));
      add(Vec3(0.1 + u, -0.2 + v - 0.05, 0.1));
    }
  ASSERT_TRUE(scorer.SetScene(scene_B.data(), static_cast<int64_t>(scene_B.size() / 3)).ok());

  const panda::JointVector q0 = Eigen::Map<const panda::JointVector>(panda::kInitialConfiguration);
  Pose X_MT = Pose::Identity();
  X_MT.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  X_MT.translation() = Vec3(0.0, 0.2, 0.25);
  auto goal = panda::SolveIk(X_MB.inverse() * X_MT, q0);
  ASSERT_TRUE(goal.ok());
  MppiOptions o;
  o.collision_threshold = scorer.threshold();
  o.rollouts = 50;
  o.seed = 2;
  auto mppi = MppiPlanner::Create(o);
  auto plan = mppi->Plan(scorer, q0, {goal->q}, 0.08);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_GT(plan->configurations_checked, 0);
  if (plan->trajectory.empty()) GTEST_SKIP() << "no free progress from the start in this scene";
  EXPECT_LT(plan->cost, plan->start_cost);
  // Every waypoint of the plan, scored again on its own, is free.
  std::vector<double> q;
  for (const auto& w : plan->trajectory) q.insert(q.end(), w.data(), w.data() + 7);
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = static_cast<int64_t>(plan->trajectory.size());
  RobotResult r;
  ASSERT_TRUE(scorer.ScoreConfigurations(query, &r).ok());
  for (size_t i = 0; i < plan->trajectory.size(); ++i) {
    EXPECT_LE(r.probabilities[i], scorer.threshold()) << "waypoint " << i;
    EXPECT_EQ(r.self_collision[i], 0);
  }
}

}  // namespace
}  // namespace scn::planning
