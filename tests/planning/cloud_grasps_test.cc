#include "core/planning/cloud_grasps.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/random.h"
#include "core/planning/gripper.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

PointCloud GripperCloud(double opening = panda::kMaxOpening) {
  auto g = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), opening);
  return SampleGripperCloud(*g, 1024, 1);
}

// The row of `points` (n x 3 flat) equal to p, or -1.
int64_t RowOf(const std::vector<float>& points, const Vec3& p) {
  for (size_t i = 0; i + 2 < points.size(); i += 3)
    if (Vec3(points[i], points[i + 1], points[i + 2]) == p) return static_cast<int64_t>(i / 3);
  return -1;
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
  o.predict_pad_contacts = true;
  o.touch_tolerance = 0;  // the angle of the touched points alone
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
  // With a touch tolerance the same grasps come back, ranked by the worst
  // normal near the touches: pads at the box's top edge meet the top face
  // within 3 mm (an angle near 90 degrees; so do pads across a vertical
  // edge), pads on the middle of a face do not.
  o.touch_tolerance = 0.003;
  auto ranked = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 11);
  ASSERT_EQ(ranked->size(), grasps->size());
  int at_edge = 0, flat = 0;
  for (size_t i = 0; i < grasps->size(); ++i) {
    const CloudGrasp& g = (*ranked)[i];
    EXPECT_TRUE(g.X_BH.isApprox((*grasps)[i].X_BH));
    EXPECT_GE(g.antipodal_angle, (*grasps)[i].antipodal_angle - 1e-12);
    flat += g.antipodal_angle <= cone;
    // A top-down pad reaches 9 mm above the TCP: within 3 mm of the top.
    const Vec3 tcp = (g.X_BH * Gripper::X_HT()).translation();
    if (g.X_BH.linear()(2, 2) < -0.99 && tcp.z() > 0.06 - 0.009) {
      ++at_edge;
      EXPECT_GT(g.antipodal_angle, 1.0) << tcp.z();
    }
  }
  EXPECT_GT(at_edge, 0);
  EXPECT_GT(flat, 0);
}

TEST(CloudGraspsTest, MarksSecondContactsOnTheInferredRows) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  const int64_t n = static_cast<int64_t>(pts.size() / 3);
  CloudGraspOptions o;
  o.num_candidates = 60;
  o.predict_pad_contacts = true;
  o.measured_points = n / 2;  // the second half stands for completion's inferred surface
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_GE(grasps->size(), 10u);
  auto row_of = [&](const Vec3& p) { return RowOf(pts, p); };
  int inferred = 0;
  for (const CloudGrasp& g : *grasps) {
    const int64_t r1 = row_of(g.contact1_B), r2 = row_of(g.contact2_B);
    const int64_t t1 = row_of(g.touch1_B), t2 = row_of(g.touch2_B);
    ASSERT_GE(r1, 0);
    ASSERT_GE(r2, 0);
    ASSERT_GE(t1, 0);
    ASSERT_GE(t2, 0);
    EXPECT_LT(r1, o.measured_points);  // the first sampled contact is always measured
    EXPECT_TRUE(t1 < o.measured_points || t2 < o.measured_points);  // so is one touch
    EXPECT_EQ(g.inferred_contact, t1 >= o.measured_points || t2 >= o.measured_points);
    inferred += g.inferred_contact;
  }
  EXPECT_GT(inferred, 0);  // both kinds occur, so the flag is not constant
  EXPECT_LT(inferred, static_cast<int>(grasps->size()));
  // Without the pads' prediction the flag is the sampled second contact's.
  o.predict_pad_contacts = false;
  // (Named results: a range-for over *SampleCloudGrasps(...) would iterate
  // a vector inside a destroyed temporary.)
  auto sampled = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5);
  ASSERT_TRUE(sampled.ok()) << sampled.status();
  for (const CloudGrasp& g : *sampled)
    EXPECT_EQ(g.inferred_contact, row_of(g.contact2_B) >= o.measured_points);
  // Every row measured: no contact is inferred.
  o.measured_points = 0;
  o.predict_pad_contacts = true;
  auto all_measured = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5);
  ASSERT_TRUE(all_measured.ok()) << all_measured.status();
  for (const CloudGrasp& g : *all_measured) EXPECT_FALSE(g.inferred_contact);
}

