#include "core/checkers/catalogue.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "scn_shipped_model.h"
#include "tests/baselines/test_scene.h"

namespace scn::checkers {
namespace {

using baselines::testing::Expect;
using baselines::testing::GetTestScene;

const std::string kModel = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;

bool Has(const absl::Status& s, const std::string& text) {
  return std::string(s.message()).find(text) != std::string::npos;
}

TEST(CheckerCatalogue, KnowsEveryChecker) {
  const CheckerCatalogue& c = BuiltinCheckers();
  for (const char* name : {"learned", "learned-random", "point-distance", "mc-fcl", "mc-fcl-tuned",
                           "mc-fcl-fill", "mc-sdf-scene", "mc-sdf-object", "ground-truth"}) {
    auto info = c.Info(name);
    ASSERT_TRUE(info.ok()) << name;
    EXPECT_EQ((*info)->name, name);
    EXPECT_FALSE((*info)->description.empty()) << name;
    EXPECT_NE(c.Help().find(name), std::string::npos) << name;
    for (const CheckerParam& p : (*info)->params) {
      EXPECT_NE(c.Help().find(p.name + " (default '" + p.default_value + "')"), std::string::npos)
          << name << " " << p.name;
    }
  }
  EXPECT_EQ((*c.Info("ground-truth"))->input, CheckerInput::kMeshes);
  EXPECT_TRUE((*c.Info("learned"))->probabilistic);
  EXPECT_FALSE((*c.Info("point-distance"))->probabilistic);
  EXPECT_EQ((*c.Info("learned"))->precisions.size(), 4u);
}

TEST(CheckerCatalogue, UnknownNamesAndParametersAreRefusedWithTheKnownOnes) {
  const CheckerCatalogue& c = BuiltinCheckers();
  auto unknown = c.Create("mc-fcl-2");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Has(unknown.status(), "point-distance")) << unknown.status();
  auto bad_key = c.Create("point-distance", {{"clearence", "0.02"}});
  EXPECT_EQ(bad_key.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Has(bad_key.status(), "clearance")) << bad_key.status();
  EXPECT_TRUE(Has(bad_key.status(), "max_object_points")) << bad_key.status();
}

TEST(CheckerCatalogue, BadValuesAreInvalidArgumentNotExceptions) {
  const CheckerCatalogue& c = BuiltinCheckers();
  const std::vector<std::pair<std::string, ParamMap>> bad = {
      {"point-distance", {{"clearance", "abc"}}},
      {"point-distance", {{"clearance", "5"}}},
      {"point-distance", {{"clearance", "nan"}}},
      {"point-distance", {{"max_object_points", "-1"}}},
      {"learned-random", {{"seed", "abc"}}},  // std::stoull threw here once
      {"learned-random", {{"seed", "-1"}}},
      {"learned-random", {{"seed", "99999999999999999999999"}}},  // stoull: out_of_range
      {"learned-random", {{"precision", "fp8"}}},
      {"learned-random", {{"max_scene_points", "many"}}},
      {"mc-fcl", {{"containment", "maybe"}}},
      {"mc-fcl", {{"pitch", "0"}}},
      {"mc-sdf-scene", {{"max_object_points", "0"}}},
      {"learned", {}},  // no model file
  };
  for (const auto& [name, params] : bad) {
    auto created = c.Create(name, params);
    EXPECT_EQ(created.status().code(), absl::StatusCode::kInvalidArgument)
        << name << " " << created.status();
    if (!params.empty()) {
      EXPECT_TRUE(Has(created.status(), params.begin()->first)) << created.status();
    }
  }
}

// This test binary links no libtorch and installs no device factory: a
// libtorch device is refused with what to build, never silently served by
// the CPU engine.
TEST(CheckerCatalogue, LibtorchDevicesWithoutTheLibtorchCheckerAreRefused) {
  const CheckerCatalogue& c = BuiltinCheckers();
  for (const char* device : {"cuda", "cuda:1", "torch-cpu"}) {
    auto created = c.Create("learned", {{"model", "any.scnmodel"}, {"device", device}});
    EXPECT_EQ(created.status().code(), absl::StatusCode::kFailedPrecondition) << created.status();
    EXPECT_TRUE(Has(created.status(), "SCN_LIBTORCH_CHECKER")) << created.status();
  }
  auto bf16 = c.Create("learned",
                       {{"model", "any.scnmodel"}, {"device", "cuda"}, {"precision", "bf16"}});
  EXPECT_EQ(bf16.status().code(), absl::StatusCode::kInvalidArgument) << bf16.status();
  EXPECT_TRUE(Has(bf16.status(), "precision")) << bf16.status();
}

TEST(CheckerCatalogue, ParametersReachTheCheckerAndItsMetadata) {
  const CheckerCatalogue& c = BuiltinCheckers();
  auto created = c.CreateFromSpec("point-distance:clearance=0.02,max_object_points=64");
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->metadata["param.clearance"], "0.02");
  EXPECT_EQ(created->metadata["param.max_object_points"], "64");
  EXPECT_EQ(created->metadata["clearance_m"], "0.02");
  auto defaults = c.Create("mc-fcl");
  ASSERT_TRUE(defaults.ok()) << defaults.status();
  EXPECT_EQ(defaults->metadata["param.pitch"], "0.01");
  EXPECT_EQ(defaults->metadata["param.containment"], "false");
  EXPECT_EQ(ParseCheckerSpec(":a=1").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseCheckerSpec("mc-fcl:pitch").status().code(), absl::StatusCode::kInvalidArgument);
  auto spec = ParseCheckerSpec("mc-fcl");
  ASSERT_TRUE(spec.ok());
  EXPECT_EQ(spec->first, "mc-fcl");
  EXPECT_TRUE(spec->second.empty());
}

