#include "core/planning/recording_scorer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/common/random.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/panda_model.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

using testing::FakeScorer;

std::string TempDir(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("scn-recording-" + name + "-" + std::to_string(::getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  return dir;
}

// A fake whose answers vary with every input, so a forwarding slip shows.
void MakeVaried(FakeScorer* f) {
  f->config_probability = [](const double* q, const ConfigurationQuery& query) {
    return static_cast<float>(0.5 + 0.5 * std::sin(3 * q[0] + 2 * q[3] - q[6] + query.X_HO(0, 3)));
  };
  f->pose_probability = [](const Pose& X_BO, const ObjectHandle&) {
    return static_cast<float>(0.5 + 0.5 * std::cos(7 * X_BO.translation().x() + X_BO(1, 0)));
  };
}

std::vector<double> RandomJoints(int64_t Q, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> q(7 * Q);
  for (int64_t i = 0; i < Q; ++i)
    for (int j = 0; j < 7; ++j)
      q[7 * i + j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
  return q;
}

std::vector<float> RandomPoses(int64_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> poses(12 * n);
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond r = Eigen::Quaterniond::UnitRandom();
    Pose X = Pose::Identity();
    X.linear() = r.toRotationMatrix();
    X.translation() = Vec3(rng.Uniform(0.2, 0.8), rng.Uniform(-0.4, 0.4), rng.Uniform(0, 0.3));
    PoseToRow12(X, &poses[12 * i]);
  }
  return poses;
}

void ExpectSameResult(const RobotResult& a, const RobotResult& b) {
  EXPECT_EQ(a.probabilities.size(), b.probabilities.size());
  EXPECT_EQ(0, std::memcmp(a.probabilities.data(), b.probabilities.data(),
                           a.probabilities.size() * sizeof(float)));
  EXPECT_EQ(a.out_of_volume, b.out_of_volume);
  EXPECT_EQ(a.self_collision, b.self_collision);
  EXPECT_EQ(a.within_limits, b.within_limits);
  EXPECT_EQ(a.num_links, b.num_links);
  EXPECT_EQ(0, std::memcmp(a.link_probabilities.data(), b.link_probabilities.data(),
                           a.link_probabilities.size() * sizeof(float)));
  EXPECT_EQ(a.link_out_of_volume, b.link_out_of_volume);
}

TEST(RecordingScorerTest, ForwardsAnswersUnchanged) {
  FakeScorer plain, inner;
  MakeVaried(&plain);
  MakeVaried(&inner);
  RecordingOptions options;
  options.dir = TempDir("forward");
  options.max_configurations_per_call = 16;
  auto rec = RecordingScorer::Create(&inner, options);
  ASSERT_TRUE(rec.ok()) << rec.status();
  RecordingScorer& s = **rec;
  EXPECT_EQ(s.threshold(), plain.threshold());

  const std::vector<float> scene = {0.5f, 0.f, 0.1f, 0.6f, -0.1f, 0.f};
  ASSERT_TRUE(plain.SetScene(scene.data(), 2).ok());
  ASSERT_TRUE(s.SetScene(scene.data(), 2).ok());
  auto a = plain.AddObject(scene.data(), 2);
  auto b = s.AddObject(scene.data(), 2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->id, b->id);

  const std::vector<float> poses = RandomPoses(300, 3);
  std::vector<float> p1(300), p2(300);
  std::vector<uint8_t> o1(300), o2(300);
  ASSERT_TRUE(plain.ScoreObjectPoses(*a, poses.data(), 300, p1.data(), o1.data()).ok());
  ASSERT_TRUE(s.ScoreObjectPoses(*b, poses.data(), 300, p2.data(), o2.data()).ok());
  EXPECT_EQ(0, std::memcmp(p1.data(), p2.data(), p1.size() * sizeof(float)));
  EXPECT_EQ(o1, o2);

  const std::vector<double> q = RandomJoints(200, 4);
  const std::vector<double> openings(200, 0.03);
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 200;
  query.openings = openings.data();
  query.num_openings = 200;
  query.held = *a;
  query.X_HO = Pose(Eigen::Translation3d(0.01, 0, 0.1));
  query.return_links = true;
  RobotResult r1, r2;
  ASSERT_TRUE(plain.ScoreConfigurations(query, &r1).ok());
  ASSERT_TRUE(s.ScoreConfigurations(query, &r2).ok());
  ExpectSameResult(r1, r2);

  // Errors are the inner scorer's, the result untouched.
  query.held = ObjectHandle{"missing"};
  RobotResult before = r2;
  EXPECT_EQ(s.ScoreConfigurations(query, &r2).code(), absl::StatusCode::kNotFound);
  ExpectSameResult(before, r2);
  EXPECT_EQ(
      s.ScoreObjectPoses(ObjectHandle{"missing"}, poses.data(), 1, p2.data(), o2.data()).code(),
      absl::StatusCode::kNotFound);
  EXPECT_TRUE(s.ReleaseObject(*b).ok());
  EXPECT_EQ(s.ReleaseObject(*b).code(), absl::StatusCode::kNotFound);
  ASSERT_TRUE(s.Close().ok());
  // After Close the scorer still answers, unrecorded.
  ASSERT_TRUE(s.SetScene(scene.data(), 2).ok());
  EXPECT_EQ(s.counts().scenes, 1);
}

TEST(RecordingScorerTest, RecordsQuestionsKindsAndAnswers) {
  FakeScorer inner;
  MakeVaried(&inner);
  RecordingOptions options;
  options.dir = TempDir("records");
  options.max_poses_per_call = 8;
  options.max_configurations_per_call = 32;
  options.seed = 11;
  auto rec = RecordingScorer::Create(&inner, options);
  ASSERT_TRUE(rec.ok()) << rec.status();
  RecordingScorer& s = **rec;

  const std::vector<float> scene0 = {0.5f, 0.f, 0.1f, 0.6f, -0.1f, 0.f};
  const std::vector<float> scene1 = {0.4f, 0.2f, 0.0f};
  const std::vector<float> cloud_O = {0.01f, 0.f, 0.f, -0.01f, 0.f, 0.f};
  ASSERT_TRUE(s.SetScene(scene0.data(), 2).ok());
  auto gripper = s.AddObject(cloud_O.data(), 2);
  ASSERT_TRUE(gripper.ok());

  // Grasp selection's batch: per candidate the grasp, then 3 approach poses.
  QuestionKinds grasp;
  grasp.poses = {QuestionKind::kGripperAtGrasp, QuestionKind::kGripperApproach,
                 QuestionKind::kGripperApproach, QuestionKind::kGripperApproach};
  grasp.configurations = {QuestionKind::kArmAtGrasp};
  TagQuestions(&s, grasp);
  const std::vector<float> poses = RandomPoses(6, 5);
  std::vector<float> p(6);
  std::vector<uint8_t> oov(6);
  ASSERT_TRUE(s.ScoreObjectPoses(*gripper, poses.data(), 6, p.data(), oov.data()).ok());

  // An MPPI call: 1000 configurations, 32 recorded.
  ASSERT_TRUE(s.SetScene(scene1.data(), 1).ok());
  s.SetQuestionKind(QuestionKind::kMppiRollouts);
  const std::vector<double> q = RandomJoints(1000, 6);
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = 1000;
  const double opening = 0.02;
  query.openings = &opening;
  query.num_openings = 1;
  query.held = *gripper;
  query.X_HO = Pose(Eigen::Translation3d(0, 0, 0.1));
  query.self_collision = false;
  RobotResult r;
  ASSERT_TRUE(s.ScoreConfigurations(query, &r).ok());
  const RecordingScorer::Counts counts = s.counts();
  EXPECT_EQ(counts.scenes, 2);
  EXPECT_EQ(counts.objects, 1);
  EXPECT_EQ(counts.questions, 2);
  EXPECT_EQ(counts.items_asked, 1006);
  EXPECT_EQ(counts.items_recorded, 6 + 32);
  ASSERT_TRUE(s.Close().ok());

  auto log = ReadQueryLog(s.path());
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_FALSE(log->truncated);
  EXPECT_NE(log->info_json.find("\"max_configurations_per_call\":32"), std::string::npos);
  ASSERT_EQ(log->scenes.size(), 2u);
  EXPECT_EQ(log->scenes[0].cloud_B, scene0);
  EXPECT_EQ(log->scenes[1].scene_id, 1u);
  EXPECT_EQ(log->scenes[1].cloud_B, scene1);
  ASSERT_EQ(log->objects.size(), 1u);
  EXPECT_EQ(log->objects[0].cloud_O, cloud_O);
  EXPECT_EQ(log->objects[0].handle, gripper->id);

  ASSERT_EQ(log->pose_questions.size(), 1u);
  const PoseQuestion& pq = log->pose_questions[0];
  EXPECT_EQ(pq.question_id, 0u);
  EXPECT_EQ(pq.scene_id, 0u);
  EXPECT_EQ(pq.num_asked, 6u);
  ASSERT_EQ(pq.index.size(), 6u);
  const std::vector<uint8_t> pose_kinds = {1, 2, 2, 2, 1, 2};
  EXPECT_EQ(pq.kinds, pose_kinds);
  EXPECT_EQ(pq.poses_B, poses);
  EXPECT_EQ(pq.probabilities, p);

  ASSERT_EQ(log->config_questions.size(), 1u);
  const ConfigQuestion& cq = log->config_questions[0];
  EXPECT_EQ(cq.question_id, 1u);
  EXPECT_EQ(cq.scene_id, 1u);
  EXPECT_EQ(cq.held_object_id, 0);
  EXPECT_FALSE(cq.self_collision);
  EXPECT_TRUE(cq.X_HO.isApprox(query.X_HO));
  EXPECT_EQ(cq.num_asked, 1000u);
  ASSERT_EQ(cq.index.size(), 32u);
  for (size_t k = 0; k < cq.index.size(); ++k) {
    if (k > 0) {
      EXPECT_LT(cq.index[k - 1], cq.index[k]);
    }
    const uint32_t i = cq.index[k];
    ASSERT_LT(i, 1000u);
    EXPECT_EQ(cq.kinds[k], static_cast<uint8_t>(QuestionKind::kMppiRollouts));
    for (int j = 0; j < 7; ++j) EXPECT_EQ(cq.joints[7 * k + j], q[7 * i + j]);
    EXPECT_EQ(cq.openings[k], opening);
    EXPECT_EQ(cq.probabilities[k], r.probabilities[i]);
    EXPECT_EQ(cq.within_limits[k], r.within_limits[i]);
  }

  // The same seed draws the same items; another seed others.
  FakeScorer inner2;
  MakeVaried(&inner2);
  for (uint64_t seed : {11u, 12u}) {
    options.dir = TempDir("records-again");
    options.seed = seed;
    auto again = RecordingScorer::Create(&inner2, options);
    ASSERT_TRUE(again.ok());
    ASSERT_TRUE((*again)->SetScene(scene0.data(), 2).ok());
    auto g = (*again)->AddObject(cloud_O.data(), 2);
    ASSERT_TRUE((*again)->ScoreObjectPoses(*g, poses.data(), 6, p.data(), oov.data()).ok());
    query.held = *g;
    ASSERT_TRUE((*again)->ScoreConfigurations(query, &r).ok());
    ASSERT_TRUE((*again)->Close().ok());
    auto log2 = ReadQueryLog((*again)->path());
    ASSERT_TRUE(log2.ok());
    if (seed == 11) {
      EXPECT_EQ(log2->config_questions[0].index, cq.index);
    } else {
      EXPECT_NE(log2->config_questions[0].index, cq.index);
    }
  }
}

TEST(QueryLogTest, RefusesCorruptionReadsTruncation) {
  FakeScorer inner;
  RecordingOptions options;
  options.dir = TempDir("corrupt");
  auto rec = RecordingScorer::Create(&inner, options);
  ASSERT_TRUE(rec.ok());
  const std::vector<float> scene = {0.5f, 0.f, 0.1f};
  ASSERT_TRUE((*rec)->SetScene(scene.data(), 1).ok());
  auto object = (*rec)->AddObject(scene.data(), 1);
  ASSERT_TRUE(object.ok());
  ASSERT_TRUE((*rec)->Close().ok());
  const std::string path = (*rec)->path();
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto write = [&](const std::string& b) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  };

  // A killed writer: the last record cut short reads as truncated.
  write(bytes.substr(0, bytes.size() - 3));
  auto cut = ReadQueryLog(path);
  ASSERT_TRUE(cut.ok()) << cut.status();
  EXPECT_TRUE(cut->truncated);
  EXPECT_EQ(cut->scenes.size(), 1u);
  EXPECT_TRUE(cut->objects.empty());

  // A flipped byte inside a record fails its CRC.
  std::string flipped = bytes;
  flipped[bytes.size() - 10] ^= 0x40;
  write(flipped);
  EXPECT_EQ(ReadQueryLog(path).status().code(), absl::StatusCode::kDataLoss);

  std::string version = bytes;
  version[8] = 9;
  write(version);
  EXPECT_EQ(ReadQueryLog(path).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadQueryLog(path + ".none").status().code(), absl::StatusCode::kNotFound);
}

// The cost of recording on the caller's thread for an MPPI-sized call
// (its rollouts x horizon configurations), printed for the log.
TEST(RecordingScorerTest, OverheadOnAnMppiCall) {
  FakeScorer plain, inner;
  RecordingOptions options;
  options.dir = TempDir("overhead");
  auto rec = RecordingScorer::Create(&inner, options);
  ASSERT_TRUE(rec.ok());
  std::vector<float> scene(3 * 20000, 0.1f);
  ASSERT_TRUE(plain.SetScene(scene.data(), 20000).ok());
  const auto t_scene = std::chrono::steady_clock::now();
  for (int c = 0; c < 20; ++c) ASSERT_TRUE((*rec)->SetScene(scene.data(), 20000).ok());
  const double scene_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_scene)
          .count() /
      20;
  const int64_t Q = 64 * 20;
  const std::vector<double> q = RandomJoints(Q, 8);
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = Q;
  RobotResult r;
  auto time = [&](const ConfigurationScorer& s) {
    const int calls = 200;
    const auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) EXPECT_TRUE(s.ScoreConfigurations(query, &r).ok());
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
               .count() /
           calls;
  };
  time(plain);
  time(**rec);
  const double plain_us = time(plain), recorded_us = time(**rec);
  ASSERT_TRUE((*rec)->Close().ok());
  std::printf(
      "recording overhead: %.1f us per %lld-configuration call (%.1f us plain, %.1f recorded, "
      "64 recorded), %.1f us per 20,000-point SetScene\n",
      recorded_us - plain_us, static_cast<long long>(Q), plain_us, recorded_us, scene_us);
  // Generous: the copy of 64 items and a queue push, far under a millisecond.
  EXPECT_LT(recorded_us - plain_us, 1000.0);
}

}  // namespace
}  // namespace scn::planning