// With an inferred far contact the hand shifts toward it: the measured
// contact's pad keeps only measured_side_clearance; measured pairs stay
// centred.
TEST(CloudGraspsTest, TheGuessedSideGetsTheSpareOpening) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  const int64_t n = static_cast<int64_t>(pts.size() / 3);
  CloudGraspOptions o;
  o.num_candidates = 60;
  o.measured_points = n / 2;
  o.measured_side_clearance = 0.005;
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  int shifted = 0, centred = 0;
  for (const CloudGrasp& g : *grasps) {
    const Vec3 y = g.X_BH.linear().col(1);
    const Vec3 tcp = (g.X_BH * Gripper::X_HT()).translation();
    const double to_p1 = (tcp - g.contact1_B).dot(y);  // the measured pad's side
    if (g.inferred_contact) {
      ++shifted;
      // The spare opening, or as far as keeps the centre 5 mm inside p2.
      EXPECT_NEAR(to_p1, std::min(o.opening / 2 - 0.005, g.width - 0.005), 1e-9);
      EXPECT_LE(to_p1, g.width - 0.005 + 1e-9);
    } else {
      ++centred;
      EXPECT_NEAR(to_p1, 0.5 * g.width, 1e-9);
    }
  }
  EXPECT_GT(shifted, 0);
  EXPECT_GT(centred, 0);
  o.measured_side_clearance = o.opening / 2;
  EXPECT_FALSE(SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 5).ok());
}

// A box whose x faces carry a bevelled lip near the top (6 mm proud, its
// normals 60 degrees off the face's): a pad around the lip meets it before
// the sampled point on the face below, and a grasp there would slip.
TEST(CloudGraspsTest, PadsAreJudgedWhereTheyFirstTouch) {
  std::vector<float> pts, nrm;
  const Vec3 size(0.05, 0.04, 0.06);
  testing::BoxCloud(0.5, 0.1, 0.0, size, 300, 7, &pts, &nrm);
  const int64_t n_box = static_cast<int64_t>(pts.size() / 3);
  Rng rng(3);
  const double top = size.z(), lip = 0.008;
  for (int i = 0; i < 400; ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    const Vec3 p(0.5 + sign * (size.x() / 2 + 0.006), 0.1 + rng.Uniform(-0.02, 0.02),
                 top - rng.Uniform(0, lip));
    const Vec3 nr(sign * std::cos(M_PI / 3), 0, std::sin(M_PI / 3));
    for (int k = 0; k < 3; ++k) {
      pts.push_back(static_cast<float>(p[k]));
      nrm.push_back(static_cast<float>(nr[k]));
    }
  }
  const int64_t n = static_cast<int64_t>(pts.size() / 3);
  auto row_of = [&](const Vec3& p) { return RowOf(pts, p); };
  CloudGraspOptions o;
  o.num_candidates = 150;
  const double cone = o.friction_cone_deg * M_PI / 180;
  // Without the prediction some grasps across x put a pad on the lip.
  o.predict_pad_contacts = false;
  auto sampled = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 9);
  ASSERT_TRUE(sampled.ok()) << sampled.status();
  int below_lip = 0;
  for (const CloudGrasp& g : *sampled) {
    const Vec3 y = g.X_BH.linear().col(1);
    // The left pad (touch1) closes from +y onto the second contact.
    EXPECT_GT((g.touch1_B - g.touch2_B).dot(y), 0);
    EXPECT_EQ(g.touch1_B, g.contact2_B);
    const double z = 0.5 * (g.contact1_B + g.contact2_B).z();
    below_lip += std::abs(y.x()) > 0.9 && z > top - lip - 0.009 && z < top - lip;
  }
  EXPECT_GT(below_lip, 0);
  // With it, every touch is a box face point facing its finger.
  o.predict_pad_contacts = true;
  auto judged = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 9);
  ASSERT_TRUE(judged.ok()) << judged.status();
  ASSERT_GE(judged->size(), 20u);
  for (const CloudGrasp& g : *judged) {
    const int64_t t1 = row_of(g.touch1_B), t2 = row_of(g.touch2_B);
    ASSERT_GE(t1, 0);
    ASSERT_GE(t2, 0);
    EXPECT_LT(t1, n_box) << "the left pad meets the lip";
    EXPECT_LT(t2, n_box) << "the right pad meets the lip";
    const Vec3 y = g.X_BH.linear().col(1);
    const Vec3 n1(nrm[3 * t1], nrm[3 * t1 + 1], nrm[3 * t1 + 2]);
    const Vec3 n2(nrm[3 * t2], nrm[3 * t2 + 1], nrm[3 * t2 + 2]);
    EXPECT_LE(std::acos(std::clamp(n1.dot(y), -1.0, 1.0)), cone + 1e-6);
    EXPECT_LE(std::acos(std::clamp(-n2.dot(y), -1.0, 1.0)), cone + 1e-6);
    // The width is the touched points' distance along the closing axis
    // (less a finger part's setback when a part above the pad touches).
    const double apart = (g.touch1_B - g.touch2_B).dot(y);
    EXPECT_LE(g.width, apart + 1e-4);
    EXPECT_GE(g.width, apart - 0.013);
  }
}

