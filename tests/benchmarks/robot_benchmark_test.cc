#include "core/benchmarks/robot_benchmark.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/benchmarks/methods.h"
#include "core/benchmarks/robot_configs.h"
#include "core/robot/kinematics.h"
#include "core/robot/self_collision.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {
namespace {

using panda::kNumLearnedLinks;

constexpr int kHandSlot = 7;  // kLearnedLinks order: link1..link7, hand, fingers
constexpr double kReady[panda::kNumJoints] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};

RobotConfig Config(const double* q, double opening = 0.04) {
  RobotConfig c;
  c.q = Eigen::Map<const panda::JointVector>(q);
  c.opening = opening;
  return c;
}

// The hand pose in M of `c` with the base at X_MB.
Pose HandPose(const Pose& X_MB, const RobotConfig& c) {
  return X_MB * panda::ForwardKinematics(c.q, c.opening)[static_cast<int>(panda::Frame::kHand)];
}

// A table and a solid box of edge `size` centred at p_M.
CollisionScene SceneWithBox(const Vec3& p_M, double size) {
  CollisionScene scene;
  scene.SetTable(1.0, 1.6);
  Pose X_MO = Pose::Identity();
  X_MO.translation() = p_M;
  scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3::Constant(size))), X_MO);
  return scene;
}

void ExpectHandInBoxCollidesAndFarBoxIsFree(const panda::LinkCollisionModel& links) {
  const RobotGroundTruth truth(links);
  const Pose X_MB = DefaultRobotBasePose();
  const RobotConfig ready = Config(kReady);
  // The hand and fingers lie wholly inside a 30 cm box: no triangle crosses,
  // so only the containment rule can see it.
  const Vec3 p_hand = HandPose(X_MB, ready) * Vec3(0, 0, 0.06);
  uint8_t labels[kNumLearnedLinks + 1] = {};
  truth.Label(SceneWithBox(p_hand, 0.30), X_MB, ready, nullptr, Pose::Identity(), labels);
  EXPECT_EQ(labels[kHandSlot], 1);
  EXPECT_EQ(labels[8], 1);  // left finger
  EXPECT_EQ(labels[9], 1);  // right finger
  EXPECT_EQ(labels[0], 0);  // link1 stays by the base, far from the box

  // The same box moved 0.4 m to the side: every link is free.
  truth.Label(SceneWithBox(p_hand + Vec3(0, 0.6, 0), 0.30), X_MB, ready, nullptr,
              Pose::Identity(), labels);
  for (int l = 0; l < kNumLearnedLinks; ++l) EXPECT_EQ(labels[l], 0) << "link slot " << l;

  // The arm straight up (zero configuration) beside the table, a box on the
  // table: high above everything, free.
  const double zero[panda::kNumJoints] = {};
  truth.Label(SceneWithBox(Vec3(0, 0, 0.1), 0.2), X_MB, Config(zero), nullptr,
              Pose::Identity(), labels);
  for (int l = 0; l < kNumLearnedLinks; ++l) EXPECT_EQ(labels[l], 0) << "link slot " << l;
}

TEST(RobotGroundTruthTest, BuiltInLinksHandInBoxCollidesArmAboveTableIsFree) {
  ExpectHandInBoxCollidesAndFarBoxIsFree(panda::LinkCollisionModel::BuiltIn());
}

TEST(RobotGroundTruthTest, MeshLinksHandInBoxCollidesArmAboveTableIsFree) {
  const std::string dir = std::string(SCN_SHARED_DIR) + "/assets/franka_panda";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no Panda meshes at " << dir;
  auto links = panda::LinkCollisionModel::LoadMeshDirectory(dir);
  ASSERT_TRUE(links.ok()) << links.status();
  ExpectHandInBoxCollidesAndFarBoxIsFree(*links);
}

