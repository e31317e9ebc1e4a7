#include "core/training/calibrate.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/model/test_util.h"

namespace scn {
namespace {

EvalReport ReportOf(const std::vector<float>& p, const std::vector<uint8_t>& labels) {
  EvalReport r;
  r.threshold = 0.45;
  for (size_t i = 0; i < p.size(); ++i) {
    QueryPrediction q;
    q.query = static_cast<int32_t>(i);
    q.probability = p[i];
    q.label = labels[i];
    r.predictions.push_back(q);
  }
  // An out-of-volume query is ignored.
  QueryPrediction out;
  out.probability = std::nanf("");
  out.label = 1;
  out.in_volume = 0;
  r.predictions.push_back(out);
  return r;
}

TEST(CalibrateTest, PicksTheMiddleOfTheBestAccuracyRun) {
  // Negatives up to 0.58, positives from 0.70: every threshold in
  // [0.58, 0.69] is perfect; the middle of the run is chosen.
  const EvalReport r = ReportOf({0.1f, 0.3f, 0.58f, 0.7f, 0.8f, 0.95f}, {0, 0, 0, 1, 1, 1});
  auto c = CalibrateThreshold(r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->at_threshold.count, 6);
  EXPECT_DOUBLE_EQ(c->at_threshold.accuracy, 1.0);
  EXPECT_NEAR(c->threshold, 0.64, 0.011);
  EXPECT_NEAR(c->at_previous.accuracy, 5.0 / 6.0, 1e-12);  // 0.58 > 0.45 is a false positive
  EXPECT_EQ(c->curve.size(), 99u);
  EXPECT_TRUE(absl::IsInvalidArgument(CalibrateThreshold(EvalReport()).status()));
}

TEST(CalibrateTest, ThresholdIsStoredInTheModelFile) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 3);
  ASSERT_TRUE(SetModelThreshold(&file, 0.62, R"({"data": "val"})").ok());
  auto loaded = LoadModelFromFile(file, "test");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_DOUBLE_EQ(loaded->config.default_threshold, 0.62);
  const auto meta = nlohmann::json::parse(file.metadata_json);
  EXPECT_DOUBLE_EQ(meta["default_threshold"].get<double>(), 0.62);
  EXPECT_EQ(meta["calibration"]["data"], "val");
  EXPECT_TRUE(absl::IsInvalidArgument(SetModelThreshold(&file, 1.0, "{}")));

  const EvalReport r = ReportOf({0.2f, 0.9f}, {0, 1});
  auto c = CalibrateThreshold(r);
  ASSERT_TRUE(c.ok());
  const std::string png = (std::filesystem::temp_directory_path() / "scn_calibrate_test.png").string();
  ASSERT_TRUE(WriteThresholdCurvePng(png, *c, "test").ok());
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
}

// The planner's operating point travels with the model beside the
// calibrated threshold, which it leaves alone; 0 removes it.
TEST(CalibrateTest, PlannerThresholdIsStoredBesideTheCalibratedOne) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 3);
  ASSERT_TRUE(SetModelThreshold(&file, 0.54, R"({"data": "val"})").ok());
  ASSERT_TRUE(SetModelPlannerThreshold(&file, 0.45, R"({"note": "sweep"})").ok());
  auto loaded = LoadModelFromFile(file, "test");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_DOUBLE_EQ(loaded->config.default_threshold, 0.54);
  EXPECT_DOUBLE_EQ(loaded->config.planner_threshold, 0.45);
  auto meta = nlohmann::json::parse(file.metadata_json);
  EXPECT_EQ(meta["planner_operating_point"]["note"], "sweep");
  EXPECT_EQ(meta["calibration"]["data"], "val");
  for (double bad : {-0.1, 1.0, std::nan("")}) {
    const std::string before = file.metadata_json;
    EXPECT_TRUE(absl::IsInvalidArgument(SetModelPlannerThreshold(&file, bad, "{}"))) << bad;
    EXPECT_EQ(file.metadata_json, before);
  }
  ASSERT_TRUE(SetModelPlannerThreshold(&file, 0, "").ok());
  loaded = LoadModelFromFile(file, "test");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_DOUBLE_EQ(loaded->config.planner_threshold, 0);
  meta = nlohmann::json::parse(file.metadata_json);
  EXPECT_FALSE(meta.contains("planner_operating_point"));
  EXPECT_FALSE(meta["config"].contains("planner_threshold"));
}

