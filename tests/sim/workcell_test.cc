// Workcell scenes, sensing and robot geometry.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/sim/test_scenes.h"

namespace scn::sim {
namespace {

TEST(WorkcellTest, SeededSceneIsReachableDeterministicAndFreeAtStart) {
  auto a = Workcell::Create({});
  auto b = Workcell::Create({});
  ASSERT_TRUE(a.ok() && b.ok());
  SceneSpec spec;
  spec.seed = 7;
  spec.num_objects = 6;
  ASSERT_TRUE((*a)->Reset(spec).ok());
  ASSERT_TRUE((*b)->Reset(spec).ok());
  const auto oa = (*a)->Objects(), ob = (*b)->Objects();
  ASSERT_EQ(oa.size(), ob.size());
  ASSERT_GE(oa.size(), 3u);
  const SceneVolume region = Workcell::ReachableRegion();
  for (size_t i = 0; i < oa.size(); ++i) {
    EXPECT_EQ(oa[i].name, ob[i].name);
    EXPECT_TRUE(oa[i].X_WO.isApprox(ob[i].X_WO));
    const Vec3 p = oa[i].X_WO.translation();
    EXPECT_GE(p.x(), region.lower.x());
    EXPECT_LE(p.x(), region.upper.x());
    EXPECT_LE((p - (*a)->X_WB().translation()).head<2>().norm(), 0.8);
  }
  EXPECT_TRUE((*a)->CurrentContacts().empty());
}

TEST(WorkcellTest, BadSceneSpecIsRejectedAndChangesNothing) {
  auto wc = Workcell::Create({});
  ASSERT_TRUE(wc.ok());
  SceneSpec spec;
  spec.seed = 3;
  spec.num_objects = 4;
  ASSERT_TRUE((*wc)->Reset(spec).ok());
  const auto before = (*wc)->Objects();
  SceneSpec bad = spec;
  bad.categories = {"spaceship"};
  EXPECT_EQ((*wc)->Reset(bad).code(), absl::StatusCode::kInvalidArgument);
  bad = spec;
  bad.num_objects = 500;
  EXPECT_EQ((*wc)->Reset(bad).code(), absl::StatusCode::kInvalidArgument);
  const auto after = (*wc)->Objects();
  ASSERT_EQ(before.size(), after.size());
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(before[i].name, after[i].name);
}

TEST(WorkcellTest, DepthIncludesTheRobot) {
  auto wc = Workcell::Create({});
  ASSERT_TRUE(wc.ok());
  SceneSpec spec;
  spec.seed = 1;
  spec.num_objects = 5;
  ASSERT_TRUE((*wc)->Reset(spec).ok());
  const DepthCapture cap = (*wc)->CaptureDepth();
  ASSERT_EQ(cap.image.width, (*wc)->camera().intrinsics.width);
  int robot = 0, object = 0, table = 0;
  for (int s : cap.image.segment) {
    if (s < 0) continue;
    const SegmentLabel& l = cap.labels[s];
    robot += l.kind == SegmentLabel::kRobot;
    object += l.kind == SegmentLabel::kObject;
    table += l.kind == SegmentLabel::kTable;
  }
  EXPECT_GT(robot, 2000);
  EXPECT_GT(object, 500);
  EXPECT_GT(table, 10000);
  // Noise is seeded: same seed, same image; noise changes depths.
  const DepthCapture n1 = (*wc)->CaptureDepth(true, 5), n2 = (*wc)->CaptureDepth(true, 5);
  EXPECT_EQ(n1.image.depth, n2.image.depth);
  EXPECT_NE(n1.image.depth, cap.image.depth);
}

TEST(WorkcellTest, PictureIsDrawn) {
  auto wc = Workcell::Create({});
  ASSERT_TRUE(wc.ok());
  ASSERT_TRUE((*wc)->Reset(SceneSpec{2, 5, {}, ""}).ok());
  const RgbImage img = (*wc)->DrawPicture(320, 240);
  ASSERT_EQ(img.width, 320);
  int coloured = 0;
  for (size_t i = 0; i < img.rgb.size(); i += 3) coloured += img.rgb[i] != 245;
  EXPECT_GT(coloured, 5000);
}

TEST(WorkcellTest, RealRobotMeshesLoad) {
  const std::string dir = std::string(SCN_SHARED_DIR) + "/assets/franka_panda";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no robot meshes at " << dir;
  WorkcellOptions options;
  options.robot_meshes_dir = dir;
  auto wc = Workcell::Create(options);
  ASSERT_TRUE(wc.ok()) << wc.status();
  EXPECT_TRUE((*wc)->robot_model().from_meshes());
  (*wc)->ClearScene();
  EXPECT_TRUE((*wc)->CurrentContacts().empty());
  // The same box-in-the-path rule holds with the real meshes.
  Pose X = testing::HandPose_W(**wc, testing::Joint1Offset(0.6));
  X.translation() += X.linear().col(2) * 0.03;
  (*wc)->AddObject(testing::BoxModel(Vec3(0.06, 0.06, 0.06)), X);
  auto r = (*wc)->ExecuteTrajectory({{testing::Joint1Offset(1.2)}});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->new_contacts.empty());
}

TEST(WorkcellTest, UserMeshScene) {
  const std::string dir = ::testing::TempDir() + "/scn_sim_user_meshes";
  std::filesystem::create_directories(dir);
  {
    // A 6 x 4 x 8 cm box as an OBJ file.
    std::ofstream obj(dir + "/block.obj");
    const TriangleMesh m = MakeBoxMesh(Vec3(0.06, 0.04, 0.08));
    for (int64_t i = 0; i < m.num_vertices(); ++i)
      obj << "v " << m.vertices(i, 0) << " " << m.vertices(i, 1) << " " << m.vertices(i, 2) << "\n";
    for (int64_t f = 0; f < m.num_faces(); ++f)
      obj << "f " << m.faces(f, 0) + 1 << " " << m.faces(f, 1) + 1 << " " << m.faces(f, 2) + 1
          << "\n";
  }
  auto wc = Workcell::Create({});
  ASSERT_TRUE(wc.ok());
  SceneSpec spec;
  spec.seed = 4;
  spec.num_objects = 3;
  spec.objects_dir = dir;
  ASSERT_TRUE((*wc)->Reset(spec).ok());
  const auto objects = (*wc)->Objects();
  ASSERT_FALSE(objects.empty());
  for (const ObjectState& o : objects) {
    EXPECT_EQ(o.category, ShapeCategory::kUser);
    EXPECT_EQ(o.name, "block");
  }
  spec.objects_dir = dir + "/missing";
  EXPECT_FALSE((*wc)->Reset(spec).ok());
  EXPECT_EQ((*wc)->Objects().size(), objects.size());
}

TEST(WorkcellTest, BadOptionsAreRejected) {
  WorkcellOptions options;
  options.control_rate_hz = 0;
  EXPECT_EQ(Workcell::Create(options).status().code(), absl::StatusCode::kInvalidArgument);
  options = {};
  options.robot_meshes_dir = "/nonexistent/robot";
  EXPECT_FALSE(Workcell::Create(options).ok());
}

}  // namespace
}  // namespace scn::sim
