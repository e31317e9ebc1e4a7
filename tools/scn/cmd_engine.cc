// bench-engine: speed and memory of the learned checker (core/engine) on
// this machine: per-query time over batch sizes, scene and object encoding,
// robot-link checks, cached encoding sizes, and bf16 decision agreement.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/file_io.h"
#include "core/common/openmp_env.h"
#include "core/common/random.h"
#include "core/common/stopwatch.h"
#include "core/engine/learned_checker.h"
#include "core/engine/random_model.h"
#include "core/geometry/pose.h"
#include "core/model/model_file.h"
#include "core/training/collision_net.h"
#include "core/world/synthetic.h"
#include "tools/scn/commands.h"

namespace scn::tools {
namespace {

using Clock = SteadyClock;
using Json = nlohmann::json;

struct BenchArgs {
  std::string model;
  std::string config = "compact";
  std::string precision = "all";
  std::string kernels = "auto";
  std::string json;
  int threads = 0;
  uint64_t seed = 1;
  double min_seconds = 1.0;  // per measurement
  int min_repeats = 5;
  int64_t max_batch = 1 << 20;
  bool libtorch = false;
  std::string libtorch_device = "cpu";  // cpu, cuda, cuda:N
};

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// Median wall-clock seconds per call, and median CPU seconds per call summed
// over all threads of the process (immune to time slices lost to other
// processes on a shared machine, which inflate wall time).
struct Timing {
  double wall = 0, cpu = 0;
};

// Calls fn() at least `min_repeats` times and for at least `min_seconds`
// (at most 10,000 times).
template <typename Fn>
Timing TimeMedian(const BenchArgs& a, const Fn& fn, int min_repeats = -1) {
  std::vector<double> t, c;
  const int reps = min_repeats < 0 ? a.min_repeats : min_repeats;
  const auto start = Clock::now();
  while (static_cast<int>(t.size()) < reps ||
         (SecondsSince(start) < a.min_seconds && t.size() < 10000)) {
    const double c0 = ProcessCpuSeconds();
    const auto t0 = Clock::now();
    fn();
    t.push_back(SecondsSince(t0));
    c.push_back(ProcessCpuSeconds() - c0);
  }
  return {Median(t), Median(c)};
}

std::vector<float> InVolumePoses(const ModelConfig& c, int64_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> poses(n * 12);
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 t(rng.Uniform(c.volume_lower.x(), c.volume_upper.x()),
                 rng.Uniform(c.volume_lower.y(), c.volume_upper.y()),
                 rng.Uniform(c.volume_lower.z(), c.volume_upper.z()));
    PoseToRow12(MakePose(RandomRotation(rng), t), &poses[i * 12]);
  }
  return poses;
}

int RunBench(const BenchArgs& a) {
  ModelFile file;
  std::string source;
  if (!a.model.empty()) {
    auto f = ReadModelFile(a.model);
    if (!f.ok()) return Fail(f.status());
    file = *std::move(f);
    source = a.model;
  } else {
    auto config = ModelConfigPreset(a.config);
    if (!config.ok()) return Fail(config.status());
    auto f = CalibratedRandomModel(*config, a.seed);
    if (!f.ok()) return Fail(f.status());
    file = *std::move(f);
    source = absl::StrCat("random ", a.config, " (calibrated, seed ", a.seed, ")");
  }
  std::vector<EnginePrecision> precisions;
  if (a.precision == "all") {
    precisions = {EnginePrecision::kFloat32, EnginePrecision::kBf16, EnginePrecision::kBf16Full};
  } else {
    auto p = ParseEnginePrecision(a.precision);
    if (!p.ok()) return Fail(p.status());
    precisions = {*p};
  }

  Json out;
  out["model"] = source;
  out["min_seconds"] = a.min_seconds;
  out["min_repeats"] = a.min_repeats;
  std::vector<std::unique_ptr<LearnedChecker>> checkers;
  for (EnginePrecision p : precisions) {
    LearnedCheckerOptions o;
    o.threads = a.threads;
    o.precision = p;
    o.kernels = a.kernels == "generic" ? EngineKernels::kGeneric
                : a.kernels == "avx2"  ? EngineKernels::kAvx2
                                       : EngineKernels::kAuto;
    auto c = LearnedChecker::FromModelFile(file, o, source);
    if (!c.ok()) {
      if (p != EnginePrecision::kFloat32 && a.precision == "all") {
        std::fprintf(stderr, "%s skipped: %s\n", EnginePrecisionName(p).c_str(),
                     std::string(c.status().message()).c_str());
        continue;
      }
      return Fail(c.status());
    }
    checkers.push_back(*std::move(c));
  }
  const LearnedChecker& base = *checkers.front();
  const ModelConfig& config = base.config();
  out["config"] = config.name;
  out["parameters"] = NumParameters(config);
  out["threads"] = base.threads();
  out["kernels"] = base.kernel_name();
  std::printf("model: %s, %lld parameters, %d threads, %s kernels\n", source.c_str(),
              static_cast<long long>(NumParameters(config)), base.threads(),
              base.kernel_name().c_str());

  SyntheticPairOptions so;
  so.scene_points = 32768;
  so.object_points = config.object_points;
  so.queries = 0;
  so.boxes = 12;
  const PairSample pair = MakeSyntheticPair(a.seed, so);

  // Encoding, per precision (bf16-full changes the encoders; the others
  // share float32 encoders). The float32 encodings are kept for what follows.
  std::shared_ptr<const SceneEncoding> scene;
  std::shared_ptr<const ObjectEncoding> object;
  for (size_t ci = checkers.size(); ci-- > 0;) {
    const LearnedChecker& c = *checkers[ci];
    const std::string prec = EnginePrecisionName(c.options().precision);
    Json enc;
    for (int points : {8192, 32768}) {
      const Timing t = TimeMedian(
          a,
          [&] {
            auto e = c.EncodeScene(pair.scene_cloud_M.data(), points);
            if (!e.ok()) std::abort();
            scene = *e;
          },
          7);
      enc[absl::StrCat("scene_", points, "_ms")] = 1e3 * t.wall;
      enc[absl::StrCat("scene_", points, "_cpu_ms")] = 1e3 * t.cpu;
      std::printf("%s: scene encode, %d points: %.2f ms (median; %.2f CPU ms)\n", prec.c_str(),
                  points, 1e3 * t.wall, 1e3 * t.cpu);
    }
    {
      const Timing t = TimeMedian(
          a,
          [&] {
            auto e = c.EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows());
            if (!e.ok()) std::abort();
            object = *e;
          },
          7);
      enc["object_ms"] = 1e3 * t.wall;
      enc["object_cpu_ms"] = 1e3 * t.cpu;
      std::printf("%s: object encode, %lld points: %.2f ms (median; %.2f CPU ms)\n", prec.c_str(),
                  static_cast<long long>(pair.object_cloud_Q.rows()), 1e3 * t.wall, 1e3 * t.cpu);
    }
    enc["scene_bytes"] = scene->bytes();
    enc["object_bytes"] = object->bytes();
    out[ci == 0 ? std::string("encode") : absl::StrCat("encode_", prec)] = enc;
  }
  std::printf("cached scene: %zu bytes, cached object: %zu bytes\n", scene->bytes(),
              object->bytes());

