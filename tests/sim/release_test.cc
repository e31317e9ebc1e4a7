// Release rules: a let-go object drops along gravity until it rests, and is
// stable there or counted as toppled.
#include <gtest/gtest.h>

#include "core/robot/ik.h"
#include "tests/sim/test_scenes.h"

namespace scn::sim {
namespace {

using testing::BoxModel;
using testing::EmptyWorkcell;

TEST(ReleaseTest, ObjectReleasedAboveTheTableDropsAndSettles) {
  auto wc = EmptyWorkcell();
  const Pose X_WT = wc->TcpPose_W();
  ASSERT_GT(X_WT.translation().z(), 0.3);
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), X_WT);
  auto g = wc->GripperGrasp(0.05, 0.1, 40);
  ASSERT_TRUE(g.ok() && g->held) << (g.ok() ? g->reason : g.status().ToString());
  auto r = wc->GripperMove(0.08, 0.1);
  ASSERT_TRUE(r.ok());
  const ReleaseResult& rel = r->release;
  EXPECT_TRUE(rel.released);
  EXPECT_TRUE(rel.resting);
  EXPECT_TRUE(rel.stable);
  EXPECT_FALSE(rel.toppled);
  EXPECT_TRUE(rel.in_zone);
  EXPECT_TRUE(rel.placement_succeeded());
  // Resting on its face: centre of mass 2.5 cm above the table, within the
  // rest resolution.
  EXPECT_NEAR(rel.X_WO.translation().z(), 0.025, 0.0015);
  EXPECT_NEAR(rel.X_WO.translation().x(), X_WT.translation().x(), 1e-9);
  EXPECT_NEAR(rel.fall_height, X_WT.translation().z() - 0.025, 0.0015);
  const EpisodeMetrics& m = wc->metrics();
  EXPECT_EQ(m.placements_attempted, 1);
  EXPECT_EQ(m.placements_succeeded, 1);
  EXPECT_EQ(m.toppled, 0);
  EXPECT_EQ(m.drops, 0);
  EXPECT_EQ(wc->state().held_object, -1);
  EXPECT_FALSE(wc->Objects()[0].held);
}

// An object picked again from where it was put and put down again is one
// object placed: the metrics count each object's placement once.
TEST(ReleaseTest, AnObjectPlacedTwiceCountsOnce) {
  auto wc = EmptyWorkcell();
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), wc->TcpPose_W());
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE(::testing::Message() << "round " << round);
    if (round > 0) {
      // The hand back around the box where it rests, by IK (teleported).
      Pose X_WT = wc->TcpPose_W();
      X_WT.translation() = wc->Objects()[0].X_WO.translation();
      auto ik = panda::SolveIk(wc->X_WB().inverse() * X_WT, wc->state().q);
      ASSERT_TRUE(ik.ok()) << ik.status();
      ASSERT_TRUE(wc->GripperMove(0.08, 0.1).ok());
      ASSERT_TRUE(wc->SetJointPositions(ik->q).ok());
    }
    auto g = wc->GripperGrasp(0.05, 0.1, 40);
    ASSERT_TRUE(g.ok() && g->held) << (g.ok() ? g->reason : g.status().ToString());
    auto r = wc->GripperMove(0.08, 0.1);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->release.placement_succeeded());
  }
  const EpisodeMetrics& m = wc->metrics();
  EXPECT_EQ(m.grasps_succeeded, 2);
  EXPECT_EQ(m.placements_attempted, 2);
  EXPECT_EQ(m.placements_succeeded, 1);
  EXPECT_EQ(m.placements_in_zone, 1);
}

