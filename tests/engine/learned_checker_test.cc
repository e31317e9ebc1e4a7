#include "core/engine/learned_checker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>
#include <vector>

#include "core/common/random.h"
#include "core/engine/random_model.h"
#include "core/geometry/pose.h"
#include "core/model/model_file.h"
#include "core/training/collision_net.h"
#include "core/world/synthetic.h"
#include "tests/engine/learned_test_util.h"

namespace scn {
namespace {

namespace fs = std::filesystem;
using testing_util::CompactModelPath;
using testing_util::Pair;
using testing_util::RandomPoses;
using testing_util::Compact;

std::unique_ptr<LearnedChecker> LoadCompact(LearnedCheckerOptions options = {}) {
  auto checker = LearnedChecker::Load(CompactModelPath(), options);
  EXPECT_TRUE(checker.ok()) << checker.status();
  return checker.ok() ? *std::move(checker) : nullptr;
}

struct Scored {
  std::vector<float> p;
  std::vector<uint8_t> oov;
};

Scored Score(const LearnedChecker& c, const SceneEncoding& s, const ObjectEncoding& o,
             const std::vector<float>& poses) {
  const int64_t n = poses.size() / 12;
  Scored r{std::vector<float>(n, -1.0f), std::vector<uint8_t>(n, 7)};
  const absl::Status st = c.ScorePoses(s, o, poses.data(), n, r.p.data(), r.oov.data());
  EXPECT_TRUE(st.ok()) << st;
  return r;
}

// Scores n random poses with the engine and with the libtorch model of the
// same file; returns the largest probability difference (in-volume poses)
// after checking the out-of-volume flags agree.
struct Comparison {
  int64_t scored = 0;
  double max_err = 0, lo = 1, hi = 0;
};

Comparison CompareWithLibtorch(const std::string& model_path, const PairSample& pair, int64_t n,
                               uint64_t seed, const LearnedCheckerOptions& options = {}) {
  SetModelThreads(2);
  Comparison cmp;
  auto loaded = LearnedChecker::Load(model_path, options);
  EXPECT_TRUE(loaded.ok()) << loaded.status();
  if (!loaded.ok()) return cmp;
  const LearnedChecker& checker = **loaded;
  auto scene = checker.EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker.EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  EXPECT_TRUE(scene.ok() && object.ok());
  if (!scene.ok() || !object.ok()) return cmp;
  EXPECT_LE((*scene)->bytes(), size_t{1} << 20);
  const std::vector<float> poses = RandomPoses(n, seed);
  const Scored got = Score(checker, **scene, **object, poses);

  // The reference: the libtorch model on the centred cloud, poses X_MQ.
  auto net = CollisionNet::Load(model_path);
  EXPECT_TRUE(net.ok()) << net.status();
  if (!net.ok()) return cmp;
  const Vec3 c = (*object)->centroid_O;
  PointCloud object_Q(pair.object_cloud_Q.rows(), 3);
  for (int64_t i = 0; i < object_Q.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      object_Q(i, k) = static_cast<float>(static_cast<double>(pair.object_cloud_Q(i, k)) - c[k]);
  PoseArray poses_MQ(n, 7);
  for (int64_t i = 0; i < n; ++i) {
    const float* p = &poses[i * 12];
    Mat3 R;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) R(r, k) = p[r * 3 + k];
      poses_MQ(i, r) = static_cast<float>(
          static_cast<double>(p[9 + r]) + static_cast<double>(p[3 * r]) * c.x() +
          static_cast<double>(p[3 * r + 1]) * c.y() + static_cast<double>(p[3 * r + 2]) * c.z());
    }
    const Eigen::Quaterniond q(R);
    poses_MQ(i, 3) = q.w();
    poses_MQ(i, 4) = q.x();
    poses_MQ(i, 5) = q.y();
    poses_MQ(i, 6) = q.z();
  }
  std::vector<float> want(n);
  std::vector<uint8_t> in_volume(n);
  EXPECT_TRUE(
      (*net)->Predict(pair.scene_cloud_M, object_Q, poses_MQ, want.data(), in_volume.data()).ok());
  for (int64_t i = 0; i < n; ++i) {
    EXPECT_EQ(got.oov[i], in_volume[i] ? 0 : 1) << "pose " << i;
    if (!in_volume[i]) {
      EXPECT_EQ(got.p[i], 0.0f);
      continue;
    }
    ++cmp.scored;
    cmp.max_err = std::max(cmp.max_err, std::abs(double(got.p[i]) - want[i]));
    cmp.lo = std::min(cmp.lo, double(want[i]));
    cmp.hi = std::max(cmp.hi, double(want[i]));
  }
  return cmp;
}

TEST(LearnedCheckerTest, MatchesLibtorchForwardOn10000Poses) {
  const int64_t n = 10000;
  const Comparison c = CompareWithLibtorch(CompactModelPath(), Pair(11), n, 5);
  EXPECT_GT(c.scored, 6000);
  EXPECT_LT(c.scored, n);  // some out of volume
  EXPECT_LE(c.max_err, 1e-4) << "over " << c.scored << " poses";
  EXPECT_GT(c.hi - c.lo, 0.5) << "probabilities barely vary; the test would be weak";
  std::printf(
      "engine vs libtorch (compact): %lld poses in volume, max |dp| = %.3g, p in "
      "[%.3f, %.3f]\n",
      static_cast<long long>(c.scored), c.max_err, c.lo, c.hi);
}

// Writes a calibrated random model of `config` to a temporary file.
std::string TempModel(const ModelConfig& config, const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("scn_engine_test_" + name + "_" + std::to_string(::getpid()) + ".scnmodel");
  auto file = CalibratedRandomModel(config, 3);
  EXPECT_TRUE(file.ok()) << file.status();
  EXPECT_TRUE(WriteModelFile(p.string(), *file).ok());
  return p.string();
}

TEST(LearnedCheckerTest, MatchesLibtorchForwardPaperPreset) {
  const std::string path = TempModel(*ModelConfigPreset("paper"), "paper");
  const Comparison c = CompareWithLibtorch(path, Pair(31), 2000, 8);
  EXPECT_GT(c.scored, 1000);
  EXPECT_LE(c.max_err, 1e-4);
  std::printf("engine vs libtorch (paper): %lld poses, max |dp| = %.3g\n",
              static_cast<long long>(c.scored), c.max_err);
  fs::remove(path);
}

// Widths that are not multiples of 16 (masked panel tails), small SA sizes.
TEST(LearnedCheckerTest, MatchesLibtorchForwardOddWidths) {
  ModelConfig config = Compact();
  config.name = "odd";
  config.scene_point_mlp = {24, 40};
  config.scene_conv1 = 36;
  config.scene_conv2 = 20;
  config.sa1 = {64, 0.03, 16, {20, 33}};
  config.sa2 = {16, 0.06, 24, {30, 45}};
  config.sa3_mlp = {50, 70};
  config.object_fc = {90, 60};
  config.classifier = {99, 37};
  config.object_points = 256;
  config.scene_points = 4096;
  ASSERT_TRUE(ValidateModelConfig(config).ok());
  const std::string path = TempModel(config, "odd");
  const Comparison c = CompareWithLibtorch(path, Pair(32, 4000, 256), 3000, 9);
  EXPECT_GT(c.scored, 1500);
  EXPECT_LE(c.max_err, 1e-4);
  LearnedCheckerOptions g;
  g.kernels = EngineKernels::kGeneric;
  const Comparison cg = CompareWithLibtorch(path, Pair(32, 4000, 256), 3000, 9, g);
  EXPECT_LE(cg.max_err, 1e-4) << "generic kernels";
  // bf16 needs even hidden widths.
  LearnedCheckerOptions o;
  o.precision = EnginePrecision::kBf16;
  o.kernels = EngineKernels::kGeneric;
  EXPECT_EQ(LearnedChecker::Load(path, o).status().code(), absl::StatusCode::kInvalidArgument);
  fs::remove(path);
}

// The AVX2 and portable builds of the kernels agree with the default one.
TEST(LearnedCheckerTest, OtherKernelBuildsMatchDefault) {
  auto fast = LoadCompact();
  ASSERT_NE(fast, nullptr);
  const PairSample pair = Pair(12);
  auto s1 = fast->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto o1 = fast->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(s1.ok() && o1.ok());
  const std::vector<float> poses = RandomPoses(2000, 6);
  const Scored a = Score(*fast, **s1, **o1, poses);
  for (EngineKernels k : {EngineKernels::kAvx2, EngineKernels::kGeneric}) {
    LearnedCheckerOptions o;
    o.kernels = k;
    auto other = LearnedChecker::Load(CompactModelPath(), o);
    if (other.status().code() == absl::StatusCode::kFailedPrecondition) continue;  // no AVX2
    ASSERT_TRUE(other.ok()) << other.status();
    EXPECT_EQ((*other)->kernel_name(), k == EngineKernels::kAvx2 ? "avx2" : "generic");
    auto s2 = (*other)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
    auto o2 = (*other)->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
    ASSERT_TRUE(s2.ok() && o2.ok());
    const Scored b = Score(**other, **s2, **o2, poses);
    for (size_t i = 0; i < a.p.size(); ++i) {
      ASSERT_EQ(a.oov[i], b.oov[i]);
      ASSERT_NEAR(a.p[i], b.p[i], 2e-5) << (*other)->kernel_name() << " pose " << i;
    }
  }
}

TEST(LearnedCheckerTest, OutOfVolumePosesAreFlaggedNotScored) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  const PairSample pair = Pair(13);
  auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  const Vec3 c = (*object)->centroid_O;
  const CheckerCapabilities caps = checker->capabilities();
  EXPECT_EQ(caps.name, "learned");
  EXPECT_DOUBLE_EQ(caps.default_threshold, Compact().default_threshold);
  // Centroid positions t_MQ; identity rotation so t_MO = t_MQ - c.
  // (1e-5 from the faces: the pose is stored in float, so exact faces round
  // either way.)
  const std::vector<Vec3> inside = {Vec3(0, 0, 0.1), Vec3(-0.49999, -0.79999, -0.05999),
                                    Vec3(0.49999, 0.79999, 0.29999)};
  const std::vector<Vec3> outside = {
      Vec3(0.50001, 0, 0.1), Vec3(0, 0.80001, 0.1), Vec3(0, 0, 0.30001),     Vec3(-0.50001, 0, 0.1),
      Vec3(0, 0, -0.06001),  Vec3(1e30, 0, 0),      Vec3(-1e30, -1e30, 1e30)};
  std::vector<float> poses;
  for (const auto* set : {&inside, &outside})
    for (const Vec3& t : *set) {
      float row[12];
      PoseToRow12(MakePose(Mat3::Identity(), t - c), row);
      poses.insert(poses.end(), row, row + 12);
    }
  const Scored r = Score(*checker, **scene, **object, poses);
  for (size_t i = 0; i < inside.size(); ++i) {
    EXPECT_EQ(r.oov[i], 0) << i;
    EXPECT_GT(r.p[i], 0.0f);
  }
  for (size_t i = inside.size(); i < r.p.size(); ++i) {
    EXPECT_EQ(r.oov[i], 1) << i;
    EXPECT_EQ(r.p[i], 0.0f) << i;
  }
}