  // Robot links: 10 objects standing in for link clouds.
  constexpr int kLinks = 10;
  std::vector<std::shared_ptr<const ObjectEncoding>> link_encodings;
  std::vector<const ObjectEncoding*> links;
  for (int l = 0; l < kLinks; ++l) {
    const PairSample lp = MakeSyntheticPair(a.seed + 100 + l, so);
    auto e = base.EncodeObject(lp.object_cloud_Q.data(), lp.object_cloud_Q.rows());
    if (!e.ok()) return Fail(e.status());
    link_encodings.push_back(*e);
    links.push_back(link_encodings.back().get());
  }

  // Queries.
  const int64_t max_batch = std::max<int64_t>(64, a.max_batch);
  const std::vector<float> poses = InVolumePoses(config, max_batch, a.seed + 7);
  std::vector<float> prob(max_batch);
  std::vector<uint8_t> oov(max_batch);
  std::vector<std::vector<float>> kept;  // probabilities of the largest batch per precision
  Json runs = Json::array();
  for (const auto& checker : checkers) {
    const std::string pname = EnginePrecisionName(checker->options().precision);
    Json r;
    r["precision"] = pname;
    Json per = Json::object(), per_cpu = Json::object();
    for (int64_t batch :
         {int64_t{64}, int64_t{1024}, int64_t{16384}, int64_t{131072}, int64_t{1048576}}) {
      if (batch > max_batch) break;
      auto call = [&] {
        if (!checker->ScorePoses(*scene, *object, poses.data(), batch, prob.data(), oov.data())
                 .ok())
          std::abort();
      };
      call();  // warm-up (first touch of the outputs, thread scratch)
      const Timing t = TimeMedian(a, call, batch >= 1048576 ? 3 : -1);
      per[std::to_string(batch)] = 1e6 * t.wall / batch;
      per_cpu[std::to_string(batch)] = 1e6 * t.cpu / batch;
      std::printf("%s: batch %7lld: %.3f us/query (median call %.3f ms; %.3f CPU us/query)\n",
                  pname.c_str(), static_cast<long long>(batch), 1e6 * t.wall / batch, 1e3 * t.wall,
                  1e6 * t.cpu / batch);
    }
    r["us_per_query"] = per;
    r["cpu_us_per_query"] = per_cpu;
    kept.push_back(prob);

    // Robot checks: Q configurations x 10 links in one ScoreLinks call.
    const int64_t q = std::min<int64_t>(10000, max_batch / kLinks);
    std::vector<float> lp(q * kLinks);
    std::vector<uint8_t> lf(q * kLinks);
    auto call = [&] {
      if (!checker->ScoreLinks(*scene, links.data(), kLinks, poses.data(), q, lp.data(), lf.data())
               .ok())
        std::abort();
    };
    call();
    const double s = TimeMedian(a, call).wall;
    r["robot_configs_per_s"] = q / s;
    r["robot_us_per_link_query"] = 1e6 * s / (q * kLinks);
    std::printf(
        "%s: robot checks (%d links x %lld configs per call): %.0f configurations/s "
        "(%.3f us per link query)\n",
        pname.c_str(), kLinks, static_cast<long long>(q), q / s, 1e6 * s / (q * kLinks));
    runs.push_back(r);
  }
  out["runs"] = runs;

