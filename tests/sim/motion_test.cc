// Execution rules: velocity-limited kinematic motion, dense checking of
// every executed segment, contact records with link and depth.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/sim/test_scenes.h"

namespace scn::sim {
namespace {

using testing::BoxModel;
using testing::EmptyWorkcell;
using testing::HandPose_W;
using testing::Joint1Offset;

TEST(MotionTest, ReachesTheGoalWithinVelocityLimits) {
  auto wc = EmptyWorkcell();
  const panda::JointVector goal = Joint1Offset(0.5);
  ASSERT_TRUE(wc->StartTrajectory({{goal}}).ok());
  double max_speed = 0;
  MotionProgress p;
  do {
    p = wc->Advance(0.05);
    max_speed = std::max(max_speed, std::abs(wc->state().dq[0]));
  } while (p.status == MotionStatus::kMoving);
  EXPECT_EQ(p.status, MotionStatus::kReached);
  EXPECT_LT((wc->state().q - goal).norm(), 1e-12);
  EXPECT_LE(max_speed, panda::kVelocityLimits[0] + 1e-9);
  // 0.5 rad at 2.175 rad/s takes 0.23 s.
  EXPECT_NEAR(wc->state().time_s, 0.5 / panda::kVelocityLimits[0], 0.002);
  EXPECT_TRUE(wc->metrics().collisions.empty());
}

TEST(MotionTest, TrajectoryThroughABoxIsReportedWithTheLinkAndADepth) {
  auto wc = EmptyWorkcell();
  // A 6 cm box where the hand passes halfway along the motion.
  Pose X = HandPose_W(*wc, Joint1Offset(0.6));
  X.translation() += X.linear().col(2) * 0.03;
  wc->AddObject(BoxModel(Vec3(0.06, 0.06, 0.06)), X);
  ASSERT_TRUE(wc->CurrentContacts().empty());
  auto r = wc->ExecuteTrajectory({{Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, MotionStatus::kReached);  // count-and-continue by default
  bool hand = false;
  for (const Contact& c : r->new_contacts) {
    EXPECT_EQ(c.type, ContactType::kRobotObject);
    EXPECT_EQ(c.object, 0);
    EXPECT_GT(c.depth, 0);
    EXPECT_TRUE(c.link == "hand" || c.link == "leftfinger" || c.link == "rightfinger" ||
                c.link == "link7")
        << c.link;
    if (c.link == "hand") hand = true;
  }
  EXPECT_TRUE(hand);
  const EpisodeMetrics& m = wc->metrics();
  EXPECT_EQ(m.collisions_by_type[static_cast<int>(ContactType::kRobotObject)],
            static_cast<int>(r->new_contacts.size()));
  // The box is more than a centimetre deep in the hand at some check.
  EXPECT_GT(m.max_depth_by_type[static_cast<int>(ContactType::kRobotObject)], 0.01);
}

TEST(MotionTest, StopOnCollisionEndsTheMotionAtTheContact) {
  WorkcellOptions options;
  options.stop_on_collision = true;
  auto wc = EmptyWorkcell(options);
  Pose X = HandPose_W(*wc, Joint1Offset(0.6));
  X.translation() += X.linear().col(2) * 0.03;
  wc->AddObject(BoxModel(Vec3(0.06, 0.06, 0.06)), X);
  auto r = wc->ExecuteTrajectory({{Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, MotionStatus::kCollided);
  ASSERT_FALSE(r->new_contacts.empty());
  const double q1 = wc->state().q[0] - Workcell::StartConfiguration()[0];
  EXPECT_GT(q1, 0.05);
  EXPECT_LT(q1, 0.6);
  // It stops within one check step of first contact: barely in.
  const auto now = wc->CurrentContacts();
  ASSERT_FALSE(now.empty());
  for (const Contact& c : now) EXPECT_LT(c.depth, 0.015);
  EXPECT_EQ(wc->state().status, MotionStatus::kCollided);
}

// A 2 mm plate across the hand's path halfway between two waypoints 0.6 rad
// apart: neither waypoint touches it, the dense check of the segment does.
Pose PlateAcrossThePath(const Workcell& wc) {
  const Pose X_mid = HandPose_W(wc, Joint1Offset(0.6));
  const Vec3 dir =
      (HandPose_W(wc, Joint1Offset(0.601)).translation() - X_mid.translation()).normalized();
  Vec3 b = dir.cross(Vec3::UnitZ()).normalized();
  Mat3 R;
  R.col(0) = dir;
  R.col(1) = b;
  R.col(2) = dir.cross(b);
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = X_mid.translation() + X_mid.linear().col(2) * 0.05;
  return X;
}

TEST(MotionTest, ThinPlateBetweenWaypointsIsCaughtByTheDenseCheck) {
  auto wc = EmptyWorkcell();
  wc->AddObject(BoxModel(Vec3(0.002, 0.15, 0.15)), PlateAcrossThePath(*wc));
  ASSERT_TRUE(wc->ContactsAt(Workcell::StartConfiguration()).empty());
  ASSERT_TRUE(wc->ContactsAt(Joint1Offset(1.2)).empty());
  auto r = wc->ExecuteTrajectory({{Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  ASSERT_FALSE(r->new_contacts.empty());
  EXPECT_EQ(r->new_contacts[0].object, 0);
  EXPECT_GT(r->new_contacts[0].depth, 0);
  // Dense: at least one check per centimetre of the hand's 0.6 rad arc.
  EXPECT_GE(r->checks, 20);
}

TEST(MotionTest, ThePlateIsMissedWithoutTheDenseCheck) {
  // The same motion checked only where it ends shows what the dense check
  // is for (and that the test above can fail).
  WorkcellOptions options;
  options.check_step_m = 10.0;
  options.check_step_rad = 10.0;
  auto wc = EmptyWorkcell(options);
  wc->AddObject(BoxModel(Vec3(0.002, 0.15, 0.15)), PlateAcrossThePath(*wc));
  auto r = wc->ExecuteTrajectory({{Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->new_contacts.empty());
}

TEST(MotionTest, BlendedWaypointsArePassedAndPreciseOnesReached) {
  auto wc = EmptyWorkcell();
  Waypoint a{Joint1Offset(0.2), 0.05, false};
  Waypoint b{Joint1Offset(0.4), 0.0, true};
  auto r = wc->ExecuteTrajectory({a, b});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, MotionStatus::kReached);
  EXPECT_EQ(r->waypoint_index, 1);
  EXPECT_LT((wc->state().q - b.q).norm(), 1e-12);
}

TEST(MotionTest, BadTrajectoriesAreRejectedAndChangeNothing) {
  auto wc = EmptyWorkcell();
  const panda::JointVector q0 = wc->state().q;
  panda::JointVector nan = q0;
  nan[2] = NAN;
  panda::JointVector beyond = q0;
  beyond[3] = 0.5;  // joint 4's upper limit is -0.0698
  EXPECT_EQ(wc->StartTrajectory({}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->StartTrajectory({{nan}}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->StartTrajectory({{beyond}}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(wc->StartTrajectory({{q0}}, 0.0).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(wc->moving());
  EXPECT_EQ(wc->state().q, q0);
  ASSERT_TRUE(wc->StartTrajectory({{Joint1Offset(0.5)}}).ok());
  EXPECT_EQ(wc->StartTrajectory({{q0}}).code(), absl::StatusCode::kFailedPrecondition);
  wc->Advance(0.05);
  wc->Stop();
  EXPECT_EQ(wc->state().status, MotionStatus::kStopped);
  EXPECT_GT(wc->state().q[0], q0[0]);
  EXPECT_LT(wc->state().q[0], q0[0] + 0.5);
}

TEST(MotionTest, HeldObjectAgainstTheSceneIsRecorded) {
  auto wc = EmptyWorkcell();
  wc->AddObject(BoxModel(Vec3(0.04, 0.04, 0.04)), wc->TcpPose_W());
  ASSERT_TRUE(wc->GripperGrasp(0.04, 0.1, 40)->held);
  // A slab whose top is 1.4 cm below the TCP halfway along the motion: the
  // held box reaches 2 cm below the TCP, the fingertips 1 cm.
  Pose X = testing::TcpPose_W(*wc, Joint1Offset(0.6));
  X.linear().setIdentity();
  X.translation().z() -= 0.014 + 0.02;
  wc->AddObject(BoxModel(Vec3(0.12, 0.12, 0.04)), X);
  auto r = wc->ExecuteTrajectory({{Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  bool held = false;
  for (const Contact& c : r->new_contacts) {
    EXPECT_NE(c.type, ContactType::kRobotObject) << c.link;
    if (c.type == ContactType::kHeldObject && c.object == 1 && c.depth > 0) held = true;
  }
  EXPECT_TRUE(held);
  EXPECT_EQ(wc->metrics().collisions_by_type[static_cast<int>(ContactType::kHeldObject)], 1);
}

TEST(MotionTest, SelfCollisionIsRecorded) {
  auto wc = EmptyWorkcell();
  // Elbow folded fully with the wrist turned into the upper arm.
  panda::JointVector q;
  q << 0.0, 0.0, 0.0, -3.0, 0.0, 0.2, 0.0;
  ASSERT_TRUE(panda::WithinLimits(q));
  bool self = false;
  for (const Contact& c : wc->ContactsAt(q)) self |= c.type == ContactType::kSelf && c.depth > 0;
  EXPECT_TRUE(self);
}

}  // namespace
}  // namespace scn::sim
