// bench-trajectory: the paper's Table I on this machine. Every method
// (learned model, marching-cubes baselines, ground truth) scores the same
// held-out trajectory queries in one run; markdown, JSON and a PR-curve PNG.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/benchmarks/methods.h"
#include "core/benchmarks/trajectory_benchmark.h"
#include "core/checkers/catalogue.h"
#include "core/common/file_io.h"
#include "core/common/openmp_env.h"
#include "core/world/dataset.h"
#include "scn_shipped_model.h"
#include "tools/scn/commands.h"
#include "tools/scn/world_flags.h"

namespace scn::tools {
namespace {

struct TrajectoryArgs {
  std::string data;
  int64_t pairs = 200;
  uint64_t seed = 1000;
  int generator_threads = 2;
  std::string model = SCN_SHIPPED_MODEL_PATH;
  std::string methods = absl::StrJoin(benchmarks::TrajectoryMethodNames(), ",");
  int threads = 0;
  int sparse_scene_points = 4096;
  // The scene points the published benchmark gave its baselines.
  int fast_scene_points = 4096;
  bool methods_given = false;  // --methods on the command line
  std::string json, markdown, pr_png;
  bool progress = true;
  WorldFlags world;
};

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

int Run(TrajectoryArgs& a) {
  std::vector<std::string> names = absl::StrSplit(a.methods, ',', absl::SkipEmpty());
  auto wants = [&](const char* name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  // learned: float32; learned-bf16: bf16-full; learned-fast: bf16-full
  // with a scene point budget.
  std::unique_ptr<CollisionChecker> learned[3];
  const char* const kRows[3] = {"learned", "learned-bf16", "learned-fast"};
  checkers::CheckerEnvironment env;
  env.threads = a.threads;
  for (int r = 0; r < 3; ++r) {
    if (!wants(kRows[r])) continue;
    checkers::ParamMap params = {{"model", a.model}};
    if (r > 0) params["precision"] = "bf16-full";
    if (r == 2) params["max_scene_points"] = absl::StrCat(a.fast_scene_points);
    auto loaded = checkers::BuiltinCheckers().Create("learned", params, env);
    if (r > 0 && !a.methods_given && absl::IsFailedPrecondition(loaded.status())) {
      // The default method list on a CPU without AVX512_BF16: drop the row.
      std::fprintf(stderr, "%s skipped: %s\n", kRows[r],
                   std::string(loaded.status().message()).c_str());
      names.erase(std::find(names.begin(), names.end(), kRows[r]));
      continue;
    }
    if (!loaded.ok()) return Fail(loaded.status());
    learned[r] = std::move(loaded->checker);
  }
  benchmarks::BaselineSetOptions bo;
  bo.threads = a.threads;
  auto baselines = benchmarks::MakeBaselineSet(bo);
  if (!baselines.ok()) return Fail(baselines.status());
  auto methods = benchmarks::MakeTrajectoryMethods(names, learned[0].get(), **baselines,
                                                   learned[1].get(), learned[2].get());
  if (!methods.ok()) return Fail(methods.status());

  std::unique_ptr<PairSource> source;
  if (!a.data.empty()) {
    auto opened = OpenDataset(a.data, a.pairs);
    if (!opened.ok()) return Fail(opened.status());
    source = *std::move(opened);
  } else {
    // Held-out pairs generated here: the scene meshes are kept for the
    // ground truth.
    a.world.store_scene_meshes = true;
    auto gen = MakeGenerator(a.world, a.seed);
    if (!gen.ok()) return Fail(gen.status());
    source = std::make_unique<StreamingPairSource>(*gen, a.generator_threads);
  }
  benchmarks::TrajectoryOptions to;
  to.progress = a.progress;
  to.seed = a.seed;
  to.sparse_scene_points = a.sparse_scene_points;
  auto result = benchmarks::RunTrajectoryBenchmark(*source, a.pairs, *methods, to);
  if (!result.ok()) return Fail(result.status());

  const std::string md = benchmarks::TrajectoryMarkdown(*result, "mc-fcl");
  std::printf("%s", md.c_str());
  if (!a.markdown.empty()) {
    if (auto st = WriteFile(a.markdown, md); !st.ok()) return Fail(st);
  }
  if (!a.json.empty()) {
    if (auto st = WriteFile(a.json, benchmarks::TrajectoryJson(*result)); !st.ok()) return Fail(st);
  }
  if (!a.pr_png.empty()) {
    if (auto st = benchmarks::WriteTrajectoryPrPlot(*result, a.pr_png); !st.ok()) return Fail(st);
  }
  return kExitOk;
}

}  // namespace

void RegisterBenchTrajectoryCommand(CLI::App& app) {
  auto a = std::make_shared<TrajectoryArgs>();
  // The paper's protocol: 16 trajectories x 128 poses per pair.
  a->world.trajectories = 16;
  a->world.poses_per_trajectory = 128;
  CLI::App* cmd = app.add_subcommand(
      "bench-trajectory",
      "trajectory benchmark (Table I): learned model vs marching-cubes baselines vs ground truth");
  cmd->add_option("--data", a->data,
                  "held-out dataset stored with --store-scene-meshes (default: generate pairs)");
  cmd->add_option("--pairs", a->pairs, "pairs to benchmark")->capture_default_str();
  cmd->add_option("--seed", a->seed, "generator seed (never one used in training)")
      ->capture_default_str();
  cmd->add_option("--generator-threads", a->generator_threads, "threads generating pairs")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--model", a->model, "learned model file")->capture_default_str();
  cmd->add_option("--methods", a->methods,
                  "comma-separated methods (mc-fcl: the published occupancy reconstruction; "
                  "mc-fcl-tuned: our point fields with containment; -sparse: 4,096 scene "
                  "points; learned-bf16: bf16-full precision; learned-fast: bf16-full with "
                  "--fast-scene-points; docs/baselines.md)")
      ->capture_default_str();
  cmd->add_option("--sparse-scene-points", a->sparse_scene_points,
                  "scene points of the -sparse rows (the published baseline protocol)")
      ->check(CLI::Range(1, 1 << 24))
      ->capture_default_str();
  cmd->add_option("--fast-scene-points", a->fast_scene_points,
                  "scene point budget of the learned-fast row")
      ->check(CLI::Range(1, 1 << 24))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "threads per checker call (0 = every core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the results as JSON");
  cmd->add_option("--markdown", a->markdown, "write the table as markdown");
  cmd->add_option("--pr-png", a->pr_png, "write the precision-recall curves (PNG)");
  cmd->add_flag_function(
      "--no-progress", [a](int64_t) { a->progress = false; }, "no progress bar");
  AddWorldFlags(cmd, &a->world);
  cmd->callback([a, cmd]() {
    a->methods_given = cmd->count("--methods") > 0;
    EnsurePassiveOpenMpWait();
    std::exit(Run(*a));
  });
}

}  // namespace scn::tools