TEST(RobotGroundTruthTest, HeldObjectIsLabelledAtItsGrasp) {
  const panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();
  const RobotGroundTruth truth(links);
  const Pose X_MB = DefaultRobotBasePose();
  const RobotConfig ready = Config(kReady);
  // A 4 cm cube at the TCP, between the fingers.
  const auto held = CollisionMesh::Create(MakeBoxMesh(Vec3::Constant(0.04)));
  Pose X_HO = Pose::Identity();
  X_HO.translation() = Vec3(0, 0, panda::kTcpOffset);
  const Vec3 p_tcp = HandPose(X_MB, ready) * X_HO.translation();
  uint8_t labels[kNumLearnedLinks + 1] = {};
  // A 2 cm slab whose top lies 1.5 cm below the TCP (the hand points down in
  // the ready pose): the held cube (2 cm below the TCP) reaches 5 mm into
  // it, the finger pads (which end 9.5 mm past the TCP) stay clear.
  CollisionScene scene;
  Pose X_MS = Pose::Identity();
  X_MS.translation() = p_tcp - Vec3(0, 0, 0.025);
  scene.AddObject(CollisionMesh::Create(MakeBoxMesh(Vec3(0.3, 0.3, 0.02))), X_MS);
  truth.Label(scene, X_MB, ready, held.get(), X_HO, labels);
  EXPECT_EQ(labels[kNumLearnedLinks], 1);
  for (int l = 0; l < kNumLearnedLinks; ++l) EXPECT_EQ(labels[l], 0) << "link slot " << l;
}

TEST(RobotMetricsTest, CountsAndRatesAtTheThreshold) {
  const float scores[] = {0.9f, 0.3f, 0.6f, 0.1f, 0.45f};
  const uint8_t labels[] = {1, 1, 0, 0, 1};
  const RobotMetrics m = ComputeRobotMetrics(scores, labels, 5, 0.4);
  EXPECT_EQ(m.tp, 2);
  EXPECT_EQ(m.fn, 1);
  EXPECT_EQ(m.fp, 1);
  EXPECT_EQ(m.tn, 1);
  EXPECT_DOUBLE_EQ(m.accuracy, 0.6);
  EXPECT_DOUBLE_EQ(m.precision, 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.false_free_rate, 1.0 / 3);
  // Ranked 0.9+ 0.6- 0.45+ 0.3+ 0.1-: precision at the positives 1, 2/3, 3/4.
  EXPECT_NEAR(m.average_precision, (1.0 + 2.0 / 3 + 0.75) / 3, 1e-9);
}

TEST(RobotConfigSamplerTest, ConfigurationsReachTheVolumeAndAreDeterministic) {
  const panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();
  auto sampler = RobotConfigSampler::Create(links, {});
  ASSERT_TRUE(sampler.ok()) << sampler.status();
  const panda::SelfCollisionChecker self;
  for (ConfigKind kind : {ConfigKind::kIk, ConfigKind::kRandom}) {
    Rng a(5), b(5);
    auto first = (*sampler)->Sample(kind, 8, a);
    auto second = (*sampler)->Sample(kind, 8, b);
    ASSERT_TRUE(first.ok()) << first.status();
    ASSERT_TRUE(second.ok()) << second.status();
    ASSERT_EQ(first->size(), 8u);
    for (size_t i = 0; i < first->size(); ++i) {
      const RobotConfig& c = (*first)[i];
      EXPECT_EQ(c.kind, kind);
      EXPECT_TRUE(panda::WithinLimits(c.q));
      EXPECT_TRUE((*sampler)->Reaches(c.q, c.opening));
      EXPECT_FALSE(self.Check(c.q).in_collision);
      EXPECT_EQ(c.q, (*second)[i].q);
    }
  }
  // A base 3 m away cannot reach the scene.
  ConfigSamplerOptions far;
  far.X_MB.translation() = Vec3(-3.5, 0, 0);
  far.max_draws = 20;
  auto unreachable = RobotConfigSampler::Create(links, far);
  ASSERT_TRUE(unreachable.ok());
  Rng rng(1);
  EXPECT_TRUE(absl::IsResourceExhausted((*unreachable)->Sample(ConfigKind::kRandom, 1, rng).status()));
}

RobotBenchmarkOptions TinyOptions() {
  RobotBenchmarkOptions o;
  o.scenes = 1;
  o.ik_configs = 6;
  o.random_configs = 6;
  o.seed = 11;
  o.render.scene.min_objects = 4;
  o.render.scene.max_objects = 6;
  o.points_per_link = 256;
  o.held_object_points = 256;
  o.progress = false;
  return o;
}