TEST(LearnedCheckerTest, ConcurrentQueriesEqualSerial) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  const PairSample pair = Pair(14);
  auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  constexpr int kThreads = 4;
  std::vector<std::vector<float>> poses;
  std::vector<Scored> serial;
  for (int t = 0; t < kThreads; ++t) {
    poses.push_back(RandomPoses(3000 + 517 * t, 100 + t));
    serial.push_back(Score(*checker, **scene, **object, poses.back()));
  }
  std::vector<Scored> parallel(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 5; ++rep) parallel[t] = Score(*checker, **scene, **object, poses[t]);
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(parallel[t].oov, serial[t].oov);
    EXPECT_EQ(parallel[t].p, serial[t].p) << "thread " << t;  // bitwise
  }
  // Concurrent encodes (each caller shares the pool) equal serial ones.
  std::vector<PairSample> pairs;
  std::vector<Scored> want;
  for (int t = 0; t < kThreads; ++t) {
    pairs.push_back(Pair(300 + t));
    auto s = checker->EncodeScene(pairs[t].scene_cloud_M.data(), pairs[t].scene_cloud_M.rows());
    auto o = checker->EncodeObject(pairs[t].object_cloud_Q.data(), pairs[t].object_cloud_Q.rows());
    ASSERT_TRUE(s.ok() && o.ok());
    want.push_back(Score(*checker, **s, **o, poses[0]));
  }
  std::vector<Scored> got(kThreads);
  threads.clear();
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 3; ++rep) {
        auto s = checker->EncodeScene(pairs[t].scene_cloud_M.data(), pairs[t].scene_cloud_M.rows());
        auto o =
            checker->EncodeObject(pairs[t].object_cloud_Q.data(), pairs[t].object_cloud_Q.rows());
        if (!s.ok() || !o.ok()) return;
        got[t] = Score(*checker, **s, **o, poses[0]);
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(got[t].p, want[t].p) << "encode thread " << t;
}

