// The learned checker on a libtorch device against the torch-free engine:
// same model file, same inputs, so the same answers. These run on libtorch's
// CPU device here; on a machine whose libtorch has CUDA the CUDA test runs
// too (elsewhere it checks the clear refusal).
#include "core/checkers/torch_checker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/checkers/catalogue.h"
#include "core/checkers/torch_learned.h"
#include "core/engine/learned_checker.h"
#include "tests/engine/learned_test_util.h"

namespace scn {
namespace {

using testing_util::CompactModelPath;
using testing_util::Pair;
using testing_util::RandomPoses;

struct Answers {
  std::vector<float> p;
  std::vector<uint8_t> oov;
};

// Encodes the pair's clouds with `checker` and scores `poses`.
Answers ScorePair(const CollisionChecker& checker, const PairSample& pair,
                  const std::vector<float>& poses) {
  const int64_t n = static_cast<int64_t>(poses.size() / 12);
  Answers a{std::vector<float>(n, -1.0f), std::vector<uint8_t>(n, 7)};
  auto scene = checker.EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker.EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  EXPECT_TRUE(scene.ok()) << scene.status();
  EXPECT_TRUE(object.ok()) << object.status();
  if (!scene.ok() || !object.ok()) return a;
  const absl::Status st =
      checker.ScorePoses(**scene, **object, poses.data(), n, a.p.data(), a.oov.data());
  EXPECT_TRUE(st.ok()) << st;
  return a;
}

// Largest |dp| over in-volume poses; flags must agree exactly and
// out-of-volume poses score 0 on both.
double MaxDifference(const Answers& got, const Answers& want) {
  double max_err = 0;
  for (size_t i = 0; i < got.p.size(); ++i) {
    EXPECT_EQ(got.oov[i], want.oov[i]) << "pose " << i;
    if (got.oov[i]) {
      EXPECT_EQ(got.p[i], 0.0f) << "pose " << i;
      continue;
    }
    max_err = std::max(max_err, std::abs(double(got.p[i]) - want.p[i]));
  }
  return max_err;
}

std::unique_ptr<TorchLearnedChecker> LoadTorch(const std::string& device,
                                               int64_t max_scene_points = 0,
                                               int64_t max_batch_rows = 262'144) {
  TorchCheckerOptions options;
  options.device = device;
  options.max_scene_points = max_scene_points;
  options.max_batch_rows = max_batch_rows;
  auto c = TorchLearnedChecker::Load(CompactModelPath(), options);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? *std::move(c) : nullptr;
}

// Clouds larger than the budgets, so both checkers subsample the scene and
// the object: they must keep the same points.
TEST(TorchCheckerTest, CpuDeviceMatchesTheEngineWithSubsampling) {
  auto torch_checker = LoadTorch("cpu", /*max_scene_points=*/8000);
  LearnedCheckerOptions lo;
  lo.max_scene_points = 8000;
  auto engine = LearnedChecker::Load(CompactModelPath(), lo);
  ASSERT_TRUE(engine.ok()) << engine.status();
  ASSERT_NE(torch_checker, nullptr);
  EXPECT_EQ(torch_checker->device(), "cpu");
  const PairSample pair = Pair(31, /*scene_points=*/20000, /*object_points=*/3000);
  const std::vector<float> poses = RandomPoses(6000, 32);
  const Answers got = ScorePair(*torch_checker, pair, poses);
  const Answers want = ScorePair(**engine, pair, poses);
  const int64_t inside = std::count(want.oov.begin(), want.oov.end(), 0);
  EXPECT_GT(inside, 4000);
  EXPECT_LT(MaxDifference(got, want), 1e-4);
  // The comparison has power: another sampling seed keeps other points.
  TorchCheckerOptions other;
  other.device = "cpu";
  other.max_scene_points = 8000;
  other.sampling_seed = 5;
  auto reseeded = TorchLearnedChecker::Load(CompactModelPath(), other);
  ASSERT_TRUE(reseeded.ok()) << reseeded.status();
  EXPECT_GT(MaxDifference(ScorePair(**reseeded, pair, poses), want), 1e-3);
}

// Robot queries: every link of every configuration in one batch, split
// into device calls of max_batch_rows rows (here far fewer than the rows).
TEST(TorchCheckerTest, ScoreLinksMatchesTheEngineAcrossBatchSplits) {
  auto torch_checker = LoadTorch("cpu", 0, /*max_batch_rows=*/97);
  auto engine = LearnedChecker::Load(CompactModelPath());
  ASSERT_TRUE(engine.ok() && torch_checker != nullptr);
  const PairSample pair = Pair(41);
  constexpr int kLinks = 3;
  const int64_t q = 400;
  const std::vector<float> poses = RandomPoses(q * kLinks, 42);
  std::vector<Answers> answers;
  for (const CollisionChecker* checker :
       {static_cast<const CollisionChecker*>(torch_checker.get()),
        static_cast<const CollisionChecker*>(engine->get())}) {
    auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
    ASSERT_TRUE(scene.ok()) << scene.status();
    std::vector<std::shared_ptr<const ObjectEncoding>> held;
    std::vector<const ObjectEncoding*> links;
    for (int l = 0; l < kLinks; ++l) {
      const PairSample other = Pair(300 + l, 1000, 500 + 400 * l);
      auto o = checker->EncodeObject(other.object_cloud_Q.data(), other.object_cloud_Q.rows());
      ASSERT_TRUE(o.ok()) << o.status();
      held.push_back(*o);
      links.push_back(held.back().get());
    }
    Answers a{std::vector<float>(q * kLinks, -1), std::vector<uint8_t>(q * kLinks, 7)};
    const absl::Status st = checker->ScoreLinks(**scene, links.data(), kLinks, poses.data(), q,
                                                a.p.data(), a.oov.data());
    ASSERT_TRUE(st.ok()) << st;
    answers.push_back(std::move(a));
  }
  EXPECT_LT(MaxDifference(answers[0], answers[1]), 1e-4);
}

TEST(TorchCheckerTest, CudaRunsOrIsRefusedClearly) {
  TorchCheckerOptions o;
  o.device = "cuda";
  auto cuda = TorchLearnedChecker::Load(CompactModelPath(), o);
  if (!cuda.ok()) {
    // A CPU-only libtorch (Debian's): the refusal says what is missing.
    EXPECT_EQ(cuda.status().code(), absl::StatusCode::kFailedPrecondition) << cuda.status();
    EXPECT_NE(cuda.status().message().find("CUDA"), std::string::npos) << cuda.status();
    return;
  }
  auto engine = LearnedChecker::Load(CompactModelPath());
  ASSERT_TRUE(engine.ok());
  const PairSample pair = Pair(51);
  const std::vector<float> poses = RandomPoses(20000, 52);
  // GPU kernels sum in other orders (and may use TF32 off by default): a
  // looser bound than the CPU device's.
  EXPECT_LT(MaxDifference(ScorePair(**cuda, pair, poses), ScorePair(**engine, pair, poses)), 1e-3);
}

TEST(TorchCheckerTest, BadDevicesOptionsAndForeignEncodingsAreRefused) {
  for (const char* device : {"tpu", "cuda:x", ""}) {
    TorchCheckerOptions o;
    o.device = device;
    EXPECT_EQ(TorchLearnedChecker::Load(CompactModelPath(), o).status().code(),
              absl::StatusCode::kInvalidArgument)
        << device;
  }
  TorchCheckerOptions o;
  o.device = "cpu";
  o.max_batch_rows = 0;
  EXPECT_EQ(TorchLearnedChecker::Load(CompactModelPath(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o.max_batch_rows = 1;
  EXPECT_EQ(TorchLearnedChecker::Load("/nonexistent/model.scnmodel", o).status().code(),
            absl::StatusCode::kNotFound);

  auto torch_checker = LoadTorch("cpu");
  auto engine = LearnedChecker::Load(CompactModelPath());
  ASSERT_TRUE(engine.ok() && torch_checker != nullptr);
  const PairSample pair = Pair(61);
  auto engine_scene = (*engine)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = torch_checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(engine_scene.ok() && object.ok());
  const std::vector<float> poses = RandomPoses(4, 62);
  std::vector<float> p(4, -1);
  std::vector<uint8_t> oov(4, 7);
  const absl::Status st =
      torch_checker->ScorePoses(**engine_scene, **object, poses.data(), 4, p.data(), oov.data());
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  EXPECT_EQ(p[0], -1.0f);  // nothing written
}

// The catalogue's "learned" with a libtorch device, once the process
// installs the libtorch factory (as scn and a CUDA scn_server do).
TEST(TorchCheckerTest, CatalogueServesLibtorchDevicesOnceInstalled) {
  checkers::InstallTorchLearnedDevices();
  const checkers::CheckerCatalogue& c = checkers::BuiltinCheckers();
  auto created = c.Create("learned", {{"model", CompactModelPath()}, {"device", "torch-cpu"}});
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->metadata["device"], "cpu");
  EXPECT_EQ(created->metadata["kernels"], "libtorch");
  EXPECT_EQ(created->metadata["param.device"], "torch-cpu");
  // The engine in float32: equal to libtorch within 1e-4 (auto may be bf16).
  auto engine = c.Create("learned", {{"model", CompactModelPath()}, {"precision", "float32"}});
  ASSERT_TRUE(engine.ok()) << engine.status();
  EXPECT_NE(engine->metadata["kernels"], "libtorch");  // "cpu" stays the engine
  const PairSample pair = Pair(71);
  const std::vector<float> poses = RandomPoses(2000, 72);
  EXPECT_LT(MaxDifference(ScorePair(*created->checker, pair, poses),
                          ScorePair(*engine->checker, pair, poses)),
            1e-4);
  auto cuda = c.Create("learned", {{"model", CompactModelPath()}, {"device", "cuda"}});
  if (!cuda.ok()) {
    EXPECT_EQ(cuda.status().code(), absl::StatusCode::kFailedPrecondition) << cuda.status();
  }
}

}  // namespace
}  // namespace scn
