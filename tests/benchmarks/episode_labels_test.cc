// Labels of a whole episode's questions against the world each was asked
// about: the start, then the world after each gripper command (the driver's
// history), matched to the recording's gripper events in order.
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "core/benchmarks/query_labels.h"
#include "core/geometry/pose_rows.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {
namespace {

Pose At(double x, double y, double z) { return Pose(Eigen::Translation3d(x, y, z)); }

planning::PoseQuestion PoseAsked(uint64_t id, uint64_t object, const Pose& X_BO) {
  planning::PoseQuestion q;
  q.question_id = id;
  q.object_id = object;
  q.num_asked = 1;
  q.index = {0};
  q.kinds = {static_cast<uint8_t>(planning::QuestionKind::kPlacementObjectPoses)};
  q.poses_B.resize(12);
  PoseToRow12(X_BO, q.poses_B.data());
  q.probabilities = {0.5f};
  q.out_of_volume = {0};
  return q;
}

// Two 10 cm boxes on a table; the gripper (a 2 cm cube here) asked about
// where box A stands, and a held object asked about at box B. B = W.
struct Episode {
  EpisodeTruth truth;
  planning::QueryLog log;

  Episode() {
    truth.table_W = TableLayout{0.0, 0.0, 1.0, 1.6, 0.05};
    auto box = CollisionMesh::Create(MakeBoxMesh(Vec3(0.1, 0.1, 0.1)));
    truth.objects_W.push_back({box, At(0.3, 0.0, 0.05)});  // A
    truth.objects_W.push_back({box, At(0.3, 0.4, 0.05)});  // B
    truth.gripper_H = CollisionMesh::Create(MakeBoxMesh(Vec3(0.02, 0.02, 0.02)));
    log.scenes.push_back({0, {0.3f, 0.0f, 0.1f}});
    log.objects.push_back({0, "gripper", {0.f, 0.f, 0.f}});
    log.objects.push_back({1, "held", {0.f, 0.f, 0.f}});
    // The start: the gripper inside A.
    log.pose_questions.push_back(PoseAsked(0, 0, At(0.3, 0.0, 0.05)));
    log.events.push_back({1, planning::kEventGripperClose});
    // A in the hand: where it stood is free now.
    log.pose_questions.push_back(PoseAsked(1, 0, At(0.3, 0.0, 0.05)));
    // The planner believes the held cloud's frame O' is the hand's (X_HO'
    // identity) while the object sits 20 cm along the hand's z (X_HO): O'
    // 20 cm under B's centre puts the true object on B.
    planning::ConfigQuestion holding;
    holding.question_id = 2;
    holding.held_object_id = 1;
    holding.num_asked = 1;
    holding.index = {0};
    holding.kinds = {static_cast<uint8_t>(planning::QuestionKind::kPlacementArm)};
    holding.joints = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
    holding.openings = {0.04};
    holding.probabilities = {0.5f};
    holding.out_of_volume = {0};
    holding.self_collides = {0};
    holding.within_limits = {1};
    log.config_questions.push_back(holding);
    log.pose_questions.push_back(PoseAsked(3, 1, At(0.3, 0.4, 0.05 - 0.2)));
    log.pose_questions.push_back(PoseAsked(4, 1, At(0.0, -0.5, 0.3)));
    log.events.push_back({5, planning::kEventGripperOpen});
    // A released at (0, -0.4).
    log.pose_questions.push_back(PoseAsked(5, 0, At(0.0, -0.4, 0.05)));
    log.pose_questions.push_back(PoseAsked(6, 0, At(0.3, 0.0, 0.05)));
    log.events.push_back({7, planning::kEventGripperClose});
    log.pose_questions.push_back(PoseAsked(7, 0, At(0.0, -0.4, 0.05)));

    EpisodeTruth::AfterCommand grasp;
    grasp.grasp = true;
    grasp.X_WO = {At(0.3, 0.0, 0.4), truth.objects_W[1].X_WO};
    grasp.out = {false, false};
    grasp.held = 0;
    grasp.X_HO = At(0, 0, 0.2);
    EpisodeTruth::AfterCommand release;
    release.X_WO = {At(0.0, -0.4, 0.05), truth.objects_W[1].X_WO};
    release.out = {false, false};
    truth.history = {grasp, release};
  }
};

std::map<uint64_t, uint8_t> ByQuestion(const std::vector<planning::QuestionLabels>& labels) {
  std::map<uint64_t, uint8_t> out;
  for (const planning::QuestionLabels& l : labels) {
    EXPECT_EQ(l.labels.size(), 1u);
    out[l.question_id] = l.labels.empty() ? 255 : l.labels[0];
  }
  return out;
}

TEST(EpisodeLabels, EachQuestionIsLabelledAgainstTheWorldItWasAskedAbout) {
  Episode e;
  EpisodeLabelStats stats;
  auto labels = LabelEpisode(e.log, e.truth, panda::LinkCollisionModel::BuiltIn(), &stats);
  ASSERT_TRUE(labels.ok()) << labels.status();
  std::map<uint64_t, uint8_t> y = ByQuestion(*labels);
  for (uint64_t id : {0, 1, 3, 4, 5, 6}) ASSERT_TRUE(y.count(id)) << "question " << id;
  EXPECT_EQ(y.at(0), 1);  // the gripper inside A at the start
  EXPECT_EQ(y.at(1), 0);  // A is in the hand
  EXPECT_EQ(y.at(3), 1);  // the true held object on B
  EXPECT_EQ(y.at(4), 0);  // the held object in free air
  EXPECT_TRUE(y.count(2));  // the arm holding it is labelled (per link)
  EXPECT_EQ(y.at(5), 1);  // A where it was put down
  EXPECT_EQ(y.at(6), 0);  // and no longer where it stood
  EXPECT_FALSE(y.count(7));  // after a third command the history does not have
  EXPECT_EQ(stats.late, 1);
  EXPECT_EQ(stats.segments, 3);
  EXPECT_FALSE(stats.history_mismatch);
  EXPECT_EQ(stats.questions, 7);
}

TEST(EpisodeLabels, AHistoryThatDisagreesWithTheEventsLabelsOnlyTheStart) {
  Episode e;
  e.truth.history[0].grasp = false;  // the driver saw a move where the log has a close
  EpisodeLabelStats stats;
  auto labels = LabelEpisode(e.log, e.truth, panda::LinkCollisionModel::BuiltIn(), &stats);
  ASSERT_TRUE(labels.ok()) << labels.status();
  const std::map<uint64_t, uint8_t> y = ByQuestion(*labels);
  EXPECT_EQ(y.size(), 1u);
  EXPECT_EQ(y.at(0), 1);
  EXPECT_TRUE(stats.history_mismatch);
  EXPECT_EQ(stats.late, 7);
}

TEST(EpisodeLabels, WithoutAHistoryOnlyTheStartIsLabelled) {
  Episode e;
  e.truth.history.clear();
  EpisodeLabelStats stats;
  auto labels = LabelEpisode(e.log, e.truth, panda::LinkCollisionModel::BuiltIn(), &stats);
  ASSERT_TRUE(labels.ok()) << labels.status();
  EXPECT_EQ(ByQuestion(*labels).size(), 1u);
  EXPECT_FALSE(stats.history_mismatch);
  EXPECT_EQ(stats.segments, 1);
}

TEST(EpisodeLabels, RefusesAHistoryOfAnotherSetOfObjects) {
  Episode e;
  e.truth.history[1].X_WO.pop_back();
  EXPECT_TRUE(absl::IsInvalidArgument(
      LabelEpisode(e.log, e.truth, panda::LinkCollisionModel::BuiltIn()).status()));
}

}  // namespace
}  // namespace scn::benchmarks
