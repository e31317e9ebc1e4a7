#include "core/planning/cloud_grasps.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/planning/gripper.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

PointCloud GripperCloud(double opening = panda::kMaxOpening) {
  auto g = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), opening);
  return SampleGripperCloud(*g, 1024, 1);
}

double MinZ(const PointCloud& cloud_H, const Pose& X_BH) {
  double z = 1e9;
  for (Eigen::Index i = 0; i < cloud_H.rows(); ++i)
    z = std::min(z, (X_BH * cloud_H.row(i).cast<double>().transpose()).z());
  return z;
}

TEST(CloudGraspsTest, AntipodalPairsOnABoxAboveTheTable) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  const PointCloud gripper = GripperCloud();
  CloudGraspOptions o;
  o.num_candidates = 50;
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 11);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GE(grasps->size(), 20u);
  const double cone = o.friction_cone_deg * M_PI / 180;
  for (const CloudGrasp& g : *grasps) {
    // Opposite side faces: x faces 5 cm apart, y faces 4 cm (the top has no partner).
    EXPECT_TRUE(std::abs(g.width - 0.05) < 0.01 || std::abs(g.width - 0.04) < 0.01) << g.width;
    EXPECT_LE(g.antipodal_angle, cone + 1e-9);
    const Vec3 y = g.X_BH.linear().col(1), z = g.X_BH.linear().col(2);
    EXPECT_NEAR(std::abs(y.dot((g.contact2_B - g.contact1_B).normalized())), 1.0, 1e-9);
    EXPECT_LE(z.z(), 1e-9);  // never from below
    EXPECT_GE(MinZ(gripper, g.X_BH), o.table_z + o.table_clearance);
    EXPECT_GE(MinZ(gripper, g.X_BH_pregrasp), o.table_z + o.table_clearance);
    // The pre-grasp is 0.1 m back along the approach.
    EXPECT_NEAR((g.X_BH.translation() - g.X_BH_pregrasp.translation() - 0.1 * z).norm(), 0, 1e-9);
    // The TCP sits between the contacts, at most the pads' reach behind them.
    const Vec3 tcp = (g.X_BH * Gripper::X_HT()).translation();
    const Vec3 c = 0.5 * (g.contact1_B + g.contact2_B);
    EXPECT_NEAR((c - tcp).dot(z), g.standoff, 1e-9);
    EXPECT_LT(((c - tcp) - g.standoff * z).norm(), 1e-9);
  }
  // Deterministic by seed.
  auto again = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 11);
  ASSERT_EQ(again->size(), grasps->size());
  EXPECT_TRUE(again->front().X_BH.isApprox(grasps->front().X_BH));
}

TEST(CloudGraspsTest, MarksSecondContactsOnTheInferredRows) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  const int64_t n = static_cast<int64_t>(pts.size() / 3);
  CloudGraspOptions o;
  o.num_candidates = 60;
  o.measured_points = n / 2;  // the second half stands for completion's inferred surface
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GE(grasps->size(), 10u);
  auto row_of = [&](const Vec3& p) {
    for (int64_t i = 0; i < n; ++i)
      if (Vec3(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]) == p) return i;
    return int64_t{-1};
  };
  int inferred = 0;
  for (const CloudGrasp& g : *grasps) {
    const int64_t r1 = row_of(g.contact1_B), r2 = row_of(g.contact2_B);
    ASSERT_GE(r1, 0);
    ASSERT_GE(r2, 0);
    EXPECT_LT(r1, o.measured_points);  // the first contact is always measured
    EXPECT_EQ(g.contact2_inferred, r2 >= o.measured_points);
    inferred += g.contact2_inferred;
  }
  EXPECT_GT(inferred, 0);  // both kinds occur, so the flag is not constant
  EXPECT_LT(inferred, static_cast<int>(grasps->size()));
  // Every row measured: no contact is inferred.
  o.measured_points = 0;
  for (const CloudGrasp& g : *SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5))
    EXPECT_FALSE(g.contact2_inferred);
}

TEST(CloudGraspsTest, DropsTableHitsAndOneSidedClouds) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.05, 0.05), 200, 3, &pts, &nrm);
  const PointCloud gripper = GripperCloud();
  CloudGraspOptions o;
  o.num_candidates = 20;
  // A table plane above the object's top: every gripper pose hits it.
  o.table_z = 0.2;
  auto none = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 1);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  // Only the top face: no antipodal pair.
  std::vector<float> top(pts.end() - 600, pts.end()), top_n(nrm.end() - 600, nrm.end());
  o.table_z = 0;
  auto flat = SampleCloudGrasps(top.data(), top_n.data(), 200, gripper, o, 1);
  ASSERT_TRUE(flat.ok());
  EXPECT_TRUE(flat->empty());
  // Normals flipped inward fail the oriented test and pass the unoriented one.
  std::vector<float> inward = nrm;
  for (float& v : inward) v = -v;
  auto oriented = SampleCloudGrasps(pts.data(), inward.data(), pts.size() / 3, gripper, o, 1);
  ASSERT_TRUE(oriented.ok());
  EXPECT_TRUE(oriented->empty());
  o.oriented_normals = false;
  auto unoriented = SampleCloudGrasps(pts.data(), inward.data(), pts.size() / 3, gripper, o, 1);
  ASSERT_TRUE(unoriented.ok());
  EXPECT_FALSE(unoriented->empty());
}

TEST(CloudGraspsTest, PalmNeverInsideTheTarget) {
  // A tall, thin box: a top-down grasp low on its sides would put the palm
  // (from 4.5 cm behind the TCP) inside it.
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.04, 0.04, 0.25), 300, 4, &pts, &nrm);
  CloudGraspOptions o;
  o.num_candidates = 80;
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, GripperCloud(), o, 2);
  ASSERT_TRUE(grasps.ok());
  ASSERT_FALSE(grasps->empty());
  int top_down = 0;
  for (const CloudGrasp& g : *grasps) {
    if (g.X_BH.linear()(2, 2) > -0.9) continue;
    ++top_down;
    EXPECT_GT(0.5 * (g.contact1_B + g.contact2_B).z(), 0.25 - 0.06);
  }
  EXPECT_LT(top_down, static_cast<int>(grasps->size()));
}

TEST(CloudGraspsTest, RejectsBadInput) {
  std::vector<float> pts{0, 0, 0, 0.05f, 0, 0}, nrm{-1, 0, 0, 1, 0, 0};
  const PointCloud gripper = GripperCloud();
  EXPECT_FALSE(SampleCloudGrasps(pts.data(), nrm.data(), 1, gripper, {}, 0).ok());
  EXPECT_FALSE(SampleCloudGrasps(pts.data(), nrm.data(), 2, PointCloud(), {}, 0).ok());
  std::vector<float> zero{0, 0, 0, 1, 0, 0};
  EXPECT_FALSE(SampleCloudGrasps(pts.data(), zero.data(), 2, gripper, {}, 0).ok());
  pts[1] = std::nanf("");
  EXPECT_FALSE(SampleCloudGrasps(pts.data(), nrm.data(), 2, gripper, {}, 0).ok());
  pts[1] = 0;
  CloudGraspOptions o;
  o.max_width = 0.09;  // wider than the opening
  EXPECT_EQ(SampleCloudGrasps(pts.data(), nrm.data(), 2, gripper, o, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::planning
