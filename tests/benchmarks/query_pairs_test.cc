// A hand-made recorded question, labelled and converted to a shard: the
// shard reads back with the dataset reader, in M, with the labels.
#include "core/benchmarks/query_pairs.h"

#include <gtest/gtest.h>

#include <array>

#include <filesystem>
#include <string>
#include <vector>

#include "core/benchmarks/query_labels.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"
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

  // Extra copies of one kind: the question's pair, then two pairs of only
  // its placement items (both are); none of a kind it does not hold.
  std::array<int, planning::kNumQuestionKinds> extra{};
  extra[static_cast<size_t>(planning::QuestionKind::kPlacementObjectPoses)] = 2;
  extra[static_cast<size_t>(planning::QuestionKind::kGripperAtGrasp)] = 3;
  const std::string weighted = root + "/weighted";
  auto w = ConvertRecordings(root + "/learned-default", weighted, 8, extra);
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_EQ(w->pairs, 3);
  EXPECT_EQ(w->extra_pairs, 2);
  EXPECT_EQ(w->poses, 2);  // each recorded item counted once
  auto ws = OpenDataset(weighted);
  ASSERT_TRUE(ws.ok()) << ws.status();
  ASSERT_EQ((*ws)->size(), 3);
  std::vector<uint64_t> indices;
  for (int i = 0; i < 3; ++i) {
    auto p = (*ws)->Next();
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->labels, (std::vector<uint8_t>{1, 0}));
    indices.push_back(p->pair_index);
  }
  EXPECT_EQ(indices, (std::vector<uint64_t>{0, 1, 2}));
  extra[0] = 17;
  EXPECT_TRUE(absl::IsInvalidArgument(ConvertRecordings(root, weighted, 8, extra).status()));
}

