// Grasping rules: fingers close until they touch; held when both touch the
// same object antipodally with the width inside the tolerances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/sim/test_scenes.h"

namespace scn::sim {
namespace {

using testing::BoxModel;
using testing::EmptyWorkcell;

TEST(GraspTest, BoxBetweenOpenFingersIsGraspedAndMovesWithTheHand) {
  auto wc = EmptyWorkcell();
  const Pose X_WT = wc->TcpPose_W();
  wc->AddObject(BoxModel(Vec3(0.04, 0.04, 0.04)), X_WT);
  ASSERT_TRUE(wc->CurrentContacts().empty());
  auto r = wc->GripperGrasp(0.04, 0.1, 40.0);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->held) << r->reason;
  EXPECT_EQ(r->object, 0);
  EXPECT_TRUE(r->left_contact && r->right_contact);
  EXPECT_EQ(r->left_object, 0);
  EXPECT_EQ(r->right_object, 0);
  EXPECT_NEAR(r->width, 0.04, 0.001);
  EXPECT_GT(r->duration_s, 0);
  EXPECT_EQ(wc->metrics().grasps_attempted, 1);
  EXPECT_EQ(wc->metrics().grasps_succeeded, 1);
  // The fingers rest on the box without penetrating it, and the held box
  // is not a collision of the hand.
  EXPECT_TRUE(wc->CurrentContacts().empty());

  // Held objects move rigidly with the hand.
  const Pose X_HO = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)].inverse() * X_WT;
  auto moved = wc->ExecuteTrajectory({{testing::Joint1Offset(0.3)}});
  ASSERT_TRUE(moved.ok());
  EXPECT_EQ(moved->status, MotionStatus::kReached);
  const Pose X_WO = wc->Objects()[0].X_WO;
  const Pose expected = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)] * X_HO;
  EXPECT_LT((X_WO.translation() - expected.translation()).norm(), 1e-9);
  EXPECT_GT((X_WO.translation() - X_WT.translation()).norm(), 0.05);
}

TEST(GraspTest, ClosingOnAirHoldsNothing) {
  auto wc = EmptyWorkcell();
  auto r = wc->GripperGrasp(0.04, 0.1, 40.0);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->held);
  EXPECT_EQ(r->object, -1);
  EXPECT_FALSE(r->left_contact || r->right_contact);
  EXPECT_EQ(r->left_object, -1);
  EXPECT_EQ(r->right_object, -1);
  EXPECT_NEAR(r->width, 0.0, 1e-9);
  EXPECT_EQ(wc->metrics().grasps_attempted, 1);
  EXPECT_EQ(wc->metrics().grasps_succeeded, 0);
  EXPECT_EQ(wc->state().held_object, -1);
}

TEST(GraspTest, WidthOutsideTheTolerancesHoldsNothing) {
  auto wc = EmptyWorkcell();
  wc->AddObject(BoxModel(Vec3(0.04, 0.04, 0.04)), wc->TcpPose_W());
  auto r = wc->GripperGrasp(0.06, 0.1, 40.0, 0.005, 0.005);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->held);
  EXPECT_NEAR(r->width, 0.04, 0.001);  // the fingers still stop on the box
  EXPECT_NE(r->reason.find("width"), std::string::npos) << r->reason;
}

TEST(GraspTest, OneFingerContactHoldsNothing) {
  auto wc = EmptyWorkcell();
  // A box off-centre along the closing axis: only one finger reaches it
  // before the other closes fully.
  Pose X = wc->TcpPose_W();
  const Vec3 y_W = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)].linear().col(1);
  X.translation() += 0.03 * y_W;
  wc->AddObject(BoxModel(Vec3(0.015, 0.015, 0.04)), X);
  ASSERT_TRUE(wc->CurrentContacts().empty());
  auto r = wc->GripperGrasp(0.01, 0.1, 40.0, 0.02, 0.02);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->held);
  EXPECT_NE(r->left_contact, r->right_contact);
  EXPECT_EQ(std::max(r->left_object, r->right_object), 0);  // the one that reached it
  EXPECT_EQ(std::min(r->left_object, r->right_object), -1);
}

