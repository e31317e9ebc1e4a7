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

TEST(GraspSamplerTest, BoxGraspsAreAntipodalAndStraddleTheBox) {
  const std::vector<Grasp> grasps = BoxGrasps(200, 3);
  ASSERT_EQ(grasps.size(), 200u);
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
    // The TCP sits between the contacts, inside the box.
    const Vec3 tcp = g.X_OH * Gripper::X_HT().translation();
    EXPECT_TRUE(tcp.isApprox(0.5 * (g.contact1_O + g.contact2_O), 1e-9));
    EXPECT_LT(BoxNorm(tcp), kSide / 2 + 1e-9);
    // The open pads (at hand y = +-0.04 level with the TCP) lie on either
    // side of the box along the closing axis.
    const Vec3 left = g.X_OH * Vec3(0, 0.04, panda::kTcpOffset);
    const Vec3 right = g.X_OH * Vec3(0, -0.04, panda::kTcpOffset);
    EXPECT_GT(left.dot(y), kSide / 2);
    EXPECT_LT(right.dot(y), -kSide / 2);
  }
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
}

// A grasp whose palm stays clear of the box: every box corner lies beyond
// the hand body (hand z > 8 cm).
bool PalmClear(const Grasp& g) {
  const TriangleMesh box = MakeBoxMesh(Vec3::Constant(kSide));
  const Pose X_HO = g.X_OH.inverse();
  for (int64_t i = 0; i < box.num_vertices(); ++i) {
    if ((X_HO * box.vertices.row(i).transpose()).z() < 0.08) return false;
  }
  return true;
}

TEST(GraspLabelTest, OpenGripperFitsAroundTheBoxClosedOneCollides) {
  auto open = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.08);
  auto narrow = Gripper::Create(panda::LinkCollisionModel::BuiltIn(), 0.02);
  ASSERT_TRUE(open.ok() && narrow.ok());
  CollisionScene scene;  // the box alone
  scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3::Constant(kSide))), Pose::Identity());
  int checked = 0;
  for (const Grasp& g : BoxGrasps(1000, 21)) {
    if (!PalmClear(g)) continue;
    ++checked;
    EXPECT_FALSE(scene.Collides(*open->collision(), g.X_OH));
    EXPECT_TRUE(scene.Collides(*narrow->collision(), g.X_OH));
  }
  EXPECT_GT(checked, 5);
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