TEST(QueryPairs, ConfigurationQuestionsBecomeOnePairPerSceneAndLink) {
  const std::string root = ::testing::TempDir() + "/query_pairs_config_test";
  fs::remove_all(root);
  const std::string dir = root + "/mc-fcl-default/scene-0";
  fs::create_directories(dir);
  const Pose X_BM(Eigen::Translation3d(0.6, 0, 0));
  const Pose X_MB = X_BM.inverse();
  // Two configurations reaching low over the table, the hands some 22 cm
  // apart: the second one's hand inside a box of the true scene.
  const double ready[7] = {0, 0.6, 0, -1.8, 0, 2.4, 0.785};
  const double forward[7] = {0, 0.2, 0, -2.6, 0, 2.8, 0.785};
  planning::ConfigQuestion q;
  q.num_asked = 2;
  q.index = {0, 1};
  q.kinds = {4, 4};
  q.joints.assign(ready, ready + 7);
  q.joints.insert(q.joints.end(), forward, forward + 7);
  q.openings = {0.08, 0.08};
  q.probabilities = {0.1f, 0.2f};
  q.out_of_volume = {0, 0};
  q.self_collides = {0, 0};
  q.within_limits = {1, 1};
  planning::SceneRecord scene;
  scene.cloud_B = {0.6f, 0.0f, 0.0f, 0.7f, 0.1f, 0.0f};
  {
    auto w = planning::QueryLogWriter::Create(dir + "/" + planning::kQuestionsFile);
    ASSERT_TRUE(w.ok()) << w.status();
    ASSERT_TRUE((*w)->Append(RecordType::kModelFrame, planning::EncodeModelFrame(X_BM)).ok());
    ASSERT_TRUE((*w)->Append(RecordType::kScene, planning::EncodeScene(scene)).ok());
    ASSERT_TRUE((*w)->Append(RecordType::kConfigQuestion, planning::EncodeConfigQuestion(q)).ok());
    ASSERT_TRUE((*w)->Close().ok());
  }
  const auto X_B_ready = panda::ForwardKinematics(Eigen::Map<const panda::JointVector>(ready), 0.08);
  const auto X_B_forward =
      panda::ForwardKinematics(Eigen::Map<const panda::JointVector>(forward), 0.08);
  const int hand = static_cast<int>(panda::Frame::kHand);
  ASSERT_GT((X_B_ready[hand].translation() - X_B_forward[hand].translation()).norm(), 0.2);
  CollisionScene truth_scene;  // W = M, no table
  truth_scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3(0.08, 0.08, 0.08))),
                        Pose(Eigen::Translation3d(X_MB * X_B_forward[hand].translation())));
  QuestionGroundTruth truth;
  truth.scene_W = &truth_scene;
  truth.X_WB = X_MB;
  auto labelled = LabelRecording(dir, truth, panda::LinkCollisionModel::BuiltIn());
  ASSERT_TRUE(labelled.ok()) << labelled.status();
  ASSERT_EQ(labelled->questions, 1);

  const std::string out = root + "/shards";
  auto converted = ConvertRecordings(root, out, 64);
  ASSERT_TRUE(converted.ok()) << converted.status();
  EXPECT_EQ(converted->converted_configuration_questions, 1);
  EXPECT_EQ(converted->configuration_pairs, converted->pairs);
  EXPECT_EQ(converted->configuration_questions, 0);  // none left unconverted

  auto clouds = panda::SampleLinkPointClouds(panda::LinkCollisionModel::BuiltIn());
  ASSERT_TRUE(clouds.ok());
  auto source = OpenDataset(out);
  ASSERT_TRUE(source.ok()) << source.status();
  bool saw_hand = false, saw_link1 = false;
  for (int64_t i = 0; i < (*source)->size(); ++i) {
    auto pair = (*source)->Next();
    ASSERT_TRUE(pair.ok()) << pair.status();
    EXPECT_EQ(pair->object_category, ShapeCategory::kRobot);
    ASSERT_EQ(pair->scene_cloud_M.rows(), 2);
    EXPECT_NEAR(pair->scene_cloud_M(0, 0), 0.0, 1e-5);
    // link1 stands at B's origin, 0.6 m behind M's: outside the volume.
    saw_link1 |= pair->object_name == "query-scene-0-link1";
    if (pair->object_name != "query-scene-0-hand") continue;
    saw_hand = true;
    const panda::LinkPointCloud& hand_cloud = (*clouds)[7];
    ASSERT_EQ(hand_cloud.link, panda::Link::kHand);
    EXPECT_NEAR(pair->object_cloud_Q.col(2).mean(), 0.0, 1e-4);  // centred on the link's centroid
    // Both hands are under the volume's 0.30 m top (a link above it would
    // be left out).
    const Pose X_MQ_ready = X_MB * panda::LinkQueryPose(X_B_ready[hand], hand_cloud.centroid_L);
    const Pose X_MQ = X_MB * panda::LinkQueryPose(X_B_forward[hand], hand_cloud.centroid_L);
    ASSERT_LT(X_MQ.translation().z(), kModelVolumeMax_M[2]);
    const bool ready_in = X_MQ_ready.translation().z() <= kModelVolumeMax_M[2];
    ASSERT_EQ(pair->poses.rows(), ready_in ? 2 : 1);
    const std::vector<uint8_t> expected = ready_in ? std::vector<uint8_t>{0, 1} : std::vector<uint8_t>{1};
    EXPECT_EQ(pair->labels, expected);
    const Eigen::Index last = pair->poses.rows() - 1;
    EXPECT_NEAR(pair->poses(last, 0), X_MQ.translation().x(), 1e-5);
    EXPECT_NEAR(pair->poses(last, 1), X_MQ.translation().y(), 1e-5);
    EXPECT_NEAR(pair->poses(last, 2), X_MQ.translation().z(), 1e-5);
  }
  EXPECT_TRUE(saw_hand);
  EXPECT_FALSE(saw_link1);

  // Weighting the configurations' kind: each scene and link adds two pairs
  // of only that kind's configurations (here every one), named for it.
  std::array<int, planning::kNumQuestionKinds> extra{};
  extra[4] = 2;
  const std::string weighted_out = root + "/weighted";
  auto weighted = ConvertRecordings(root, weighted_out, 64, extra);
  ASSERT_TRUE(weighted.ok()) << weighted.status();
  EXPECT_EQ(weighted->configuration_pairs, converted->configuration_pairs);
  EXPECT_EQ(weighted->extra_pairs, 2 * converted->configuration_pairs);
  EXPECT_EQ(weighted->pairs, 3 * converted->configuration_pairs);
  EXPECT_EQ(weighted->poses, converted->poses);  // the recorded items, counted once
  auto weighted_source = OpenDataset(weighted_out);
  ASSERT_TRUE(weighted_source.ok()) << weighted_source.status();
  int kind_pairs = 0;
  const std::string suffix =
      std::string("-") + planning::QuestionKindName(static_cast<planning::QuestionKind>(4));
  for (int64_t i = 0; i < (*weighted_source)->size(); ++i) {
    auto pair = (*weighted_source)->Next();
    ASSERT_TRUE(pair.ok()) << pair.status();
    const std::string& name = pair->object_name;
    kind_pairs += name.size() > suffix.size() &&
                  name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  }
  EXPECT_EQ(kind_pairs, 2 * converted->configuration_pairs);
}

TEST(QueryPairs, ALogWithoutTheModelFrameIsRefused) {
  planning::QueryLog log;
  EXPECT_EQ(QueryPairs(log, log).status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace scn::benchmarks
