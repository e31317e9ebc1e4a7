#include "core/benchmarks/query_labels.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/benchmarks/robot_configs.h"
#include "core/geometry/pose_rows.h"
#include "core/planning/recording_scorer.h"
#include "core/robot/kinematics.h"
#include "core/robot/panda_model.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {
namespace {

using planning::QuestionKind;

// An inner scorer that calls everything free: the labels must come from the
// ground truth alone.
class FreeScorer : public planning::ConfigurationScorer {
 public:
  absl::Status SetScene(const float*, int64_t) override { return absl::OkStatus(); }
  absl::StatusOr<planning::ObjectHandle> AddObject(const float*, int64_t) override {
    return planning::ObjectHandle{"object-" + std::to_string(++objects_)};
  }
  absl::Status ReleaseObject(const planning::ObjectHandle&) override { return absl::OkStatus(); }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& query,
                                   RobotResult* result) const override {
    const size_t Q = static_cast<size_t>(query.num_configs);
    result->probabilities.assign(Q, 0.f);
    result->out_of_volume.assign(Q, 0);
    result->self_collision.assign(Q, 0);
    result->within_limits.assign(Q, 1);
    return absl::OkStatus();
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle&, const float*, int64_t n, float* p,
                                uint8_t* oov) const override {
    for (int64_t i = 0; i < n; ++i) p[i] = 0, oov[i] = 0;
    return absl::OkStatus();
  }
  double threshold() const override { return 0.5; }

 private:
  int objects_ = 0;
};

std::vector<float> Row(const Pose& X) {
  std::vector<float> row(12);
  PoseToRow12(X, row.data());
  return row;
}

