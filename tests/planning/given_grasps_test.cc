// The given-grasps protocol's grasps (core/planning/given_grasps.h): sampled
// on the true mesh they touch its surface and clear it on the way in; handed
// to grasp selection, a real collision checker still refuses the one whose
// fingers meet a hand-made obstacle, and the table-plane rules still drop
// grasps from below.
#include "core/planning/given_grasps.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "core/baselines/point_distance_checker.h"
#include "core/engine/robot_checker.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/grasp_sampler.h"
#include "core/planning/grasp_selection.h"
#include "core/planning/gripper.h"
#include "core/world/collision.h"
#include "core/world/shapes.h"

namespace scn::planning {
namespace {

// A 5 x 5 x 8 cm box standing on the table (z = 0) at (0.5, 0) in W = B.
const Vec3 kBoxSize(0.05, 0.05, 0.08);
Pose BoxPose_W() { return Pose(Eigen::Translation3d(0.5, 0.0, 0.04)); }

panda::JointVector Home() {
  return Eigen::Map<const panda::JointVector>(panda::kInitialConfiguration);
}

TEST(GivenGraspsTest, TrueMeshGraspsTouchTheSurfaceAndClearTheApproach) {
  const TriangleMesh box = MakeBoxMesh(kBoxSize);
  const Pose X_WO =
      Pose(Eigen::Translation3d(0.4, -0.1, 0.04)) * Pose(Eigen::AngleAxisd(0.7, Vec3::UnitZ()));
  TrueMeshGraspOptions o;
  o.num_grasps = 40;
  auto grasps = SampleTrueMeshGrasps(box, X_WO, o, 7);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GE(grasps->size(), 10u);
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok());
  CollisionScene object_W;
  object_W.AddObject(CollisionMesh::Create(box), X_WO);
  const Vec3 half = kBoxSize / 2;
  for (const GivenGrasp& g : *grasps) {
    // Both contacts on a face of the box: inside it, and on its boundary.
    for (const Vec3& c_W : {g.contact1_W, g.contact2_W}) {
      const Vec3 c_O = X_WO.inverse() * c_W;
      EXPECT_LE((c_O.cwiseAbs() - half).maxCoeff(), 1e-6);
      EXPECT_NEAR((c_O.cwiseAbs().array() / half.array()).maxCoeff(), 1.0, 1e-5);
    }
    EXPECT_NEAR(g.width, (g.contact2_W - g.contact1_W).norm(), 1e-9);
    // Closing along hand y, the TCP standoff behind the contacts' midpoint.
    const Vec3 y_W = g.X_WH.linear().col(1);
    EXPECT_GT(std::abs(y_W.dot((g.contact2_W - g.contact1_W).normalized())), 0.999);
    // Usable beside the table (its top at z = 0): not from below, the
    // gripper above the top at the grasp and the pre-grasp.
    EXPECT_LE(g.X_WH.linear()(2, 2), 1e-9);
    for (const Pose& X : {g.X_WH, PreGraspPose(g.X_WH, o.pregrasp_offset)}) {
      const Eigen::MatrixXd v_W = (gripper->mesh_H().vertices * X.linear().transpose()).rowwise() +
                                  X.translation().transpose();
      EXPECT_GE(v_W.col(2).minCoeff(), o.table_clearance - 1e-9);
    }
    // Free of the object at the grasp and at the pre-grasp.
    EXPECT_FALSE(object_W.Collides(*gripper->collision(), g.X_WH));
    EXPECT_FALSE(object_W.Collides(*gripper->collision(), PreGraspPose(g.X_WH, o.pregrasp_offset)));
  }
  // Deterministic in the seed.
  auto again = SampleTrueMeshGrasps(box, X_WO, o, 7);
  ASSERT_TRUE(again.ok());
  ASSERT_EQ(again->size(), grasps->size());
  EXPECT_TRUE(again->front().X_WH.isApprox(grasps->front().X_WH));
}

TEST(GivenGraspsTest, BadOptionsAreRefused) {
  const TriangleMesh box = MakeBoxMesh(kBoxSize);
  EXPECT_EQ(SampleTrueMeshGrasps(TriangleMesh(), Pose::Identity(), {}, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  for (auto bad : {+[](TrueMeshGraspOptions* o) { o->num_grasps = -1; },
                   +[](TrueMeshGraspOptions* o) { o->opening = 0.09; },
                   +[](TrueMeshGraspOptions* o) { o->pregrasp_offset = -0.1; },
                   +[](TrueMeshGraspOptions* o) { o->approach_checks = 101; },
                   +[](TrueMeshGraspOptions* o) { o->oversample = 0; },
                   +[](TrueMeshGraspOptions* o) { o->table_clearance = -0.01; }}) {
    TrueMeshGraspOptions o;
    bad(&o);
    EXPECT_EQ(SampleTrueMeshGrasps(box, Pose::Identity(), o, 1).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
}

TEST(GivenGraspsTest, GraspsFromBelowOrUnderTheTableAreDropped) {
  CloudGraspOptions sampler;  // the table at z = 0, no approach from below
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok());
  const PointCloud cloud_H = SampleGripperCloud(*gripper, 512, 1);
  const Vec3 c(0.5, 0.0, 0.06);
  GivenGrasp top, below, low_side;
  top.X_WH = GraspPose(c - 0.1 * Vec3(0, 0, -1), Vec3::UnitY(), Vec3(0, 0, -1));
  below.X_WH = GraspPose(c - 0.1 * Vec3(0, 0, 1), Vec3::UnitY(), Vec3(0, 0, 1));
  // From the side at 1 cm above the table: the fingers reach below it.
  low_side.X_WH = GraspPose(Vec3(0.4, 0.0, 0.01), Vec3::UnitY(), Vec3::UnitX());
  const std::vector<CloudGrasp> in_B =
      GivenGraspsInBase({top, below, low_side}, Pose::Identity(), sampler.pregrasp_offset);
  ASSERT_EQ(in_B.size(), 3u);
  EXPECT_TRUE(in_B[0].X_BH_pregrasp.isApprox(PreGraspPose(top.X_WH, sampler.pregrasp_offset)));
  const std::vector<CloudGrasp> kept = KeepReachableFromAbove(in_B, cloud_H, sampler);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_TRUE(kept[0].X_BH.isApprox(top.X_WH));
}

// A real checker (points closer than 1 cm collide) behind the in-process
// scorer, the model frame 0.55 m ahead of the base.
std::unique_ptr<InProcessScorer> PointDistanceScorer() {
  auto checker = baselines::PointDistanceChecker::Create({});
  if (!checker.ok()) return nullptr;
  std::shared_ptr<const CollisionChecker> shared = *std::move(checker);
  auto robot = RobotCollisionChecker::Create(shared, panda::LinkCollisionModel::BuiltIn(), 256);
  if (!robot.ok()) return nullptr;
  return std::make_unique<InProcessScorer>(*std::move(robot),
                                           Pose(Eigen::Translation3d(-0.55, 0.0, 0.0)));
}

TEST(GivenGraspsTest, TheCheckerStillRefusesAGivenGraspInCollision) {
  TrueMeshGraspOptions o;
  o.num_grasps = 60;
  auto grasps = SampleTrueMeshGrasps(MakeBoxMesh(kBoxSize), BoxPose_W(), o, 3);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  auto scorer = PointDistanceScorer();
  ASSERT_NE(scorer, nullptr);
  GraspSelectionOptions options;
  options.gripper_threshold = options.configuration_threshold = 0.5;
  auto selector = GraspSelector::Create(*scorer, options);
  ASSERT_TRUE(selector.ok()) << selector.status();

  // A scene point far from everything: the first top-down grasp (contacts
  // high enough for the fingertips to clear the table) that the arm reaches
  // is planned, handed over alone as the protocol hands grasps over.
  std::vector<float> far_B = {0.9f, 0.6f, 0.2f};
  ASSERT_TRUE(scorer->SetScene(far_B.data(), 1).ok());
  std::vector<CloudGrasp> given;
  TargetSurface target;  // no cloud: the candidates are given
  GraspSelectionStats stats;
  const GivenGrasp* chosen = nullptr;
  for (const GivenGrasp& g : *grasps) {
    if (g.X_WH.linear()(2, 2) > -0.95 || std::min(g.contact1_W.z(), g.contact2_W.z()) < 0.03)
      continue;
    given = GivenGraspsInBase({g}, Pose::Identity(), 0.1);
    target.given_candidates_B = &given;
    auto plans = selector->Select(*scorer, Home(), target, 1, &stats);
    ASSERT_TRUE(plans.ok()) << plans.status();
    EXPECT_EQ(stats.candidates, 1);
    EXPECT_EQ(stats.gripper_free, 1);
    if (plans->size() == 1) {
      EXPECT_TRUE(plans->front().grasp.X_BH.isApprox(g.X_WH));
      chosen = &g;
      break;
    }
  }
  ASSERT_NE(chosen, nullptr) << "no top-down grasp the arm reaches among " << grasps->size();

  // A hand-made obstacle where the left finger will be (2 x 2 x 2 cm just
  // outside the open finger, in the hand frame): the checker refuses it.
  std::vector<float> obstacle_B;
  for (double x = -0.01; x <= 0.01; x += 0.004)
    for (double y = 0.045; y <= 0.065; y += 0.004)
      for (double z = 0.09; z <= 0.11; z += 0.004) {
        const Vec3 p_B = chosen->X_WH * Vec3(x, y, z);
        obstacle_B.insert(obstacle_B.end(), {float(p_B.x()), float(p_B.y()), float(p_B.z())});
      }
  ASSERT_TRUE(scorer->SetScene(obstacle_B.data(), int64_t(obstacle_B.size() / 3)).ok());
  auto refused = selector->Select(*scorer, Home(), target, 1, &stats);
  ASSERT_TRUE(refused.ok()) << refused.status();
  EXPECT_EQ(stats.candidates, 1);
  EXPECT_EQ(stats.gripper_free, 0);
  EXPECT_TRUE(refused->empty());
}

}  // namespace
}  // namespace scn::planning
