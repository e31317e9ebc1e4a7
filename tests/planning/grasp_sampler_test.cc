#include "core/planning/grasp_sampler.h"

#include <gtest/gtest.h>

#include "core/geometry/pose.h"
#include "core/planning/gripper.h"
#include "core/world/collision.h"
#include "core/world/shapes.h"

namespace scn::planning {
namespace {

constexpr double kSide = 0.04;

std::vector<Grasp> BoxGrasps(int n, uint64_t seed) {
  AntipodalSamplerOptions o;
  o.num_grasps = n;
  auto grasps = SampleAntipodalGrasps(MakeBoxMesh(Vec3::Constant(kSide)), o, seed);
  EXPECT_TRUE(grasps.ok()) << grasps.status();
  return grasps.ok() ? *grasps : std::vector<Grasp>();
}

// Largest |coordinate| of p: on the box's surface it is half the side.
double BoxNorm(const Vec3& p) { return p.cwiseAbs().maxCoeff(); }

// The box alone, for object-only collision checks.
CollisionScene BoxAlone(const Pose& X_WO = Pose::Identity()) {
  CollisionScene scene;
  scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3::Constant(kSide))), X_WO);
  return scene;
}

TEST(GraspSamplerTest, BoxGraspsAreAntipodalAndStraddleTheBox) {
  const std::vector<Grasp> grasps = BoxGrasps(200, 3);
  ASSERT_EQ(grasps.size(), 200u);
  int backed_off = 0;
  for (const Grasp& g : grasps) {
    EXPECT_NEAR(g.width, kSide, 1e-9);
    EXPECT_NEAR(BoxNorm(g.contact1_O), kSide / 2, 1e-9);
    EXPECT_NEAR(BoxNorm(g.contact2_O), kSide / 2, 1e-9);
    const Mat3 R = g.X_OH.linear();
    EXPECT_TRUE((R.transpose() * R).isIdentity(1e-9));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
    // Fingers close along a face normal of the box.
    const Vec3 y = R.col(1);
    EXPECT_NEAR(y.cwiseAbs().maxCoeff(), 1.0, 1e-9);
    EXPECT_NEAR(y.dot((g.contact2_O - g.contact1_O).normalized()), 1.0, 1e-9);
    // The TCP sits `standoff` behind the contacts' midpoint along the
    // approach, and the midpoint stays between the pads.
    EXPECT_GE(g.standoff, 0.0);
    EXPECT_LE(g.standoff, kPadReach + 1e-12);
    backed_off += g.standoff > 0.0 ? 1 : 0;
    const Vec3 center = 0.5 * (g.contact1_O + g.contact2_O);
    const Vec3 tcp = g.X_OH * Gripper::X_HT().translation();
    EXPECT_TRUE(tcp.isApprox(center - g.standoff * R.col(2), 1e-9));
    const Vec3 center_H = g.X_OH.inverse() * center;
    EXPECT_NEAR(center_H.head<2>().norm(), 0.0, 1e-9);
    EXPECT_GE(center_H.z(), panda::kTcpOffset - 1e-9);
    EXPECT_LE(center_H.z(), panda::kTcpOffset + kPadReach + 1e-9);
    // The open pads (at hand y = +-0.04 level with the contacts) lie on
    // either side of the box along the closing axis.
    const Vec3 left = g.X_OH * Vec3(0, 0.04, center_H.z());
    const Vec3 right = g.X_OH * Vec3(0, -0.04, center_H.z());
    EXPECT_GT(left.dot(y), kSide / 2);
    EXPECT_LT(right.dot(y), -kSide / 2);
  }
  // Contacts far from the box's centre put the palm into it at standoff 0.
  EXPECT_GT(backed_off, 0);
  EXPECT_LT(backed_off, 200);
}

TEST(GraspSamplerTest, GraspsAreFreeOfTheObjectAndTheFirstFreeStandoff) {
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok()) << gripper.status();
  const CollisionScene box = BoxAlone();
  AntipodalSamplerOptions o;
  for (const Grasp& g : BoxGrasps(200, 9)) {
    EXPECT_FALSE(box.Collides(*gripper->collision(), g.X_OH));
    // Every smaller standoff at the same approach collides.
    for (double d = 0; d < g.standoff - 1e-9; d += o.standoff_step) {
      EXPECT_TRUE(box.Collides(*gripper->collision(), PreGraspPose(g.X_OH, d - g.standoff)))
          << "standoff " << d << " of " << g.standoff;
    }
  }
}