// A box with a tall post of the same object 16 cm away along +x: side
// grasps from +x have the post behind the hand at the grasp (outside the
// gripper's boxes) but sweep through it on the way in from the pre-grasp.
TEST(CloudGraspsTest, TheApproachSweepKeepsTheTargetOutOfTheHand) {
  std::vector<float> pts, nrm, post, post_n;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.04, 0.04, 0.12), 200, 2, &pts, &nrm);
  testing::BoxCloud(0.66, 0.0, 0.0, Vec3(0.01, 0.01, 0.25), 100, 3, &post, &post_n);
  pts.insert(pts.end(), post.begin(), post.end());
  nrm.insert(nrm.end(), post_n.begin(), post_n.end());
  const int64_t n = static_cast<int64_t>(pts.size() / 3);
  CloudGraspOptions o;
  o.num_candidates = 200;
  o.max_width = 0.05;  // never the post and the box together
  o.max_approach_elevation_deg = 0;
  auto from_post_side = [](const CloudGrasp& g) {
    const Vec3 z = g.X_BH.linear().col(2);  // the approach
    return z.x() < -0.8 && g.contact1_B.x() < 0.55;
  };
  o.sweep_target = false;
  auto unswept = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 4);
  ASSERT_TRUE(unswept.ok()) << unswept.status();
  int through_post = 0;
  for (const CloudGrasp& g : *unswept) through_post += from_post_side(g);
  EXPECT_GT(through_post, 0);
  o.sweep_target = true;
  auto swept = SampleCloudGrasps(pts.data(), nrm.data(), n, GripperCloud(), o, 4);
  ASSERT_TRUE(swept.ok()) << swept.status();
  EXPECT_FALSE(swept->empty());
  for (const CloudGrasp& g : *swept) EXPECT_FALSE(from_post_side(g));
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

// A thin neighbour as tall as the target stands 5 mm beside its +y face,
// clear of the open fingers: a finger closing along y from the full
// opening meets the neighbour first, so with the scene given no candidate
// closes along y; along x the neighbour is outside the fingers' footprints
// and candidates stay.
TEST(CloudGraspsTest, TheClosingFingersMeetNoNeighbourFirst) {
  std::vector<float> pts, nrm, wall, wall_nrm;
  testing::BoxCloud(0.5, 0.0, 0.0, Vec3(0.05, 0.04, 0.08), 200, 3, &pts, &nrm);
  testing::BoxCloud(0.5, 0.029, 0.0, Vec3(0.05, 0.008, 0.08), 200, 4, &wall, &wall_nrm);
  const PointCloud gripper = GripperCloud();
  CloudGraspOptions o;
  o.num_candidates = 60;
  const ScenePoints scene{wall.data(), static_cast<int64_t>(wall.size() / 3)};
  auto along_y = [](const std::vector<CloudGrasp>& grasps) {
    int n = 0;
    for (const CloudGrasp& g : grasps) n += std::abs(g.X_BH.linear().col(1).y()) > 0.9;
    return n;
  };
  for (const bool clear : {false, true}) {
    SCOPED_TRACE(clear);
    o.closing_clear_of_scene = clear;
    CloudGraspStats stats;
    auto grasps =
        SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 11, &stats, &scene);
    ASSERT_TRUE(grasps.ok()) << grasps.status();
    ASSERT_GE(grasps->size(), 10u);
    if (clear) {
      EXPECT_EQ(along_y(*grasps), 0);
      EXPECT_GT(stats.closes_on_scene, 0);
    } else {
      EXPECT_GT(along_y(*grasps), 0);
      EXPECT_EQ(stats.closes_on_scene, 0);
    }
  }
  wall[4] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(
      SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, gripper, o, 11, nullptr, &scene)
          .status()
          .code(),
      absl::StatusCode::kInvalidArgument);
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