TEST(RobotBenchmarkTest, TinySeededRunIsConsistentAndDeterministic) {
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok()) << set.status();
  auto methods = MakeRobotMethods({"mc-sdf-object", "mc-sdf-scene"}, nullptr, **set);
  ASSERT_TRUE(methods.ok()) << methods.status();
  ASSERT_EQ(methods->size(), 2u);
  EXPECT_EQ((*methods)[0].name, "mc-sdf-scene");  // RobotMethodNames order

  auto r = RunRobotBenchmark(TinyOptions(), *methods);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->scenes, 1);
  EXPECT_EQ(r->configs, 12);
  for (int s = 0; s < kNumRobotSubsets; ++s) EXPECT_EQ(r->subset_configs[s], 3) << s;
  // Every learned link of every configuration, plus the held objects.
  EXPECT_EQ(r->links + r->links_out_of_volume, 12 * kNumLearnedLinks + 6);
  EXPECT_GT(r->colliding_configs, 0);
  EXPECT_LT(r->colliding_configs, r->configs);
  EXPECT_LE(r->unseen_colliding_configs, r->colliding_configs);
  EXPECT_EQ(r->colliding_below_volume + r->colliding_above_volume + r->colliding_beside_volume,
            r->colliding_links_out_of_volume);
  for (const RobotMethodResult& m : r->methods) {
    EXPECT_TRUE(m.threshold_is_default);
    EXPECT_EQ(m.configs.count, r->configs);
    EXPECT_EQ(m.configs.positives, r->colliding_configs);
    EXPECT_EQ(m.configs.tp + m.configs.fp + m.configs.tn + m.configs.fn, r->configs);
    EXPECT_EQ(m.links.count, r->links);
    EXPECT_EQ(m.links.positives, r->colliding_links);
    int64_t subset_total = 0;
    for (const RobotMetrics& s : m.subsets) subset_total += s.count;
    EXPECT_EQ(subset_total, r->configs);
    EXPECT_GT(m.us_per_config, 0);
  }

  auto again = RunRobotBenchmark(TinyOptions(), *methods);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->config_labels, r->config_labels);
  EXPECT_EQ(again->link_labels, r->link_labels);
  EXPECT_EQ(again->methods[0].config_probabilities, r->methods[0].config_probabilities);

  const nlohmann::json j = nlohmann::json::parse(RobotBenchmarkJson(*r));
  EXPECT_EQ(j["configs"], 12);
  ASSERT_EQ(j["methods"].size(), 2u);
  EXPECT_EQ(j["methods"][1]["name"], "mc-sdf-object");
  const std::string md = RobotBenchmarkMarkdown(*r);
  EXPECT_NE(md.find("| mc-sdf-scene |"), std::string::npos);
  EXPECT_NE(md.find("colliding called free"), std::string::npos);
  const std::string png = ::testing::TempDir() + "/robot_benchmark.png";
  EXPECT_TRUE(WriteRobotBenchmarkPlot(*r, png).ok());
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
}

TEST(RobotBenchmarkTest, RejectsBadOptionsAndUnknownMethods) {
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok());
  EXPECT_TRUE(absl::IsInvalidArgument(MakeRobotMethods({"mc-fcl-full"}, nullptr, **set).status()));
  EXPECT_TRUE(absl::IsInvalidArgument(MakeRobotMethods({"learned"}, nullptr, **set).status()));
  auto methods = MakeRobotMethods({"mc-sdf-scene"}, nullptr, **set);
  ASSERT_TRUE(methods.ok());
  RobotBenchmarkOptions o = TinyOptions();
  o.held_fraction = 1.5;
  EXPECT_TRUE(absl::IsInvalidArgument(RunRobotBenchmark(o, *methods).status()));
  o = TinyOptions();
  o.ik_configs = o.random_configs = 0;
  EXPECT_TRUE(absl::IsInvalidArgument(RunRobotBenchmark(o, *methods).status()));
  EXPECT_TRUE(absl::IsInvalidArgument(RunRobotBenchmark(TinyOptions(), {}).status()));
}

}  // namespace
}  // namespace scn::benchmarks