  // Thread scaling, measured side by side: a one-thread checker and the
  // benchmark's checker alternate on the same 16k batch.
  if (base.threads() > 1) {
    LearnedCheckerOptions o1 = base.options();
    o1.threads = 1;
    auto one = LearnedChecker::FromModelFile(file, o1, source);
    if (!one.ok()) return Fail(one.status());
    const int64_t batch = std::min<int64_t>(16384, max_batch);
    std::vector<double> t1, tn;
    const auto start = Clock::now();
    while (t1.size() < 5 || SecondsSince(start) < 2 * a.min_seconds) {
      for (const LearnedChecker* c : {static_cast<const LearnedChecker*>(one->get()), &base}) {
        const auto t0 = Clock::now();
        if (!c->ScorePoses(*scene, *object, poses.data(), batch, prob.data(), oov.data()).ok())
          std::abort();
        (c == &base ? tn : t1).push_back(SecondsSince(t0));
      }
    }
    const double s1 = Median(t1), sn = Median(tn);
    out["scaling_16k"] = {{"threads", base.threads()},
                          {"us_per_query_1_thread", 1e6 * s1 / batch},
                          {"us_per_query_n_threads", 1e6 * sn / batch},
                          {"speedup", s1 / sn}};
    std::printf(
        "float32 batch %lld side by side: 1 thread %.3f us/query, %d threads %.3f "
        "us/query (speedup %.2fx)\n",
        static_cast<long long>(batch), 1e6 * s1 / batch, base.threads(), 1e6 * sn / batch, s1 / sn);
  }

  if (kept.size() == 2) {
    const double thr = config.default_threshold;
    int64_t changed = 0;
    double max_dp = 0;
    for (int64_t i = 0; i < max_batch; ++i) {
      changed += (kept[0][i] > thr) != (kept[1][i] > thr);
      max_dp = std::max(max_dp, std::abs(double(kept[0][i]) - kept[1][i]));
    }
    int64_t positives = 0;
    for (int64_t i = 0; i < max_batch; ++i) positives += kept[0][i] > thr;
    // The same without float32 refinement near the threshold.
    LearnedCheckerOptions ro = checkers.back()->options();
    ro.bf16_refine_margin = 0;
    auto raw = LearnedChecker::FromModelFile(file, ro, source);
    if (!raw.ok()) return Fail(raw.status());
    if (!(*raw)->ScorePoses(*scene, *object, poses.data(), max_batch, prob.data(), oov.data()).ok())
      std::abort();
    int64_t changed_raw = 0;
    double max_dp_raw = 0;
    for (int64_t i = 0; i < max_batch; ++i) {
      changed_raw += (kept[0][i] > thr) != (prob[i] > thr);
      max_dp_raw = std::max(max_dp_raw, std::abs(double(kept[0][i]) - prob[i]));
    }
    out["bf16_raw_decisions_changed"] = changed_raw;
    out["bf16_raw_decisions_changed_fraction"] = double(changed_raw) / max_batch;
    out["bf16_raw_max_abs_dp"] = max_dp_raw;
    std::printf("bf16 without refinement: %lld decisions changed (%.4f%%), max |dp| %.3g\n",
                static_cast<long long>(changed_raw), 100.0 * changed_raw / max_batch, max_dp_raw);
    out["bf16_decisions_changed"] = changed;
    out["bf16_decisions_changed_fraction"] = double(changed) / max_batch;
    out["bf16_max_abs_dp"] = max_dp;
    out["float32_positive_fraction"] = double(positives) / max_batch;
    std::printf(
        "bf16 vs float32 on %lld queries: %lld decisions changed (%.4f%%) at threshold "
        "%.2f, max |dp| %.3g (float32 collision rate %.1f%%)\n",
        static_cast<long long>(max_batch), static_cast<long long>(changed),
        100.0 * changed / max_batch, thr, max_dp, 100.0 * positives / max_batch);
  }