// The stats say where the tries went: on a box taller than the pads'
// reach most first contacts find a partner; on one lower than that every
// first contact is too low for any pad.
TEST(CloudGraspsTest, TheStatsSayWhereTheTriesWent) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  CloudGraspOptions o;
  o.num_candidates = 20;
  CloudGraspStats stats;
  auto grasps =
      SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, GripperCloud(), o, 4, &stats);
  ASSERT_TRUE(grasps.ok());
  EXPECT_EQ(static_cast<int>(grasps->size()), o.num_candidates);
  EXPECT_EQ(stats.first_contacts, stats.too_low + stats.no_partner + stats.pairs);
  EXPECT_GT(stats.pairs, 0);
  EXPECT_GE(stats.approaches, stats.from_below + stats.below_table + stats.into_target);
  EXPECT_GT(stats.from_below, 0);  // half the approach circle points up
  std::vector<float> flat_pts, flat_nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.008), 200, 3, &flat_pts, &flat_nrm);
  CloudGraspStats flat;
  auto none = SampleCloudGrasps(flat_pts.data(), flat_nrm.data(), flat_pts.size() / 3,
                                GripperCloud(), o, 4, &flat);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_GT(flat.first_contacts, 0);
  EXPECT_EQ(flat.too_low, flat.first_contacts);
  EXPECT_EQ(flat.pairs, 0);
}

// With downward_first the approach circle starts at the most downward
// approach: a box's side faces give near-level closing axes, and the first
// approach (the one kept per pair here) points down as far as it can.
TEST(CloudGraspsTest, DownwardFirstStartsTheApproachesStraightDown) {
  std::vector<float> pts, nrm;
  testing::BoxCloud(0.5, 0.1, 0.0, Vec3(0.05, 0.04, 0.06), 200, 3, &pts, &nrm);
  CloudGraspOptions o;
  o.num_candidates = 30;
  o.approaches_per_pair = 1;
  o.downward_first = true;
  auto grasps = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, GripperCloud(), o, 4);
  ASSERT_TRUE(grasps.ok());
  ASSERT_FALSE(grasps->empty());
  // The approaches lie a multiple of 45 degrees from the most downward one
  // about the closing axis y (-z projected off y), and most are that one
  // (the others: the target's points were in the hand there).
  int downward = 0;
  for (const CloudGrasp& g : *grasps) {
    const Vec3 y = g.X_BH.linear().col(1), z = g.X_BH.linear().col(2);
    const Vec3 down = (-Vec3::UnitZ() + y.z() * y).normalized();
    const double steps = std::acos(std::clamp(z.dot(down), -1.0, 1.0)) / (M_PI / 4);
    EXPECT_NEAR(steps, std::round(steps), 1e-6);
    downward += std::round(steps) == 0;
  }
  EXPECT_GE(downward, 0.8 * grasps->size());
  // Without it the approaches start at a random angle: some are tilted.
  o.downward_first = false;
  auto random = SampleCloudGrasps(pts.data(), nrm.data(), pts.size() / 3, GripperCloud(), o, 4);
  ASSERT_TRUE(random.ok());
  int tilted = 0;
  for (const CloudGrasp& g : *random) tilted += g.X_BH.linear().col(2).z() > -0.999;
  EXPECT_GT(tilted, 0);
}

}  // namespace
}  // namespace scn::planning
