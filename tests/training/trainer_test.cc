#include "core/training/trainer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/model/model_file.h"
#include "core/training/collision_net.h"
#include "core/training/evaluate.h"
#include "core/world/synthetic.h"
#include "tests/model/test_util.h"

namespace scn {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("scn_trainer_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

TrainSourceFactory FactoryOver(const std::vector<PairSample>& pairs) {
  return [pairs](int64_t first) -> absl::StatusOr<std::unique_ptr<PairSource>> {
    auto source = std::make_unique<testing::VectorPairSource>(pairs);
    absl::Status st = SkipPairs(*source, first);
    if (!st.ok()) return st;
    return std::unique_ptr<PairSource>(std::move(source));
  };
}

TrainOptions TinyOptions(const std::string& dir) {
  TrainOptions o;
  o.out_dir = dir;
  o.config = testing::TinyConfig();
  o.threads = 2;
  o.progress = false;
  o.seed = 5;
  return o;
}

void ExpectSameTensors(const std::string& a, const std::string& b) {
  auto fa = ReadModelFile(a);
  auto fb = ReadModelFile(b);
  ASSERT_TRUE(fa.ok()) << fa.status();
  ASSERT_TRUE(fb.ok()) << fb.status();
  ASSERT_EQ(fa->tensors.size(), fb->tensors.size());
  for (size_t i = 0; i < fa->tensors.size(); ++i) {
    ASSERT_EQ(fa->tensors[i].data.size(), fb->tensors[i].data.size());
    EXPECT_EQ(0, std::memcmp(fa->tensors[i].data.data(), fb->tensors[i].data.data(),
                             fa->tensors[i].data.size() * sizeof(float)))
        << fa->tensors[i].name;
  }
}

TEST(TrainerTest, OverfitsAHandfulOfSyntheticPairs) {
  const auto pairs = testing::SyntheticPairs(4, 100, 8192, 256, 512);
  TrainOptions o = TinyOptions(FreshDir("overfit"));
  o.batch_pairs = 4;
  o.pairs_per_epoch = 4 * 30;  // 30 steps an epoch
  o.epochs = 6;
  o.learning_rate = 1e-2;
  testing::VectorPairSource val(pairs);
  auto result = Train(o, FactoryOver(pairs), &val);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->history.size(), 6u);
  const EpochRecord& last = result->history.back();
  EXPECT_GE(last.val_accuracy, 0.95) << "train loss " << last.train_loss;
  EXPECT_GT(last.val_ap, 0.95);
  EXPECT_LT(last.train_loss, result->history.front().train_loss);
  // No time limit here: how long it takes is the trainer benchmark's business
  // (TrainerTest.BenchmarkPaperAndCompact, scn train --profile), not a test's.
  // The run directory has everything.
  for (const char* f :
       {"checkpoint.scnckpt", "best.scnmodel", "last.scnmodel", "log.csv", "curves.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / f)) << f;
  }
  std::ifstream csv(fs::path(o.out_dir) / "log.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 7);
  // The best model loads and evaluates to the same accuracy.
  auto model = CollisionNet::Load(result->best_model_path);
  ASSERT_TRUE(model.ok()) << model.status();
  auto meta = LoadModel(result->best_model_path);
  ASSERT_TRUE(meta.ok());
  EXPECT_NE(meta->file.metadata_json.find("queries_seen"), std::string::npos);
  EvalOptions eo;
  eo.progress = false;
  auto report = EvaluateModel(**model, val, eo);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->pairs, 4);
  EXPECT_EQ(report->queries, 4 * 512);
  EXPECT_GT(report->out_of_volume, 0);
  EXPECT_NEAR(report->metrics.average_precision, result->history[result->best_epoch - 1].val_ap,
              1e-6);
  const std::string dir = o.out_dir;
  ASSERT_TRUE(WritePredictionsCsv(dir + "/pred.csv", *report).ok());
  ASSERT_TRUE(WritePrCurvePng(dir + "/pr.png", *report).ok());
  const std::string json = EvalReportJson(*report);
  EXPECT_NE(json.find("by_threshold"), std::string::npos);
  std::ifstream pred(dir + "/pred.csv");
  lines = 0;
  while (std::getline(pred, line)) ++lines;
  EXPECT_EQ(lines, 1 + 4 * 512);
}

TEST(TrainerTest, ResumeContinuesExactly) {
  const auto pairs = testing::SyntheticPairs(3, 200, 4096, 256, 256);
  auto run = [&](const std::string& dir, int epochs, bool resume, int64_t max_steps) {
    TrainOptions o = TinyOptions(dir);
    o.batch_pairs = 2;
    o.pairs_per_epoch = 6;  // 3 steps an epoch; the source wraps mid-batch
    o.epochs = epochs;
    o.resume = resume;
    o.max_steps = max_steps;
    testing::VectorPairSource val(pairs);
    return Train(o, FactoryOver(pairs), &val);
  };
  const std::string straight = FreshDir("straight");
  ASSERT_TRUE(run(straight, 2, false, -1).ok());
  // Stopped at an epoch end, then resumed.
  const std::string split = FreshDir("split");
  ASSERT_TRUE(run(split, 1, false, -1).ok());
  auto resumed = run(split, 2, true, -1);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->history.size(), 2u);
  ExpectSameTensors(straight + "/last.scnmodel", split + "/last.scnmodel");
  // Stopped mid-epoch (step 4 of 6), then resumed.
  const std::string mid = FreshDir("mid");
  ASSERT_TRUE(run(mid, 2, false, 4).ok());
  ASSERT_TRUE(run(mid, 2, true, -1).ok());
  ExpectSameTensors(straight + "/last.scnmodel", mid + "/last.scnmodel");
  ExpectSameTensors(straight + "/checkpoint.scnckpt", mid + "/checkpoint.scnckpt");

  // Misuse.
  EXPECT_TRUE(absl::IsFailedPrecondition(run(straight, 3, false, -1).status()));
  EXPECT_TRUE(absl::IsNotFound(run(FreshDir("empty"), 1, true, -1).status()));
  TrainOptions other = TinyOptions(straight);
  other.resume = true;
  other.batch_pairs = 3;
  other.pairs_per_epoch = 6;
  other.epochs = 3;
  EXPECT_TRUE(absl::IsFailedPrecondition(Train(other, FactoryOver(pairs), nullptr).status()));
  other.batch_pairs = 2;
  other.config = *ModelConfigPreset("compact");
  EXPECT_TRUE(absl::IsFailedPrecondition(Train(other, FactoryOver(pairs), nullptr).status()));
}

TEST(TrainerTest, InitFromStartsAtTheModelsWeights) {
  const auto pairs = testing::SyntheticPairs(2, 300, 4096, 256, 256);
  auto net = CollisionNet::Create(testing::TinyConfig(), 99);
  ASSERT_TRUE(net.ok());
  const std::string init = FreshDir("init") + "/init.scnmodel";
  ASSERT_TRUE((*net)->Save(init).ok());
  TrainOptions o = TinyOptions(FreshDir("warm"));
  o.init_from = init;
  o.learning_rate = 0;  // the weights then stay those of the model file
  o.batch_pairs = 2;
  o.pairs_per_epoch = 2;
  o.epochs = 1;
  auto r = Train(o, FactoryOver(pairs), nullptr);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectSameTensors(init, o.out_dir + "/last.scnmodel");
  // Without it the run starts elsewhere (seed 5, not 99).
  TrainOptions fresh = o;
  fresh.out_dir = FreshDir("fresh");
  fresh.init_from.clear();
  ASSERT_TRUE(Train(fresh, FactoryOver(pairs), nullptr).ok());
  auto a = ReadModelFile(init), b = ReadModelFile(fresh.out_dir + "/last.scnmodel");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(a->tensors[0].data, b->tensors[0].data);
  // Another architecture is refused before training starts.
  TrainOptions bad = TinyOptions(FreshDir("bad"));
  bad.init_from = init;
  bad.config = *ModelConfigPreset("compact");
  EXPECT_TRUE(absl::IsFailedPrecondition(Train(bad, FactoryOver(pairs), nullptr).status()));
}

TEST(TrainerTest, ProfileStepReportsTimes) {
  SyntheticPairOptions so;
  so.scene_points = 4096;
  so.object_points = 256;
  so.queries = 256;
  auto prof = ProfileTrainStep(testing::TinyConfig(), MakeSyntheticPair(1, so), 2, 2, 2);
  ASSERT_TRUE(prof.ok()) << prof.status();
  EXPECT_GT(prof->ms_per_pair_forward, 0);
  EXPECT_GT(prof->ms_per_pair_backward, 0);
  EXPECT_EQ(prof->parameters, NumParameters(testing::TinyConfig()));
}

// The numbers quoted in the report: run with
//   scn_training_test --gtest_also_run_disabled_tests --gtest_filter='*Benchmark*'
TEST(TrainerTest, DISABLED_BenchmarkPaperAndCompact) {
  SyntheticPairOptions so;  // 32768 scene points, 1024 object points, 2048 queries
  const PairSample pair = MakeSyntheticPair(1, so);
  for (const char* name : {"compact", "paper"}) {
    auto prof = ProfileTrainStep(*ModelConfigPreset(name), pair, 2, 3, 2);
    ASSERT_TRUE(prof.ok()) << prof.status();
    std::printf(
        "%s: %lld params, forward %.1f ms/pair, backward+update %.1f ms/pair, total %.1f "
        "ms/pair, input preparation %.1f ms/pair\n",
        name, static_cast<long long>(prof->parameters), prof->ms_per_pair_forward,
        prof->ms_per_pair_backward, prof->ms_per_pair_total, prof->ms_prepare_per_pair);
  }
}

}  // namespace
}  // namespace scn
