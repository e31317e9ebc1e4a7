#include "core/baselines/mesh_checker.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/geometry/mesh_properties.h"
#include "core/world/pair_generator.h"
#include "core/world/queries.h"
#include "tests/baselines/test_scene.h"

namespace scn::baselines {
namespace {

using testing::GetTestScene;

std::unique_ptr<McFclChecker> MakeMcFcl(int threads = 0, McFclOptions o = {}) {
  o.threads = threads;
  auto c = McFclChecker::Create(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return *std::move(c);
}

std::unique_ptr<GroundTruthChecker> MakeGroundTruth(int threads = 0) {
  GroundTruthOptions o;
  o.threads = threads;
  auto c = GroundTruthChecker::Create(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return *std::move(c);
}

TEST(McFclCheckerTest, TestScene) {
  const auto& s = GetTestScene();
  auto checker = MakeMcFcl(1);
  auto checker3 = MakeMcFcl(3);
  EXPECT_EQ(checker->capabilities().name, "mc-fcl");
  EXPECT_FALSE(checker->capabilities().exact);
  auto scene = checker->EncodeScene(s.scene_cloud_M.data(), s.scene_cloud_M.rows());
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto object = checker->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
  ASSERT_TRUE(object.ok()) << object.status();
  EXPECT_EQ((*scene)->points_kept + (*scene)->points_outside, s.scene_cloud_M.rows());
  EXPECT_GT((*scene)->bytes(), 0u);
  // The reconstructions are closed solids a little larger than the truth.
  const TriangleMesh* object_mesh = McFclChecker::ObjectMesh(**object);
  ASSERT_NE(object_mesh, nullptr);
  const double v = ComputeVolume(*object_mesh);
  EXPECT_GT(v, 0.04 * 0.04 * 0.04);
  EXPECT_LT(v, 0.05 * 0.05 * 0.05 * 1.05);
  ASSERT_NE(McFclChecker::SceneMesh(**scene), nullptr);
  EXPECT_GT(ComputeVolume(*McFclChecker::SceneMesh(**scene)), 0.1 * 0.1 * 0.1);

  testing::ExpectTestPoses(*checker, **scene, **object);
  testing::ExpectBadPosesRejected(*checker, **scene, **object);
  const std::vector<float> p =
      testing::ExpectThreadsAgree(*checker, *checker3, **scene, **object, 300);
  for (float x : p) EXPECT_TRUE(x == 0.f || x == 1.f);
}

// The published reference: 1 cm occupancy grids, no containment check.
McFclOptions ReferenceOptions() {
  McFclOptions o;
  o.reconstruction = MeshReconstruction::kOccupancy;
  o.containment = false;
  return o;
}

TEST(McFclCheckerTest, OccupancyReconstructionOnTheTestScene) {
  const auto& s = GetTestScene();
  auto checker = MakeMcFcl(1, ReferenceOptions());
  auto checker3 = MakeMcFcl(3, ReferenceOptions());
  EXPECT_EQ(checker->options().scene_occupancy.pitch, 0.01);
  EXPECT_EQ(checker->options().object_occupancy.pitch, 0.01);
  auto scene = checker->EncodeScene(s.scene_cloud_M.data(), s.scene_cloud_M.rows());
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto object = checker->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
  ASSERT_TRUE(object.ok()) << object.status();
  // Meshes at edge midpoints of the 1 cm grids anchored at each cloud's
  // minimum point (node 1 is the minimum, node 0 the padding).
  const TriangleMesh* scene_mesh = McFclChecker::SceneMesh(**scene);
  const TriangleMesh* object_mesh = McFclChecker::ObjectMesh(**object);
  ASSERT_NE(scene_mesh, nullptr);
  ASSERT_NE(object_mesh, nullptr);
  EXPECT_GT(scene_mesh->num_faces(), 0);
  EXPECT_GT(object_mesh->num_faces(), 0);
  const Vec3 scene_min = s.scene_cloud_M.colwise().minCoeff().transpose().cast<double>();
  const Vec3 object_min = s.object_cloud_O.colwise().minCoeff().transpose().cast<double>();
  EXPECT_TRUE(testing::AtGridEdgeMidpoints(*scene_mesh, scene_min, 0.01));
  EXPECT_TRUE(testing::AtGridEdgeMidpoints(*object_mesh, object_min, 0.01));
  // The surface lies half a pitch around the occupied nodes: the 4 cm cube's
  // cloud (nodes 0..4 on each axis) spans 5 cm.
  const Aabb b = ComputeBounds(*object_mesh);
  EXPECT_NEAR(b.extent().x(), 0.05, 1e-6);
  EXPECT_NEAR(b.extent().z(), 0.05, 1e-6);

  // The box cloud is a shell and nothing checks containment, so inside the
  // box is free; straddling its wall collides. The other poses as usual.
  std::vector<testing::NamedPose> poses = testing::TestPoses();
  int inside = 0;
  for (testing::NamedPose& p : poses)
    if (std::string(p.name) == "inside the box") {
      p.expect = testing::Expect::kFree;
      ++inside;
    }
  ASSERT_EQ(inside, 1);
  poses.push_back({"across the box wall", testing::At(0.05, 0, 0.05), testing::Expect::kCollides});
  testing::ExpectPoses(*checker, **scene, **object, poses);
  testing::ExpectBadPosesRejected(*checker, **scene, **object);
  testing::ExpectThreadsAgree(*checker, *checker3, **scene, **object, 300);
}

// A solid 20 cm cube of points (1 cm apart) and a 4 cm cube deep inside
// its reconstruction: no triangles cross, so only the containment check
// can tell, for either reconstruction.
TEST(McFclCheckerTest, ContainmentFlagDecidesObjectsInsideASolid) {
  PointCloud solid(21 * 21 * 21, 3);
  for (int i = 0; i < solid.rows(); ++i)
    solid.row(i) << -0.1f + 0.01f * (i % 21), -0.1f + 0.01f * ((i / 21) % 21),
        0.01f * (i / (21 * 21));
  const auto& s = GetTestScene();
  const std::vector<testing::NamedPose> inside = {
      {"deep inside the solid", testing::At(0.003, -0.002, 0.1, 0.3), testing::Expect::kCollides}};
  for (const MeshReconstruction r :
       {MeshReconstruction::kOccupancy, MeshReconstruction::kPointField}) {
    SCOPED_TRACE(r == MeshReconstruction::kOccupancy ? "occupancy" : "point field");
    for (const bool containment : {true, false}) {
      McFclOptions o;
      o.reconstruction = r;
      o.containment = containment;
      auto checker = MakeMcFcl(0, o);
      auto scene = checker->EncodeScene(solid.data(), solid.rows());
      auto object = checker->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
      ASSERT_TRUE(scene.ok() && object.ok());
      std::vector<testing::NamedPose> poses = inside;
      if (!containment) poses[0].expect = testing::Expect::kFree;
      testing::ExpectPoses(*checker, **scene, **object, poses);
    }
  }
}

TEST(GroundTruthCheckerTest, TestScene) {
  const auto& s = GetTestScene();
  auto checker = MakeGroundTruth(1);
  auto checker3 = MakeGroundTruth(3);
  EXPECT_EQ(checker->capabilities().name, "ground-truth");
  EXPECT_TRUE(checker->capabilities().exact);
  auto scene = checker->EncodeSceneMeshes({s.box_mesh_M}, 1.0, 1.6);
  ASSERT_TRUE(scene.ok()) << scene.status();
  auto object = checker->EncodeObjectMesh(s.object_mesh_O, Vec3::Zero());
  ASSERT_TRUE(object.ok()) << object.status();
  testing::ExpectTestPoses(*checker, **scene, **object);
  testing::ExpectBadPosesRejected(*checker, **scene, **object);
  testing::ExpectThreadsAgree(*checker, *checker3, **scene, **object, 300);

  // Clouds are not enough for the ground truth.
  EXPECT_EQ(checker->EncodeScene(s.scene_cloud_M.data(), s.scene_cloud_M.rows()).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(checker->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows()).status().code(),
            absl::StatusCode::kFailedPrecondition);
  // Bad meshes and tables.
  TriangleMesh bad = s.box_mesh_M;
  bad.faces(0, 1) = 99;
  EXPECT_EQ(checker->EncodeSceneMeshes({bad}, 1.0, 1.6).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(checker->EncodeSceneMeshes({}, -1.0, 1.6).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(checker->EncodeObjectMesh(TriangleMesh()).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Without a centroid the mesh's centre of mass decides out of volume.
  auto com = checker->EncodeObjectMesh(s.object_mesh_O);
  ASSERT_TRUE(com.ok());
  EXPECT_LT((*com)->centroid_O.norm(), 1e-9);
}

TEST(GroundTruthCheckerTest, ReproducesGeneratedLabels) {
  auto source = ObjectSource::Create(ObjectSourceOptions());
  ASSERT_TRUE(source.ok());
  PairOptions opt;
  opt.queries.num_trajectories = 16;
  opt.scene.min_objects = 4;
  opt.scene.max_objects = 6;
  opt.scene_points = 4096;
  opt.keep_scene_meshes = true;
  const PairGenerator generator(*source, opt, 17);
  auto checker = MakeGroundTruth();
  int64_t collisions = 0, total = 0;
  for (uint64_t index = 0; index < 2; ++index) {
    auto pair = generator.Generate(index);
    ASSERT_TRUE(pair.ok()) << pair.status();
    const PairSample& s = pair->sample;
    // Datasets: the mesh in Q, poses X_MQ, Q centred on the object cloud.
    auto scene = checker->EncodeSceneMeshes(s.scene_meshes_M, opt.scene.table_size_x,
                                            opt.scene.table_size_y);
    auto object = checker->EncodeObjectMesh(s.object_mesh_Q, Vec3::Zero());
    ASSERT_TRUE(scene.ok() && object.ok());
    const int64_t n = s.poses.rows();
    std::vector<float> rows(12 * n), p(n);
    std::vector<uint8_t> oov(n);
    for (int64_t i = 0; i < n; ++i) PoseToRow12(PoseFromRow(s.poses, i), &rows[12 * i]);
    ASSERT_TRUE(checker->ScorePoses(**scene, **object, rows.data(), n, p.data(), oov.data()).ok());
    for (int64_t i = 0; i < n; ++i) {
      if (oov[i]) continue;
      ++total;
      collisions += s.labels[i];
      EXPECT_EQ(p[i] > 0.5f, s.labels[i] == 1) << "pair " << index << " query " << i;
    }
  }
  EXPECT_GT(total, 500);
  EXPECT_GT(collisions, 0);
  EXPECT_LT(collisions, total);
}

TEST(BaselineCheckersTest, RejectBadOptionsAndForeignEncodings) {
  McFclOptions o;
  o.threads = -1;
  EXPECT_EQ(McFclChecker::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = McFclOptions();
  o.scene_field.radius = 0;
  EXPECT_EQ(McFclChecker::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  // Only the chosen reconstruction's options are checked.
  o.reconstruction = MeshReconstruction::kOccupancy;
  EXPECT_TRUE(McFclChecker::Create(o).ok());
  o.object_occupancy.pitch = -0.01;
  EXPECT_EQ(McFclChecker::Create(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = McFclOptions();
  o.object_occupancy.pitch = -0.01;
  EXPECT_TRUE(McFclChecker::Create(o).ok());
  GroundTruthOptions g;
  g.volume_M.max.x() = g.volume_M.min.x();
  EXPECT_EQ(GroundTruthChecker::Create(g).status().code(), absl::StatusCode::kInvalidArgument);

  const auto& s = GetTestScene();
  auto gt = MakeGroundTruth();
  auto mc = MakeMcFcl();
  auto gt_scene = gt->EncodeSceneMeshes({s.box_mesh_M}, 1.0, 1.6);
  auto gt_object = gt->EncodeObjectMesh(s.object_mesh_O, Vec3::Zero());
  auto mc_object = mc->EncodeObject(s.object_cloud_O.data(), s.object_cloud_O.rows());
  ASSERT_TRUE(gt_scene.ok() && gt_object.ok() && mc_object.ok());
  const std::vector<float> rows = testing::PoseRows(testing::TestPoses());
  float p;
  uint8_t f;
  EXPECT_EQ(mc->ScorePoses(**gt_scene, **mc_object, rows.data(), 1, &p, &f).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(gt->ScorePoses(**gt_scene, **mc_object, rows.data(), 1, &p, &f).code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::baselines
