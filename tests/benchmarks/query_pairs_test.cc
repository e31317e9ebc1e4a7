// A hand-made recorded question, labelled and converted to a shard: the
// shard reads back with the dataset reader, in M, with the labels.
#include "core/benchmarks/query_pairs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/benchmarks/query_labels.h"
#include "core/geometry/pose_rows.h"
#include "core/world/dataset.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {
namespace {

namespace fs = std::filesystem;
using planning::RecordType;

TEST(QueryPairs, ALabelledPoseQuestionBecomesAPairInM) {
  const std::string root = ::testing::TempDir() + "/query_pairs_test";
  fs::remove_all(root);
  const std::string dir = root + "/learned-default/scene-0";
  fs::create_directories(dir);
  // M 0.6 m ahead of B, as the workcell has the table before the robot.
  const Pose X_BM(Eigen::Translation3d(0.6, 0, 0));
  const Pose X_MB = X_BM.inverse();

  planning::SceneRecord scene;
  scene.cloud_B = {0.6f, 0.0f, 0.0f, 0.7f, 0.1f, 0.0f, 0.5f, -0.2f, 0.05f};
  planning::ObjectRecord object;  // a 4 cm cube's corners, centroid 1 cm along x of O
  for (int i = 0; i < 8; ++i) {
    object.cloud_O.insert(object.cloud_O.end(),
                          {0.01f + ((i & 1) ? 0.02f : -0.02f), (i & 2) ? 0.02f : -0.02f,
                           (i & 4) ? 0.02f : -0.02f});
  }
  planning::PoseQuestion q;
  q.num_asked = 2;
  q.index = {0, 1};
  q.kinds = {5, 5};
  q.probabilities = {0.9f, 0.1f};
  q.out_of_volume = {0, 0};
  q.poses_B.resize(24);
  // In the box on the table at M (0, 0, 0.1); then in free air at (0.3, 0.5, 0.2).
  PoseToRow12(X_BM * Pose(Eigen::Translation3d(0, 0, 0.1)), &q.poses_B[0]);
  PoseToRow12(X_BM * Pose(Eigen::Translation3d(0.3, 0.5, 0.2)), &q.poses_B[12]);
  {
    auto w = planning::QueryLogWriter::Create(dir + "/" + planning::kQuestionsFile);
    ASSERT_TRUE(w.ok()) << w.status();
    ASSERT_TRUE((*w)->Append(RecordType::kModelFrame, planning::EncodeModelFrame(X_BM)).ok());
    ASSERT_TRUE((*w)->Append(RecordType::kScene, planning::EncodeScene(scene)).ok());
    ASSERT_TRUE((*w)->Append(RecordType::kObject, planning::EncodeObject(object)).ok());
    ASSERT_TRUE((*w)->Append(RecordType::kPoseQuestion, planning::EncodePoseQuestion(q)).ok());
    ASSERT_TRUE((*w)->Close().ok());
  }
  // Ground truth in W = M: the table and a 20 cm box at the first pose.
  CollisionScene truth_scene;
  truth_scene.SetTable(1.0, 1.6);
  truth_scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3(0.2, 0.2, 0.2))),
                        Pose(Eigen::Translation3d(0, 0, 0.1)));
  QuestionGroundTruth truth;
  truth.scene_W = &truth_scene;
  truth.X_WB = X_MB;
  truth.meshes_O[0] = CollisionMesh::Create(MakeBoxMesh(Vec3(0.04, 0.04, 0.04)));
  auto labelled = LabelRecording(dir, truth, panda::LinkCollisionModel::BuiltIn());
  ASSERT_TRUE(labelled.ok()) << labelled.status();
  EXPECT_EQ(labelled->questions, 1);

  const std::string out = root + "/shards";
  auto converted = ConvertRecordings(root, out, 4);
  ASSERT_TRUE(converted.ok()) << converted.status();
  EXPECT_EQ(converted->pairs, 1);
  EXPECT_EQ(converted->poses, 2);
  EXPECT_EQ(converted->collisions, 1);
  EXPECT_TRUE(fs::exists(out + "/queries.json"));

  auto source = OpenDataset(out);
  ASSERT_TRUE(source.ok()) << source.status();
  ASSERT_EQ((*source)->size(), 1);
  auto pair = (*source)->Next();
  ASSERT_TRUE(pair.ok()) << pair.status();
  EXPECT_EQ(pair->object_category, ShapeCategory::kRobot);  // object 0: the gripper's slot
  ASSERT_EQ(pair->scene_cloud_M.rows(), 3);
  EXPECT_NEAR(pair->scene_cloud_M(0, 0), 0.0, 1e-4);  // B's (0.6, 0, 0) is M's origin
  EXPECT_NEAR(pair->scene_cloud_M(1, 0), 0.1, 1e-4);
  EXPECT_NEAR(pair->scene_cloud_M(2, 1), -0.2, 1e-4);
  ASSERT_EQ(pair->object_cloud_Q.rows(), 8);
  EXPECT_NEAR(pair->object_cloud_Q.col(0).mean(), 0.0, 1e-4);  // centred: frame Q
  ASSERT_EQ(pair->poses.rows(), 2);
  // X_MQ = X_MB X_BO X_OQ: the cube's pose in M moved by the centroid's 1 cm.
  EXPECT_NEAR(pair->poses(0, 0), 0.01, 1e-5);
  EXPECT_NEAR(pair->poses(0, 2), 0.1, 1e-5);
  EXPECT_NEAR(pair->poses(0, 3), 1.0, 1e-5);  // qw: no rotation
  EXPECT_NEAR(pair->poses(1, 0), 0.31, 1e-5);
  EXPECT_NEAR(pair->poses(1, 1), 0.5, 1e-5);
  EXPECT_EQ(pair->labels, (std::vector<uint8_t>{1, 0}));
}

TEST(QueryPairs, ALogWithoutTheModelFrameIsRefused) {
  planning::QueryLog log;
  EXPECT_EQ(QueryPairs(log, log).status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace scn::benchmarks