TEST(LearnedCheckerTest, BadPosesAreRejectedWithNoOutputWritten) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  const PairSample pair = Pair(15);
  auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* what;
    int index;
    float value;
  };
  const Case cases[] = {{"NaN rotation", 4, nan},
                        {"NaN translation", 10, nan},
                        {"infinite translation", 11, inf},
                        {"non-orthonormal", 0, 1.01f},
                        {"scaled", 4, 2.0f}};
  for (const Case& c : cases) {
    std::vector<float> poses = RandomPoses(50, 3);
    poses[20 * 12 + c.index] = c.value;
    std::vector<float> p(50, -1.0f);
    std::vector<uint8_t> f(50, 7);
    const absl::Status st =
        checker->ScorePoses(**scene, **object, poses.data(), 50, p.data(), f.data());
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << c.what;
    EXPECT_NE(st.message().find("pose 20"), std::string::npos) << st.message();
    EXPECT_EQ(p, std::vector<float>(50, -1.0f)) << c.what;
    EXPECT_EQ(f, std::vector<uint8_t>(50, 7)) << c.what;
  }
  // A reflection: orthonormal, det = -1.
  std::vector<float> poses = RandomPoses(50, 3);
  for (int k = 0; k < 3; ++k) poses[20 * 12 + 3 * k] *= -1.0f;  // negate column 0
  std::vector<float> p(50, -1.0f);
  std::vector<uint8_t> f(50, 7);
  const absl::Status st =
      checker->ScorePoses(**scene, **object, poses.data(), 50, p.data(), f.data());
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("reflection"), std::string::npos) << st.message();
  EXPECT_EQ(p, std::vector<float>(50, -1.0f));
  // Null outputs, and a bad cloud.
  EXPECT_FALSE(checker->ScorePoses(**scene, **object, poses.data(), 50, nullptr, f.data()).ok());
  std::vector<float> cloud = {0, 0, 0.1f, nan, 0, 0};
  EXPECT_EQ(checker->EncodeScene(cloud.data(), 2).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(checker->EncodeObject(cloud.data(), 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Absurd but finite coordinates: rejected (object) or dropped (scene).
  std::vector<float> huge = {3e38f, 0, 0, -3e38f, 1, 1, 0, 0, 0.1f};
  EXPECT_EQ(checker->EncodeObject(huge.data(), 3).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto far = checker->EncodeScene(huge.data(), 3);
  ASSERT_TRUE(far.ok());
  EXPECT_EQ((*far)->points_kept, 1);
}

TEST(LearnedCheckerTest, ScoreLinksEqualsPerLinkScorePoses) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  const PairSample pair = Pair(16);
  auto scene = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  ASSERT_TRUE(scene.ok());
  constexpr int kLinks = 3;
  std::vector<std::shared_ptr<const ObjectEncoding>> objs;
  std::vector<const ObjectEncoding*> links;
  for (int l = 0; l < kLinks; ++l) {
    const PairSample other = Pair(200 + l);
    auto o = checker->EncodeObject(other.object_cloud_Q.data(), other.object_cloud_Q.rows());
    ASSERT_TRUE(o.ok());
    objs.push_back(*o);
    links.push_back(objs.back().get());
  }
  const int64_t q = 700;
  const std::vector<float> poses = RandomPoses(q * kLinks, 17);
  std::vector<float> p(q * kLinks, -1);
  std::vector<uint8_t> f(q * kLinks, 7);
  ASSERT_TRUE(
      checker->ScoreLinks(**scene, links.data(), kLinks, poses.data(), q, p.data(), f.data()).ok());
  for (int l = 0; l < kLinks; ++l) {
    std::vector<float> lp(q * 12);
    for (int64_t i = 0; i < q; ++i)
      std::memcpy(&lp[i * 12], &poses[(i * kLinks + l) * 12], 12 * sizeof(float));
    const Scored want = Score(*checker, **scene, *links[l], lp);
    for (int64_t i = 0; i < q; ++i) {
      ASSERT_EQ(f[i * kLinks + l], want.oov[i]);
      ASSERT_EQ(p[i * kLinks + l], want.p[i]);
    }
  }
}

// bf16 decisions at the default threshold, on the calibrated random model
// (half the queries on each side of the threshold, many close to it: a
// pessimistic case). Raw bf16 is reported; the shipped mode (refinement near
// the default threshold) must change fewer than 0.1% of decisions.
TEST(LearnedCheckerTest, Bf16ChangesFewDecisions) {
  LearnedCheckerOptions o;
  o.precision = EnginePrecision::kBf16;
  auto bf16 = LearnedChecker::Load(CompactModelPath(), o);
  if (bf16.status().code() == absl::StatusCode::kFailedPrecondition) GTEST_SKIP() << bf16.status();
  ASSERT_TRUE(bf16.ok()) << bf16.status();
  o.bf16_refine_margin = 0;
  auto raw = LearnedChecker::Load(CompactModelPath(), o);
  ASSERT_TRUE(raw.ok()) << raw.status();
  auto f32 = LoadCompact();
  ASSERT_NE(f32, nullptr);
  const float threshold = static_cast<float>(f32->capabilities().default_threshold);
  int64_t total = 0, changed = 0, changed_raw = 0, refined = 0;
  double max_dp = 0;
  for (uint64_t seed : {21, 22, 23, 24}) {
    const PairSample pair = Pair(seed);
    // Encodings are interchangeable between checkers over the same weights.
    auto scene = f32->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
    auto object = f32->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
    ASSERT_TRUE(scene.ok() && object.ok());
    const std::vector<float> poses = RandomPoses(50000, seed, 0.0);
    const Scored a = Score(*f32, **scene, **object, poses);
    const Scored b = Score(**bf16, **scene, **object, poses);
    const Scored c = Score(**raw, **scene, **object, poses);
    for (size_t i = 0; i < a.p.size(); ++i) {
      if (a.oov[i]) continue;
      ++total;
      changed += (a.p[i] > threshold) != (b.p[i] > threshold);
      changed_raw += (a.p[i] > threshold) != (c.p[i] > threshold);
      refined += b.p[i] == a.p[i];
      max_dp = std::max(max_dp, std::abs(double(a.p[i]) - c.p[i]));
    }
  }
  std::printf(
      "bf16 on %lld queries: raw %lld decisions changed (%.4f%%), max |dp| %.3g; "
      "refined %lld changed (%.4f%%), %.2f%% re-scored in float32\n",
      static_cast<long long>(total), static_cast<long long>(changed_raw),
      100.0 * changed_raw / total, max_dp, static_cast<long long>(changed), 100.0 * changed / total,
      100.0 * refined / total);
  EXPECT_LT(double(changed) / total, 1e-3);
  EXPECT_LT(max_dp, 0.05);
  EXPECT_LT(double(refined) / total, 0.1);  // refinement stays cheap
}

// auto: bf16 where the CPU runs it natively, float32 elsewhere (and on the
// portable kernels, where bf16 is emulated and slower). With the model's
// stored planner thresholds among the refine thresholds, its decisions at
// every one of them are float32's.
TEST(LearnedCheckerTest, AutoPrecisionDecidesAsFloat32AtTheModelsThresholds) {
  ModelConfig config = Compact();
  config.planner_threshold = 0.40;
  config.planner_gripper_threshold = 0.60;
  auto file = CalibratedRandomModel(config, 7);
  ASSERT_TRUE(file.ok()) << file.status();
  LearnedCheckerOptions o;
  o.precision = EnginePrecision::kAuto;
  auto automatic = LearnedChecker::FromModelFile(*file, o);
  ASSERT_TRUE(automatic.ok()) << automatic.status();
  o.precision = EnginePrecision::kBf16;
  const bool native = LearnedChecker::FromModelFile(*file, o).ok();
  EXPECT_EQ((*automatic)->options().precision,
            native ? EnginePrecision::kBf16 : EnginePrecision::kFloat32);
  o.precision = EnginePrecision::kAuto;
  o.kernels = EngineKernels::kGeneric;
  auto portable = LearnedChecker::FromModelFile(*file, o);
  ASSERT_TRUE(portable.ok()) << portable.status();
  EXPECT_EQ((*portable)->options().precision, EnginePrecision::kFloat32);
  if (!native) GTEST_SKIP() << "no AVX512_BF16: auto is float32 here";

  o = LearnedCheckerOptions();
  auto f32 = LearnedChecker::FromModelFile(*file, o);
  o.precision = EnginePrecision::kBf16;
  o.bf16_refine_margin = 0;
  auto raw = LearnedChecker::FromModelFile(*file, o);
  ASSERT_TRUE(f32.ok() && raw.ok());
  const PairSample pair = Pair(31);
  auto scene = (*f32)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = (*f32)->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  const std::vector<float> poses = RandomPoses(50000, 31, 0.0);
  const Scored a = Score(**f32, **scene, **object, poses);
  const Scored b = Score(**automatic, **scene, **object, poses);
  const Scored c = Score(**raw, **scene, **object, poses);
  for (const double t : {(*f32)->capabilities().default_threshold, 0.40, 0.60}) {
    const float threshold = static_cast<float>(t);
    int64_t changed = 0, changed_raw = 0;
    for (size_t i = 0; i < a.p.size(); ++i) {
      if (a.oov[i]) continue;
      changed += (a.p[i] > threshold) != (b.p[i] > threshold);
      changed_raw += (a.p[i] > threshold) != (c.p[i] > threshold);
    }
    std::printf("threshold %.2f: %lld decisions changed with refinement, %lld without\n", t,
                static_cast<long long>(changed), static_cast<long long>(changed_raw));
    EXPECT_EQ(changed, 0) << "threshold " << t;
  }
}

// bf16-full also rounds the encoders' large products: on the shipped model
// and realistic pairs its decisions at the default threshold stay close to
// float32 (the trajectory benchmark measures the accuracy it ends with).
TEST(LearnedCheckerTest, Bf16FullChangesFewDecisions) {
  LearnedCheckerOptions o;
  o.precision = EnginePrecision::kBf16Full;
  auto full = LearnedChecker::Load(CompactModelPath(), o);
  if (full.status().code() == absl::StatusCode::kFailedPrecondition) GTEST_SKIP() << full.status();
  ASSERT_TRUE(full.ok()) << full.status();
  auto f32 = LoadCompact();
  ASSERT_NE(f32, nullptr);
  const float threshold = static_cast<float>(f32->capabilities().default_threshold);
  int64_t total = 0, changed = 0;
  double sum_dp = 0;
  for (uint64_t seed : {31, 32, 33}) {
    const PairSample pair = Pair(seed);
    auto scene = f32->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
    auto object = f32->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
    auto scene16 = (*full)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
    auto object16 = (*full)->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
    ASSERT_TRUE(scene.ok() && object.ok() && scene16.ok() && object16.ok());
    const std::vector<float> poses = RandomPoses(20000, seed, 0.0);
    const Scored a = Score(*f32, **scene, **object, poses);
    const Scored b = Score(**full, **scene16, **object16, poses);
    for (size_t i = 0; i < a.p.size(); ++i) {
      ASSERT_EQ(a.oov[i], b.oov[i]);
      if (a.oov[i]) continue;
      ++total;
      changed += (a.p[i] > threshold) != (b.p[i] > threshold);
      sum_dp += std::abs(double(a.p[i]) - b.p[i]);
    }
  }
  std::printf("bf16-full on %lld queries: %lld decisions changed (%.3f%%), mean |dp| %.2g\n",
              static_cast<long long>(total), static_cast<long long>(changed),
              100.0 * changed / total, sum_dp / total);
  ASSERT_GT(total, 0);
  EXPECT_LT(double(changed) / total, 0.01);
  EXPECT_LT(sum_dp / total, 0.01);
}

TEST(LearnedCheckerTest, BadModelFilesGiveClearErrors) {
  auto missing = LearnedChecker::Load("/nonexistent/model.scnmodel");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound) << missing.status();

  const fs::path dir = fs::temp_directory_path();
  const std::string garbage = (dir / "scn_engine_garbage.scnmodel").string();
  {
    std::ofstream out(garbage, std::ios::binary);
    out << "this is not a model file at all";
  }
  auto bad = LearnedChecker::Load(garbage);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument) << bad.status();

  // Truncated copy of a valid file.
  std::ifstream in(CompactModelPath(), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string truncated = (dir / "scn_engine_truncated.scnmodel").string();
  {
    std::ofstream out(truncated, std::ios::binary);
    out.write(bytes.data(), bytes.size() / 2);
  }
  auto trunc = LearnedChecker::Load(truncated);
  EXPECT_EQ(trunc.status().code(), absl::StatusCode::kInvalidArgument) << trunc.status();

  // A tensor with the wrong shape, and a missing tensor.
  ModelFile file = RandomModelFile(Compact(), 1);
  file.tensors[0].shape[0] += 1;
  file.tensors[0].data.resize(file.tensors[0].numel());
  auto shape = LearnedChecker::FromModelFile(file);
  EXPECT_EQ(shape.status().code(), absl::StatusCode::kInvalidArgument) << shape.status();
  ModelFile file2 = RandomModelFile(Compact(), 1);
  file2.tensors.pop_back();
  auto gone = LearnedChecker::FromModelFile(file2);
  EXPECT_EQ(gone.status().code(), absl::StatusCode::kInvalidArgument) << gone.status();

  LearnedCheckerOptions o;
  o.threads = -1;
  EXPECT_EQ(LearnedChecker::FromModelFile(RandomModelFile(Compact(), 1), o).status().code(),
            absl::StatusCode::kInvalidArgument);
  fs::remove(garbage);
  fs::remove(truncated);
}

TEST(LearnedCheckerTest, ForeignEncodingsAreRejected) {
  auto a = LoadCompact();
  auto b = LearnedChecker::FromModelFile(RandomModelFile(Compact(), 99));
  ASSERT_NE(a, nullptr);
  ASSERT_TRUE(b.ok());
  const PairSample pair = Pair(18);
  auto scene = a->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto object = a->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(scene.ok() && object.ok());
  const std::vector<float> poses = RandomPoses(10, 1);
  std::vector<float> p(10);
  std::vector<uint8_t> f(10);
  const absl::Status st = (*b)->ScorePoses(**scene, **object, poses.data(), 10, p.data(), f.data());
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
}

TEST(LearnedCheckerTest, LargeCloudsAreSubsampledDeterministically) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  SyntheticPairOptions o;
  o.scene_points = 50000;
  o.object_points = 3000;
  o.queries = 0;
  const PairSample pair = MakeSyntheticPair(19, o);
  auto s1 = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto s2 = checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto o1 = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  auto o2 = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(s1.ok() && s2.ok() && o1.ok() && o2.ok());
  EXPECT_EQ((*s1)->points_kept, Compact().scene_points);
  EXPECT_EQ((*s1)->points_in, 50000);
  const std::vector<float> poses = RandomPoses(500, 2);
  const Scored a = Score(*checker, **s1, **o1, poses);
  const Scored b = Score(*checker, **s2, **o2, poses);
  EXPECT_EQ(a.p, b.p);
  // A small object cloud is cycled up to object_points.
  auto small = checker->EncodeObject(pair.object_cloud_Q.data(), 10);
  EXPECT_TRUE(small.ok());
}