TEST(GraspSamplerTest, ProceduralObjectGraspsAreFreeOfTheObject) {
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok()) << gripper.status();
  for (ShapeCategory c : {ShapeCategory::kMug, ShapeCategory::kBowl, ShapeCategory::kCylinder}) {
    Rng rng(17 + static_cast<int>(c));
    const TriangleMesh mesh = GenerateShapeMesh(c, rng);
    AntipodalSamplerOptions o;
    o.num_grasps = 20;
    auto grasps = SampleAntipodalGrasps(mesh, *gripper, o, 4);
    ASSERT_TRUE(grasps.ok()) << grasps.status();
    CollisionScene alone;
    alone.AddObject(CollisionMesh::Create(mesh), Pose::Identity());
    for (const Grasp& g : *grasps) {
      EXPECT_FALSE(alone.Collides(*gripper->collision(), g.X_OH)) << CategoryName(c);
      EXPECT_LT(g.width, gripper->opening());
    }
  }
}

TEST(GraspSamplerTest, SeveralApproachesPerContactPair) {
  AntipodalSamplerOptions o;
  o.num_grasps = 60;
  o.approach_angles = 8;
  o.approaches_per_contact = 3;
  auto grasps = SampleAntipodalGrasps(MakeBoxMesh(Vec3::Constant(kSide)), o, 2);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  ASSERT_EQ(grasps->size(), 60u);
  int shared = 0;
  for (size_t i = 1; i < grasps->size(); ++i) {
    const Grasp &a = (*grasps)[i - 1], &b = (*grasps)[i];
    if (!a.contact1_O.isApprox(b.contact1_O, 0.0)) continue;
    ++shared;
    // Same contacts and closing axis, another approach angle.
    EXPECT_TRUE(a.X_OH.linear().col(1).isApprox(b.X_OH.linear().col(1), 1e-12));
    EXPECT_LT(a.X_OH.linear().col(2).dot(b.X_OH.linear().col(2)), std::cos(M_PI / 8));
  }
  EXPECT_GE(shared, 30);  // 3 from each pair (the 4 cm cube is free at most angles)
}

TEST(GraspSamplerTest, ANarrowGripperCannotHoldAWideBox) {
  // Opened to 3 cm, no pad pair straddles the 4 cm cube.
  auto narrow = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.03);
  ASSERT_TRUE(narrow.ok());
  AntipodalSamplerOptions o;
  o.num_grasps = 10;
  auto grasps = SampleAntipodalGrasps(MakeBoxMesh(Vec3::Constant(kSide)), *narrow, o, 1);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  EXPECT_TRUE(grasps->empty());
}

TEST(GraspSamplerTest, SeededAndDeterministic) {
  const std::vector<Grasp> a = BoxGrasps(20, 11), b = BoxGrasps(20, 11), c = BoxGrasps(20, 12);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].X_OH.isApprox(b[i].X_OH, 0.0));
  }
  EXPECT_FALSE(a[0].X_OH.isApprox(c[0].X_OH, 1e-6));
}

TEST(GraspSamplerTest, TooWideObjectsGiveNoGrasps) {
  AntipodalSamplerOptions o;
  o.num_grasps = 10;
  auto grasps = SampleAntipodalGrasps(MakeBoxMesh(Vec3::Constant(0.1)), o, 1);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  EXPECT_TRUE(grasps->empty());
}

TEST(GraspSamplerTest, FrictionConeRejectsSlantedContacts) {
  // A wedge-like cylinder: a cone frustum's sides are 30 degrees off the
  // axis, so grasps across it need a cone of more than 30 degrees.
  const TriangleMesh frustum = RevolveProfile({{0, 0}, {0.03, 0}, {0.0127, 0.03}, {0, 0.03}}, 48);
  AntipodalSamplerOptions narrow;
  narrow.num_grasps = 50;
  narrow.friction_cone_deg = 15;
  auto grasps = SampleAntipodalGrasps(frustum, narrow, 5);
  ASSERT_TRUE(grasps.ok()) << grasps.status();
  EXPECT_FALSE(grasps->empty());
  for (const Grasp& g : *grasps) {
    // Only top-to-bottom grasps (along z) pass a 15 degree cone.
    EXPECT_GT(std::abs(g.X_OH.linear().col(1).z()), std::cos(15.5 * M_PI / 180));
  }
}

