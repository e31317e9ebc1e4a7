// Recorded questions asked again of another scorer: every answer replaced
// by the new scorer's, scenes set in the order the questions were asked.
#include "core/benchmarks/query_rescore.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace scn::benchmarks {
namespace {

// Answers each pose with 0.25 and each configuration with 0.75 plus its
// held flag's worth, and counts what it was given.
class CountingScorer : public planning::ConfigurationScorer {
 public:
  absl::Status SetScene(const float* cloud, int64_t n) override {
    scenes.push_back(n > 0 ? cloud[0] : -1.f);
    return absl::OkStatus();
  }
  absl::StatusOr<planning::ObjectHandle> AddObject(const float*, int64_t n) override {
    objects.push_back(n);
    return planning::ObjectHandle{"o" + std::to_string(objects.size())};
  }
  absl::Status ReleaseObject(const planning::ObjectHandle&) override { return absl::OkStatus(); }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& q,
                                   RobotResult* r) const override {
    held.push_back(q.held.id);
    r->probabilities.assign(q.num_configs, q.held.valid() ? 0.9f : 0.75f);
    r->out_of_volume.assign(q.num_configs, 1);
    r->self_collision.assign(q.num_configs, 0);
    r->within_limits.assign(q.num_configs, 1);
    return absl::OkStatus();
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle&, const float*, int64_t n, float* p,
                                uint8_t* oov) const override {
    for (int64_t i = 0; i < n; ++i) p[i] = 0.25f, oov[i] = 0;
    return absl::OkStatus();
  }
  double threshold() const override { return 0.3; }

  std::vector<float> scenes;
  std::vector<int64_t> objects;
  mutable std::vector<std::string> held;
};

planning::QueryLog MakeLog() {
  planning::QueryLog log;
  log.info_json = R"({"format":"scn-query-log","threshold":0.4})";
  log.scenes.push_back({0, {1.f, 0.f, 0.f}});
  log.scenes.push_back({1, {2.f, 0.f, 0.f, 3.f, 0.f, 0.f}});
  log.objects.push_back({0, "gripper", {0.f, 0.f, 0.f}});
  log.objects.push_back({1, "held", {0.f, 0.f, 0.f, 1.f, 1.f, 1.f}});
  planning::PoseQuestion p;
  p.question_id = 0;
  p.scene_id = 0;
  p.object_id = 0;
  p.index = {0, 1};
  p.poses_B.assign(24, 0.f);
  p.probabilities = {0.9f, 0.9f};
  p.out_of_volume = {1, 1};
  log.pose_questions.push_back(p);
  planning::ConfigQuestion c;
  c.question_id = 1;
  c.scene_id = 0;
  c.index = {0};
  c.joints.assign(7, 0.0);
  c.openings = {0.08};
  c.probabilities = {0.1f};
  c.out_of_volume = {0};
  log.config_questions.push_back(c);
  c.question_id = 2;
  c.scene_id = 1;
  c.held_object_id = 1;
  log.config_questions.push_back(c);
  p.question_id = 3;
  p.scene_id = 1;
  p.object_id = 1;
  log.pose_questions.push_back(p);
  return log;
}

TEST(RescoreQuestions, EveryAnswerIsTheNewScorersAskedInOrder) {
  const planning::QueryLog log = MakeLog();
  CountingScorer scorer;
  auto rescored = RescoreQuestions(log, scorer);
  ASSERT_TRUE(rescored.ok()) << rescored.status();
  // Scene 0 for questions 0 and 1, then scene 1 for 2 and 3: set twice.
  EXPECT_EQ(scorer.scenes, (std::vector<float>{1.f, 2.f}));
  // The gripper, then the held object, each added once.
  EXPECT_EQ(scorer.objects, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(scorer.held, (std::vector<std::string>{"", "o2"}));
  EXPECT_EQ(rescored->pose_questions[0].probabilities, (std::vector<float>{0.25f, 0.25f}));
  EXPECT_EQ(rescored->pose_questions[0].out_of_volume, (std::vector<uint8_t>{0, 0}));
  EXPECT_EQ(rescored->config_questions[0].probabilities, (std::vector<float>{0.75f}));
  EXPECT_EQ(rescored->config_questions[1].probabilities, (std::vector<float>{0.9f}));
  EXPECT_EQ(rescored->config_questions[1].out_of_volume, (std::vector<uint8_t>{1}));
  const nlohmann::json info = nlohmann::json::parse(rescored->info_json);
  EXPECT_DOUBLE_EQ(info["threshold"].get<double>(), 0.3);
  EXPECT_TRUE(info["rescored"].get<bool>());
  // The original is untouched.
  EXPECT_EQ(log.pose_questions[0].probabilities, (std::vector<float>{0.9f, 0.9f}));
}

TEST(RescoreQuestions, AQuestionAboutAnUnknownSceneOrObjectIsRefused) {
  planning::QueryLog log = MakeLog();
  log.pose_questions[1].scene_id = 7;
  CountingScorer scorer;
  EXPECT_TRUE(absl::IsFailedPrecondition(RescoreQuestions(log, scorer).status()));
  log = MakeLog();
  log.config_questions[1].held_object_id = 9;
  EXPECT_TRUE(absl::IsFailedPrecondition(RescoreQuestions(log, scorer).status()));
}

}  // namespace
}  // namespace scn::benchmarks