// A box on the table; a recorded 4 cm cube asked about inside it and far
// from it; the arm asked about with its hand inside the box and away.
TEST(QueryLabelsTest, LabelsRecordedQuestionsByGroundTruth) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("scn-query-labels-" + std::to_string(::getpid())))
          .string();
  std::filesystem::remove_all(dir);
  const Pose X_WB = DefaultRobotBasePose();  // W: the table frame, top at z = 0
  const panda::JointVector q_home(panda::kInitialConfiguration);
  const Pose X_BH = panda::ForwardKinematics(q_home)[static_cast<int>(panda::Frame::kHand)];
  const Vec3 p_WH = (X_WB * X_BH).translation();

  FreeScorer inner;
  planning::RecordingOptions options;
  options.dir = dir;
  auto rec = planning::RecordingScorer::Create(&inner, options);
  ASSERT_TRUE(rec.ok()) << rec.status();
  planning::RecordingScorer& s = **rec;
  const std::vector<float> scene_B = {0.5f, 0.f, 0.05f};
  ASSERT_TRUE(s.SetScene(scene_B.data(), 1).ok());
  const std::vector<float> cube_cloud_O = {0.02f, 0.f, 0.f, -0.02f, 0.f, 0.f};
  auto cube = s.AddObject(cube_cloud_O.data(), 2);
  ASSERT_TRUE(cube.ok());
  auto unknown = s.AddObject(cube_cloud_O.data(), 2);  // no true mesh given below
  ASSERT_TRUE(unknown.ok());

  // The box: 20 cm a side on the table at (0.1, 0.2) in W.
  const Vec3 box_centre_W(0.1, 0.2, 0.1);
  const Pose X_BW = X_WB.inverse();
  s.SetQuestionKind(QuestionKind::kPlacementObjectPoses);
  std::vector<float> poses = Row(X_BW * Pose(Eigen::Translation3d(box_centre_W)));  // inside
  const std::vector<float> far =
      Row(X_BW * Pose(Eigen::Translation3d(Vec3(-0.3, -0.5, 0.4))));  // in the air
  poses.insert(poses.end(), far.begin(), far.end());
  float p[2];
  uint8_t oov[2];
  ASSERT_TRUE(s.ScoreObjectPoses(*cube, poses.data(), 2, p, oov).ok());
  ASSERT_TRUE(s.ScoreObjectPoses(*unknown, poses.data(), 2, p, oov).ok());

  s.SetQuestionKind(QuestionKind::kArmAtGrasp);
  planning::ConfigurationQuery query;
  query.joints = q_home.data();
  query.num_configs = 1;
  RobotResult result;
  ASSERT_TRUE(s.ScoreConfigurations(query, &result).ok());
  query.held = *cube;  // the cube in the hand, 5 cm below it along its z
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.15));
  ASSERT_TRUE(s.ScoreConfigurations(query, &result).ok());
  ASSERT_TRUE(s.Close().ok());

  const std::shared_ptr<const CollisionMesh> cube_mesh =
      CollisionMesh::Create(MakeBoxMesh(Vec3(0.04, 0.04, 0.04)));
  const std::shared_ptr<const CollisionMesh> box =
      CollisionMesh::Create(MakeBoxMesh(Vec3(0.2, 0.2, 0.2)));
  const panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();

  // A scene with the box where the poses ask, away from the hand.
  CollisionScene table_box;
  table_box.SetTable(1.0, 1.6);
  table_box.AddObject(box, Pose(Eigen::Translation3d(box_centre_W)));
  QuestionGroundTruth truth;
  truth.scene_W = &table_box;
  truth.X_WB = X_WB;
  truth.meshes_O[0] = cube_mesh;
  LabelStats stats;
  auto stats_or = LabelRecording(dir, truth, links);
  ASSERT_TRUE(stats_or.ok()) << stats_or.status();
  stats = *stats_or;
  EXPECT_EQ(stats.questions, 3);  // the unknown object's poses skipped
  EXPECT_EQ(stats.skipped, 1);
  auto labels = planning::ReadQueryLog(dir + "/" + planning::kLabelsFile);
  ASSERT_TRUE(labels.ok()) << labels.status();
  ASSERT_EQ(labels->labels.size(), 3u);
  const planning::QuestionLabels& poses_l = labels->labels[0];
  EXPECT_EQ(poses_l.question_id, 0u);
  EXPECT_EQ(poses_l.labels, (std::vector<uint8_t>{1, 0}));  // inside the box, in the air
  EXPECT_EQ(poses_l.num_links, 0);
  const planning::QuestionLabels& arm = labels->labels[1];
  EXPECT_EQ(arm.question_id, 2u);
  EXPECT_EQ(arm.num_links, panda::kNumLearnedLinks);
  EXPECT_EQ(arm.labels, (std::vector<uint8_t>{0}));  // the arm at home is clear of it
  EXPECT_EQ(labels->labels[2].num_links, panda::kNumLearnedLinks + 1);

  // The box around the hand: the arm collides, by its hand link.
  CollisionScene hand_box;
  hand_box.SetTable(1.0, 1.6);
  hand_box.AddObject(box, Pose(Eigen::Translation3d(p_WH)));
  truth.scene_W = &hand_box;
  auto log = planning::ReadQueryLog(dir + "/" + planning::kQuestionsFile);
  ASSERT_TRUE(log.ok());
  auto relabelled = LabelQuestions(*log, truth, links);
  ASSERT_TRUE(relabelled.ok());
  ASSERT_EQ(relabelled->size(), 3u);
  EXPECT_EQ((*relabelled)[1].labels, (std::vector<uint8_t>{1}));
  int hand = -1;
  for (int l = 0; l < panda::kNumLearnedLinks; ++l)
    if (panda::kLearnedLinks[l] == panda::Link::kHand) hand = l;
  ASSERT_GE(hand, 0);
  EXPECT_EQ((*relabelled)[1].link_labels[hand], 1);

  // The held cube alone: in the first scene the arm is free but the cube,
  // 15 cm out along the hand's z, is what the second box would meet.
  CollisionScene cube_box;
  cube_box.SetTable(1.0, 1.6);
  const Vec3 p_WO = (X_WB * X_BH * Pose(Eigen::Translation3d(0, 0, 0.15))).translation();
  cube_box.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3(0.03, 0.03, 0.03))),
                     Pose(Eigen::Translation3d(p_WO)));
  truth.scene_W = &cube_box;
  relabelled = LabelQuestions(*log, truth, links);
  ASSERT_TRUE(relabelled.ok());
  const planning::QuestionLabels& held = (*relabelled)[2];
  EXPECT_EQ(held.labels, (std::vector<uint8_t>{1}));
  EXPECT_EQ(held.link_labels.back(), 1);                          // the held object
  EXPECT_EQ((*relabelled)[1].labels, (std::vector<uint8_t>{0}));  // the arm alone misses it

  truth.scene_W = nullptr;
  EXPECT_EQ(LabelQuestions(*log, truth, links).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::benchmarks