// A scene point budget below the model's keeps that many points (a
// seeded subset, so twice the same), changes the answers only a little on
// the shipped model, and a negative budget is refused.
TEST(LearnedCheckerTest, ScenePointBudgetSubsamplesTheScene) {
  auto full = LoadCompact();
  ASSERT_NE(full, nullptr);
  LearnedCheckerOptions o;
  o.max_scene_points = 8192;
  auto budget = LearnedChecker::Load(CompactModelPath(), o);
  ASSERT_TRUE(budget.ok()) << budget.status();
  const PairSample pair = Pair(41);
  auto s_full = full->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto s1 = (*budget)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto s2 = (*budget)->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows());
  auto obj = full->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(s_full.ok() && s1.ok() && s2.ok() && obj.ok());
  ASSERT_GT((*s_full)->points_kept, 8192);
  EXPECT_EQ((*s1)->points_kept, 8192);
  const std::vector<float> poses = RandomPoses(20000, 3, 0.0);
  const Scored a = Score(*full, **s_full, **obj, poses);
  const Scored b = Score(**budget, **s1, **obj, poses);
  const Scored c = Score(**budget, **s2, **obj, poses);
  EXPECT_EQ(b.p, c.p);
  const float t = static_cast<float>(full->capabilities().default_threshold);
  int64_t total = 0, changed = 0;
  for (size_t i = 0; i < a.p.size(); ++i) {
    if (a.oov[i]) continue;
    ++total;
    changed += (a.p[i] > t) != (b.p[i] > t);
  }
  ASSERT_GT(total, 0);
  std::printf("8,192 of %lld scene points: %lld of %lld decisions changed\n",
              static_cast<long long>((*s_full)->points_kept), static_cast<long long>(changed),
              static_cast<long long>(total));
  EXPECT_LT(double(changed) / total, 0.05);
  o.max_scene_points = -1;
  EXPECT_EQ(LearnedChecker::Load(CompactModelPath(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LearnedCheckerTest, EmptyBatchesAndEmptyScenes) {
  auto checker = LoadCompact();
  ASSERT_NE(checker, nullptr);
  // Every point outside the volume: an empty (all-zero) voxel grid.
  std::vector<float> cloud = {2, 2, 2, -3, 0, 0};
  auto scene = checker->EncodeScene(cloud.data(), 2);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_EQ((*scene)->points_kept, 0);
  EXPECT_EQ((*scene)->points_outside, 2);
  const PairSample pair = Pair(20);
  auto object = checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
  ASSERT_TRUE(object.ok());
  EXPECT_TRUE(checker->ScorePoses(**scene, **object, nullptr, 0, nullptr, nullptr).ok());
  const Scored r = Score(*checker, **scene, **object, RandomPoses(300, 4));
  for (size_t i = 0; i < r.p.size(); ++i)
    if (!r.oov[i]) {
      EXPECT_TRUE(r.p[i] > 0 && r.p[i] < 1);
    }
}

}  // namespace
}  // namespace scn