TEST(ReleaseTest, AMoveToTheHeldWidthReleasesAndANarrowerOneKeepsHolding) {
  auto wc = EmptyWorkcell();
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), wc->TcpPose_W());
  auto g = wc->GripperGrasp(0.05, 0.1, 40);
  ASSERT_TRUE(g.ok() && g->held) << (g.ok() ? g->reason : g.status().ToString());
  auto squeeze = wc->GripperMove(g->width - 0.005, 0.1);
  ASSERT_TRUE(squeeze.ok());
  EXPECT_TRUE(squeeze->held);
  EXPECT_FALSE(squeeze->release.released);
  EXPECT_EQ(wc->state().held_object, 0);
  // The same width the fingers hold it at: the grasp ends, as at the full
  // opening, where no wider move exists.
  auto same = wc->GripperMove(g->width, 0.1);
  ASSERT_TRUE(same.ok());
  EXPECT_FALSE(same->held);
  EXPECT_TRUE(same->release.released);
  EXPECT_EQ(wc->state().held_object, -1);
  EXPECT_EQ(wc->metrics().placements_attempted, 1);
  // Free again: the next grasp is allowed.
  EXPECT_TRUE(wc->GripperMove(0.08, 0.1).ok());
  EXPECT_TRUE(wc->GripperGrasp(0.05, 0.1, 40).ok());
}

TEST(ReleaseTest, ObjectReleasedOverAnEdgeToppledAndIsCounted) {
  auto wc = EmptyWorkcell();
  const Pose X_WT = wc->TcpPose_W();
  // The table's +x edge 1 cm short of the box's centre: part of the box
  // lands on the table, its centre of mass is past the edge.
  const double edge_x = X_WT.translation().x() - 0.01;
  wc->SetTable(edge_x - 0.5, 0.0, 1.0, 1.6);
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), X_WT);
  ASSERT_TRUE(wc->GripperGrasp(0.05, 0.1, 40)->held);
  auto r = wc->GripperMove(0.08, 0.1);
  ASSERT_TRUE(r.ok());
  const ReleaseResult& rel = r->release;
  EXPECT_TRUE(rel.released);
  EXPECT_FALSE(rel.stable);
  EXPECT_TRUE(rel.toppled);
  EXPECT_TRUE(rel.fell_off_table);
  EXPECT_FALSE(rel.placement_succeeded());
  EXPECT_EQ(wc->metrics().toppled, 1);
  EXPECT_EQ(wc->metrics().drops, 1);
  EXPECT_EQ(wc->metrics().placements_succeeded, 0);
  EXPECT_TRUE(wc->Objects()[0].on_floor);
}

TEST(ReleaseTest, ObjectMostlyOverTheTableStaysStable) {
  // The same box with its centre of mass 1 cm inside the edge rests on the
  // part that is over the table.
  auto wc = EmptyWorkcell();
  const Pose X_WT = wc->TcpPose_W();
  wc->SetTable(X_WT.translation().x() + 0.01 - 0.5, 0.0, 1.0, 1.6);
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), X_WT);
  ASSERT_TRUE(wc->GripperGrasp(0.05, 0.1, 40)->held);
  auto r = wc->GripperMove(0.08, 0.1);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->release.stable);
  EXPECT_FALSE(r->release.toppled);
}

TEST(ReleaseTest, ObjectReleasedOntoAnotherObjectRestsOnIt) {
  auto wc = EmptyWorkcell();
  const Pose X_WT = wc->TcpPose_W();
  Pose X_base = Pose::Identity();
  X_base.translation() = Vec3(X_WT.translation().x(), X_WT.translation().y(), 0.05);
  wc->AddObject(BoxModel(Vec3(0.12, 0.12, 0.10)), X_base);  // a 10 cm pedestal
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), X_WT);
  auto g = wc->GripperGrasp(0.05, 0.1, 40);
  ASSERT_TRUE(g.ok() && g->held);
  EXPECT_EQ(g->object, 1);
  auto r = wc->GripperMove(0.08, 0.1);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->release.stable);
  EXPECT_NEAR(r->release.X_WO.translation().z(), 0.125, 0.0015);
}

TEST(ReleaseTest, PlacementOutsideTheZoneIsNotASuccess) {
  auto wc = EmptyWorkcell();
  wc->SetPlacementZone(Vec3(-0.5, -0.8, 0), Vec3(-0.3, 0.8, 0));
  wc->AddObject(BoxModel(Vec3(0.05, 0.05, 0.05)), wc->TcpPose_W());
  ASSERT_TRUE(wc->GripperGrasp(0.05, 0.1, 40)->held);
  auto r = wc->GripperMove(0.08, 0.1);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->release.stable);
  EXPECT_FALSE(r->release.in_zone);
  EXPECT_EQ(wc->metrics().placements_succeeded, 0);
}

}  // namespace
}  // namespace scn::sim