TEST(CalibrateTest, PlannerQuestionThresholdsAreStoredInTheConfig) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 5);
  ASSERT_TRUE(SetModelPlannerQuestionThresholds(&file, {{"gripper_pose", 0.6}, {"mppi", 0.35}},
                                                R"({"note": "recorded questions"})")
                  .ok());
  auto loaded = LoadModelFromFile(file, "test");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_DOUBLE_EQ(loaded->config.planner_gripper_threshold, 0.6);
  EXPECT_DOUBLE_EQ(loaded->config.planner_mppi_threshold, 0.35);
  EXPECT_DOUBLE_EQ(loaded->config.planner_configuration_threshold, 0);
  const std::string before = file.metadata_json;
  EXPECT_TRUE(absl::IsInvalidArgument(
      SetModelPlannerQuestionThresholds(&file, {{"grip", 0.6}}, "{}")));
  EXPECT_TRUE(absl::IsInvalidArgument(
      SetModelPlannerQuestionThresholds(&file, {{"mppi", 1.0}}, "{}")));
  EXPECT_EQ(file.metadata_json, before);
  ASSERT_TRUE(
      SetModelPlannerQuestionThresholds(&file, {{"gripper_pose", 0}, {"mppi", 0}}, "{}").ok());
  loaded = LoadModelFromFile(file, "test");
  ASSERT_TRUE(loaded.ok());
  EXPECT_DOUBLE_EQ(loaded->config.planner_gripper_threshold, 0);
  EXPECT_FALSE(nlohmann::json::parse(file.metadata_json)["config"].contains("planner_thresholds"));
}

TEST(CalibrateTest, MetadataPathsBecomeRelativeToTheRunFolder) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 4);
  ASSERT_TRUE(SetModelThreshold(&file, 0.5,
                                R"({"data": "/runs/here/data/val", "grid": "/runs/here",
                                    "other": "/runs/hereafter/x", "list": ["/runs/here/a", 3]})")
                  .ok());
  const auto weights = file.tensors;
  int n = -1;
  ASSERT_TRUE(RelativizeModelPaths(&file, "/runs/here/", &n).ok());
  EXPECT_EQ(n, 2);
  auto meta = nlohmann::json::parse(file.metadata_json);
  EXPECT_EQ(meta["calibration"]["data"], "data/val");
  EXPECT_EQ(meta["calibration"]["grid"], "/runs/here");  // the folder itself is no path under it
  EXPECT_EQ(meta["calibration"]["other"], "/runs/hereafter/x");  // a sibling with a longer name
  EXPECT_EQ(meta["calibration"]["list"][0], "a");
  EXPECT_EQ(meta["calibration"]["list"][1], 3);
  ASSERT_TRUE(LoadModelFromFile(file, "test").ok());
  ASSERT_EQ(file.tensors.size(), weights.size());
  for (size_t t = 0; t < weights.size(); ++t) {
    EXPECT_EQ(file.tensors[t].name, weights[t].name);
    EXPECT_EQ(file.tensors[t].data, weights[t].data) << weights[t].name;
  }
  for (const std::string bad : {"", "relative/dir"}) {
    const std::string before = file.metadata_json;
    EXPECT_TRUE(absl::IsInvalidArgument(RelativizeModelPaths(&file, bad))) << bad;
    EXPECT_EQ(file.metadata_json, before);
  }
}

}  // namespace
}  // namespace scn