  if (a.libtorch) {
    // The plain libtorch model on the same weights, for comparison.
    SetModelThreads(base.threads() > 0 ? base.threads() : 2);
    auto loaded = LoadModelFromFile(file, source);
    if (!loaded.ok()) return Fail(loaded.status());
    auto net = CollisionNet::FromLoaded(*loaded, a.libtorch_device);
    if (!net.ok()) return Fail(net.status());
    PoseArray one(1, 7);
    one << 0, 0, 0.1f, 1, 0, 0, 0;
    float p;
    uint8_t f;
    const double enc_s =
        TimeMedian(
            a,
            [&] {
              if (!(*net)->Predict(pair.scene_cloud_M, pair.object_cloud_Q, one, &p, &f).ok())
                std::abort();
            },
            5)
            .wall;
    const int64_t nq = std::min<int64_t>(16384, max_batch);
    PoseArray many(nq, 7);
    Rng rng(a.seed + 9);
    for (int64_t i = 0; i < nq; ++i) {
      const Eigen::Quaterniond qt = RandomQuaternion(rng);
      many.row(i) << rng.Uniform(-0.5, 0.5), rng.Uniform(-0.8, 0.8), rng.Uniform(-0.06, 0.3),
          qt.w(), qt.x(), qt.y(), qt.z();
    }
    std::vector<float> pm(nq);
    std::vector<uint8_t> fm(nq);
    const double all_s = TimeMedian(
                             a,
                             [&] {
                               if (!(*net)
                                        ->Predict(pair.scene_cloud_M, pair.object_cloud_Q, many,
                                                  pm.data(), fm.data())
                                        .ok())
                                 std::abort();
                             },
                             3)
                             .wall;
    Json lt;
    lt["device"] = a.libtorch_device;
    lt["encode_scene_object_and_1_query_ms"] = 1e3 * enc_s;
    lt["us_per_query_16k"] = 1e6 * (all_s - enc_s) / nq;
    out["libtorch"] = lt;
    std::printf(
        "libtorch on %s (same weights, %d threads): scene %d pts + object encode + 1 query "
        "%.1f ms; batch %lld: %.3f us/query beyond the encodes\n",
        a.libtorch_device.c_str(), base.threads(), 32768, 1e3 * enc_s, static_cast<long long>(nq), 1e6 * (all_s - enc_s) / nq);
  }

  if (!a.json.empty()) {
    if (auto st = WriteFile(a.json, out.dump(2) + "\n"); !st.ok()) return Fail(st);
  }
  return kExitOk;
}

}  // namespace

void RegisterEngineCommands(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench-engine", "time the learned checker: queries per batch size, encodes, robot checks");
  cmd->add_option("--model", a->model, "model file (default: random weights of --config)");
  cmd->add_option(
         "--config", a->config,
         absl::StrCat("preset for random weights: ", absl::StrJoin(ModelConfigPresetNames(), ", ")))
      ->capture_default_str();
  cmd->add_option("--precision", a->precision, "float32, bf16, bf16-full or all")->capture_default_str();
  cmd->add_option("--kernels", a->kernels, "auto, avx2 or generic")
      ->check(CLI::IsMember({"auto", "avx2", "generic"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "threads per call (0 = all)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the random model, scene and poses")
      ->capture_default_str();
  cmd->add_option("--min-seconds", a->min_seconds, "time each measurement at least this long")
      ->capture_default_str();
  cmd->add_option("--min-repeats", a->min_repeats, "and at least this many calls")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-batch", a->max_batch, "largest batch (default 1,048,576)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--libtorch", a->libtorch, "also time the plain libtorch model");
  cmd->add_option("--libtorch-device", a->libtorch_device,
                  "device of that libtorch model: cpu, cuda or cuda:N (scripts/gpu_bench.sh)")
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the figures as JSON");
  cmd->callback([a]() {
    EnsurePassiveOpenMpWait();
    std::exit(RunBench(*a));
  });
}

}  // namespace scn::tools