TEST(GraspSamplerTest, RejectsBadOptions) {
  const TriangleMesh box = MakeBoxMesh(Vec3::Constant(kSide));
  AntipodalSamplerOptions o;
  o.friction_cone_deg = 90;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.max_width = 0;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SampleAntipodalGrasps(TriangleMesh(), {}, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  o = {};
  o.approach_angles = 0;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.approaches_per_contact = o.approach_angles + 1;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.standoff_step = 0;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.max_standoff = -0.001;
  EXPECT_EQ(SampleAntipodalGrasps(box, o, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(GraspSamplerTest, PadReachIsTheGraspPadsEnd) {
  // The pad box ends 9.5 mm past the TCP and the gripper's tip is there.
  EXPECT_NEAR(kPadReach, 0.0095, 1e-4);
  auto g = Gripper::Create();
  ASSERT_TRUE(g.ok());
  double tip = -1;
  for (int64_t i = 0; i < g->mesh_H().num_vertices(); ++i) {
    tip = std::max(tip, g->mesh_H().vertices(i, 2));
  }
  EXPECT_NEAR(tip, panda::kTcpOffset + kPadReach, 1e-6);
}

TEST(GraspLabelTest, OpenGripperFitsAroundTheBoxClosedOneCollides) {
  auto narrow = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.02);
  ASSERT_TRUE(narrow.ok());
  const CollisionScene box = BoxAlone();
  int checked = 0;
  for (const Grasp& g : BoxGrasps(300, 21)) {
    ++checked;
    // Free for the open gripper (the sampler's check); the closed fingers
    // would be inside the box.
    EXPECT_TRUE(box.Collides(*narrow->collision(), g.X_OH));
  }
  EXPECT_EQ(checked, 300);
}

TEST(GraspLabelTest, GraspOnABoxOnATableIsFreeOfTheBoxAtItsStandoff) {
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok());
  Pose X_WO = Pose::Identity();
  X_WO.translation() = Vec3(0.1, -0.2, kSide / 2);  // resting on the table
  X_WO.linear() = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  const CollisionScene box = BoxAlone(X_WO);
  CollisionScene table;
  table.SetTable(1.0, 1.6);
  CollisionScene both = BoxAlone(X_WO);
  both.SetTable(1.0, 1.6);
  int from_above = 0, free_in_scene = 0;
  for (const Grasp& g : BoxGrasps(1000, 8)) {
    const Pose X_WH = X_WO * g.X_OH;
    EXPECT_FALSE(box.Collides(*gripper->collision(), X_WH));
    // In the scene only the table can collide.
    EXPECT_EQ(both.Collides(*gripper->collision(), X_WH),
              table.Collides(*gripper->collision(), X_WH));
    // Top-down grasps whose contacts sit higher than the pads reach past
    // them: the fingertips clear the table, so the grasp is free in the
    // scene and so is its pre-grasp.
    const double center_z = (X_WO * (0.5 * (g.contact1_O + g.contact2_O))).z();
    // (Up to 18 degrees off vertical the pad corners dip up to 5 mm more.)
    if (X_WH.linear().col(2).z() > -0.95 || center_z < kPadReach + 6e-3) continue;
    ++from_above;
    free_in_scene += both.Collides(*gripper->collision(), X_WH) ? 0 : 1;
    EXPECT_FALSE(both.Collides(*gripper->collision(), PreGraspPose(X_WH, 0.05)));
  }
  EXPECT_GT(from_above, 10);
  EXPECT_EQ(free_in_scene, from_above);
}

TEST(GraspLabelTest, PreGraspAboveABoxOnATableIsFree) {
  auto gripper = Gripper::Create();
  ASSERT_TRUE(gripper.ok());
  CollisionScene scene;
  scene.SetTable(1.0, 1.6);
  Pose X_WO = Pose::Identity();
  X_WO.translation() = Vec3(0.1, -0.2, kSide / 2);  // resting on the table
  scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3::Constant(kSide))), X_WO);
  int checked = 0, grasp_free = 0;
  for (const Grasp& g : BoxGrasps(400, 4)) {
    const Pose X_WH = X_WO * g.X_OH;
    const Vec3 tcp_W = X_WH * Gripper::X_HT().translation();
    // Top-down grasps with the TCP in the box's upper half.
    if (X_WH.linear().col(2).z() > -0.95 || tcp_W.z() < kSide / 2) continue;
    ++checked;
    EXPECT_FALSE(scene.Collides(*gripper->collision(), PreGraspPose(X_WH, 0.05)));
    grasp_free += scene.Collides(*gripper->collision(), X_WH) ? 0 : 1;
  }
  EXPECT_GT(checked, 3);
  EXPECT_GT(grasp_free, 0);
}

TEST(GraspPoseTest, FramesAndPreGrasp) {
  const Pose X = GraspPose(Vec3(0.1, 0.2, 0.3), Vec3(2, 0, 0), Vec3(0.5, 0, -1));
  EXPECT_TRUE(X.linear().col(1).isApprox(Vec3::UnitX()));
  EXPECT_TRUE(X.linear().col(2).isApprox(-Vec3::UnitZ()));
  EXPECT_TRUE((X * Vec3(0, 0, panda::kTcpOffset)).isApprox(Vec3(0.1, 0.2, 0.3)));
  const Pose P = PreGraspPose(X, 0.05);
  EXPECT_TRUE(P.linear().isApprox(X.linear()));
  EXPECT_TRUE(P.translation().isApprox(X.translation() + Vec3(0, 0, 0.05)));
}

}  // namespace
}  // namespace scn::planning