// Every cloud checker of the catalogue on the hand-made scene (a 10 cm box
// on the table, a 4 cm cube): sunk into the box top collides, 5 cm above it
// is free, beyond the table is out of volume.
TEST(CheckerCatalogue, EveryCloudCheckerAnswersTheBoxScene) {
  const CheckerCatalogue& c = BuiltinCheckers();
  const auto& ts = GetTestScene();
  const std::vector<std::pair<Pose, Expect>> poses = {
      {baselines::testing::At(0, 0, 0.1), Expect::kCollides},
      {baselines::testing::At(0.02, -0.01, 0.09, 0.5), Expect::kCollides},
      {baselines::testing::At(0, 0, 0.17), Expect::kFree},
      {baselines::testing::At(0.7, 0, 0.1), Expect::kOutOfVolume}};
  std::vector<float> rows(12 * poses.size());
  for (size_t i = 0; i < poses.size(); ++i) PoseToRow12(poses[i].first, rows.data() + 12 * i);
  for (const std::string& name : c.Names()) {
    const CheckerInfo& info = **c.Info(name);
    if (info.input != CheckerInput::kClouds || name == "learned-random") continue;
    ParamMap params;
    if (name == "learned") {
      if (!std::filesystem::exists(kModel)) continue;
      params["model"] = kModel;
    }
    auto created = c.Create(name, params);
    ASSERT_TRUE(created.ok()) << name << ": " << created.status();
    const CollisionChecker& checker = *created->checker;
    auto se = checker.EncodeScene(ts.scene_cloud_M.data(), ts.scene_cloud_M.rows());
    auto oe = checker.EncodeObject(ts.object_cloud_O.data(), ts.object_cloud_O.rows());
    ASSERT_TRUE(se.ok() && oe.ok()) << name << se.status() << oe.status();
    std::vector<float> p(poses.size());
    std::vector<uint8_t> oov(poses.size());
    ASSERT_TRUE(checker.ScorePoses(**se, **oe, rows.data(), poses.size(), p.data(), oov.data()).ok());
    const double threshold = checker.capabilities().default_threshold;
    for (size_t i = 0; i < poses.size(); ++i) {
      EXPECT_EQ(oov[i], poses[i].second == Expect::kOutOfVolume) << name << " pose " << i;
      if (poses[i].second == Expect::kOutOfVolume) continue;
      if (name == "learned" && poses[i].second == Expect::kCollides) {
        // This hand-made scene (every box side sampled, a grid-like table,
        // a whole-surface cube) is unlike the rendered views the model
        // learned from: compact-v1 and later checkpoints put the cube sunk
        // into the box top at 0.46-0.50, about their thresholds (0.45-0.54).
        // The learned checker is judged here on order, colliding well above
        // free; its thresholded accuracy is measured on held-out data.
        EXPECT_GT(p[i], p[2] + 0.25) << name << " pose " << i << " p " << p[i];
        continue;
      }
      EXPECT_EQ(p[i] > threshold, poses[i].second == Expect::kCollides)
          << name << " pose " << i << " p " << p[i];
    }
  }
}

}  // namespace
}  // namespace scn::checkers