TEST(GraspTest, SlantedFacesOutsideTheFrictionConeSlip) {
  // A wedge whose faces meet the closing axis at 45 degrees: with mu = 0.5
  // (cone half-angle 26.6 degrees) the fingers cannot hold it.
  auto wc = EmptyWorkcell();
  const Pose X_WH = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)];
  Pose X = wc->TcpPose_W();
  X.linear() =
      X_WH.linear() * AxisAngle(Vec3::UnitZ(), M_PI / 4);  // box rotated in the closing plane
  wc->AddObject(BoxModel(Vec3(0.03, 0.03, 0.04)), X);
  auto r = wc->GripperGrasp(0.042, 0.1, 40.0, 0.01, 0.01);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->left_contact && r->right_contact);
  EXPECT_FALSE(r->held) << r->reason;
}

// The pads are flat (the built-in finger's grasp pad box). A cube held square
// but off centre along the approach, so that one of its edges lies within
// the pads' 18.5 mm height: each pad presses the side face, and the face
// across the edge is touched only along it. The old rule took FCL's one
// nearest triangle, which read the edge's other face (90 degrees off) for
// every offset here.
TEST(GraspTest, AFlatPadOverAnEdgeHoldsByTheFaceItPresses) {
  for (double dz : {-0.025, -0.02, -0.015, 0.015, 0.02, 0.025}) {
    for (double roll : {0.0, 0.3}) {  // about the closing axis: the faces stay parallel
      auto wc = EmptyWorkcell();
      const Pose X_WH = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)];
      Pose X = wc->TcpPose_W();
      X.translation() += dz * X_WH.linear().col(2);
      X.linear() = X_WH.linear() * AxisAngle(Vec3::UnitY(), roll);
      wc->AddObject(BoxModel(Vec3(0.04, 0.04, 0.04)), X);
      auto r = wc->GripperGrasp(0.04, 0.1, 40.0, 0.01, 0.01);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_TRUE(r->held) << "offset " << dz << " m, roll " << roll << ": " << r->reason;
    }
  }
}

// A face tilted toward the approach: the pad's lower or upper edge meets it,
// and the squeeze leaves that face's cone once the tilt passes atan(0.5).
TEST(GraspTest, APadEdgeOnAFaceTiltedPastTheConeSlips) {
  for (double tilt : {0.2, 0.7}) {  // radians about the pad's width axis (the hand's x)
    auto wc = EmptyWorkcell();
    const Pose X_WH = wc->LinkPoses()[static_cast<int>(panda::Link::kHand)];
    Pose X = wc->TcpPose_W();
    X.linear() = X_WH.linear() * AxisAngle(Vec3::UnitX(), tilt);
    wc->AddObject(BoxModel(Vec3(0.03, 0.03, 0.03)), X);
    auto r = wc->GripperGrasp(0.03, 0.1, 40.0, 0.03, 0.03);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->left_contact && r->right_contact) << r->reason;
    if (tilt < std::atan(0.5)) {
      EXPECT_TRUE(r->held) << "tilt " << tilt << ": " << r->reason;
    } else {
      EXPECT_FALSE(r->held) << "tilt " << tilt;
      EXPECT_NE(r->reason.find("not antipodal"), std::string::npos) << r->reason;
    }
  }
}

TEST(GraspTest, BadArgumentsAreRejectedAndChangeNothing) {
  auto wc = EmptyWorkcell();
  const double before = wc->state().finger_width;
  EXPECT_EQ(wc->GripperGrasp(0.2, 0.1, 40).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->GripperGrasp(0.04, -1, 40).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->GripperGrasp(0.04, 0.1, NAN).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->GripperMove(NAN, 0.1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->state().finger_width, before);
  EXPECT_EQ(wc->metrics().grasps_attempted, 0);
}

}  // namespace
}  // namespace scn::sim

