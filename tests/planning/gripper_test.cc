#include "core/planning/gripper.h"

#include <gtest/gtest.h>

#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"

namespace scn::planning {
namespace {

// Bounds of the left or right finger's vertices in H.
Aabb FingerBounds(const Gripper& g, bool left) {
  const panda::LinkCollisionModel model = panda::LinkCollisionModel::BuiltIn();
  const panda::Link link = left ? panda::Link::kLeftFinger : panda::Link::kRightFinger;
  return ComputeBounds(
      TransformMesh(left ? g.X_HLeftFinger() : g.X_HRightFinger(), model.shape(link).mesh_L));
}

TEST(GripperTest, OpenFingersAreEightCentimetresApart) {
  auto g = Gripper::Create();
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_DOUBLE_EQ(g->opening(), 0.08);
  EXPECT_NEAR(g->X_HLeftFinger().translation().y(), 0.04, 1e-12);
  EXPECT_NEAR(g->X_HRightFinger().translation().y(), -0.04, 1e-12);
  EXPECT_NEAR(g->X_HLeftFinger().translation().z(), panda::kFingerOriginZ, 1e-12);
  // The inner faces of the pads bound the gap between the fingers.
  const Aabb left = FingerBounds(*g, true), right = FingerBounds(*g, false);
  EXPECT_NEAR(left.min.y(), 0.04, 1e-4);
  EXPECT_NEAR(right.max.y(), -0.04, 1e-4);
  EXPECT_NEAR(left.min.y() - right.max.y(), 0.08, 2e-4);
  // Fingertips reach just past the TCP; the palm stays behind it.
  const Aabb b = ComputeBounds(g->mesh_H());
  EXPECT_GT(b.max.z(), panda::kTcpOffset);
  EXPECT_LT(b.max.z(), panda::kTcpOffset + 0.02);
  EXPECT_LT(b.min.z(), 0.0);
  EXPECT_GT(b.extent().y(), 0.08 + 2 * 0.015);  // fingers and hand
  EXPECT_LT(b.extent().y(), 0.30);
  EXPECT_NEAR(Gripper::X_HT().translation().z(), 0.1034, 1e-12);
  EXPECT_TRUE(Gripper::X_HT().linear().isIdentity(1e-12));
  EXPECT_EQ(g->collision()->mesh().num_faces(), g->mesh_H().num_faces());
}

TEST(GripperTest, ClosedFingersTouch) {
  auto g = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.0);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_NEAR(FingerBounds(*g, true).min.y() - FingerBounds(*g, false).max.y(), 0.0, 2e-4);
}

TEST(GripperTest, RejectsBadOpening) {
  EXPECT_EQ(Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.09).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Gripper::Create(panda::LinkCollisionModel::BuiltIn(), -0.01).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(GripperTest, CloudIsSeededAndLeavesTheGapEmpty) {
  auto g = Gripper::Create();
  ASSERT_TRUE(g.ok()) << g.status();
  const PointCloud a = SampleGripperCloud(*g, 2048, 7);
  const PointCloud b = SampleGripperCloud(*g, 2048, 7);
  const PointCloud c = SampleGripperCloud(*g, 2048, 8);
  ASSERT_EQ(a.rows(), 2048);
  EXPECT_TRUE(a.isApprox(b));
  EXPECT_FALSE(a.isApprox(c));
  EXPECT_EQ(SampleGripperCloud(*g, 0, 7).rows(), 0);
  const Aabb bounds = ComputeBounds(g->mesh_H());
  int between_pads = 0, buried = 0;
  const panda::LinkCollisionModel model = panda::LinkCollisionModel::BuiltIn();
  const panda::LinkShape& hand = model.shape(panda::Link::kHand);
  for (int64_t i = 0; i < a.rows(); ++i) {
    const Vec3 p = a.row(i).transpose().cast<double>();
    EXPECT_TRUE(
        Aabb({bounds.min - Vec3::Constant(1e-6), bounds.max + Vec3::Constant(1e-6)}).Contains(p));
    if (std::abs(p.y()) < 0.0399 && p.z() > 0.09) ++between_pads;
    if (hand.PrimitiveSignedDistance(p) < -2e-3) ++buried;
  }
  EXPECT_EQ(between_pads, 0);
  EXPECT_EQ(buried, 0);  // only the outer surface of the overlapping capsules
}

// The padded cloud is drawn like the exact one and moved pad_m out: every
// point is outside, and nearly every one about pad_m from the gripper's
// primitives (nearer where a grown face passes another part's edge).
TEST(GripperTest, PaddedCloudLiesThePadOutside) {
  auto g = Gripper::Create();
  ASSERT_TRUE(g.ok()) << g.status();
  const double pad = 0.004;
  const PointCloud padded = SampleGripperCloud(*g, 2048, 7, pad);
  ASSERT_EQ(padded.rows(), 2048);
  EXPECT_TRUE(padded.isApprox(SampleGripperCloud(*g, 2048, 7, pad)));
  const panda::LinkCollisionModel model = panda::LinkCollisionModel::BuiltIn();
  const Pose X_LH = g->X_HLeftFinger().inverse(), X_RH = g->X_HRightFinger().inverse();
  auto distance = [&](const Vec3& p_H) {
    return std::min({model.shape(panda::Link::kHand).PrimitiveSignedDistance(p_H),
                     model.shape(panda::Link::kLeftFinger).PrimitiveSignedDistance(X_LH * p_H),
                     model.shape(panda::Link::kRightFinger).PrimitiveSignedDistance(X_RH * p_H)});
  };
  int at_pad = 0;
  for (int64_t i = 0; i < padded.rows(); ++i) {
    const Vec3 q = padded.row(i).transpose().cast<double>();
    const double d = distance(q);
    EXPECT_GT(d, 0) << "row " << i << " moved into the gripper";
    EXPECT_LT(d, pad + 1e-4);
    // The triangulated capsules lie inside the true ones by up to a
    // millimetre.
    if (d > pad - 1e-3) ++at_pad;
  }
  EXPECT_GT(at_pad, 0.95 * padded.rows());
}

}  // namespace
}  // namespace scn::planning
