// bench-grasps: the grasp benchmark (core/benchmarks/grasp_benchmark.h) over
// the learned checker and the paper's baselines (core/benchmarks/methods.h),
// every method scoring the same scene cloud, gripper cloud and poses.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/benchmarks/grasp_benchmark.h"
#include "core/checkers/catalogue.h"
#include "core/common/openmp_env.h"
#include "core/engine/learned_checker.h"
#include "core/engine/random_model.h"
#include "scn_shipped_model.h"
#include "tools/scn/commands.h"

namespace scn::tools {
namespace {

// Model paths that ask for calibrated random weights (timing only).
constexpr const char* kRandomModel = "random";

struct GraspArgs {
  benchmarks::GraspBenchmarkOptions options;
  std::string categories = "mug,cylinder,box,bowl";
  std::string methods = "learned,mc-fcl,mc-sdf-scene";
  std::string model = SCN_SHIPPED_MODEL_PATH;
  std::string config = "compact";
  int checker_threads = 0;
  std::string json, markdown;
};

// The method names this command takes, in table order. The ground truth is
// not one: it needs the true meshes, and the FCL labels already are it.
const std::vector<std::string>& GraspMethodNames() {
  static const std::vector<std::string> names = {"learned",     "mc-fcl",       "mc-fcl-tuned",
                                                 "mc-fcl-fill", "mc-sdf-scene", "mc-sdf-object"};
  return names;
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

absl::StatusOr<std::unique_ptr<LearnedChecker>> MakeLearned(const GraspArgs& a, std::string* name) {
  LearnedCheckerOptions lo;
  lo.threads = a.checker_threads;
  if (a.model != kRandomModel) {
    *name = "learned";
    return LearnedChecker::Load(a.model, lo);
  }
  auto config = ModelConfigPreset(a.config);
  if (!config.ok()) return config.status();
  auto file = CalibratedRandomModel(*config, a.options.seed);
  if (!file.ok()) return file.status();
  *name = absl::StrCat("learned (random ", a.config, " weights)");
  return LearnedChecker::FromModelFile(*std::move(file), lo, "random " + a.config);
}

int Run(GraspArgs a) {
  a.options.categories.clear();
  for (absl::string_view name : absl::StrSplit(a.categories, ',', absl::SkipEmpty())) {
    auto c = CategoryFromName(std::string(name));
    if (!c.ok()) return Fail(c.status());
    a.options.categories.push_back(*c);
  }
  const std::vector<std::string>& known = GraspMethodNames();
  std::vector<std::string> asked;
  for (absl::string_view m : absl::StrSplit(a.methods, ',', absl::SkipEmpty())) {
    const std::string name(m);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      const std::string why =
          name == "ground-truth"
              ? " (it needs the true meshes; the FCL labels are the ground truth)"
              : "";
      return Fail(
          absl::InvalidArgumentError(absl::StrCat("bench-grasps: unknown method '", name, "'", why,
                                                  "; known: ", absl::StrJoin(known, ", "))));
    }
    if (std::find(asked.begin(), asked.end(), name) == asked.end()) asked.push_back(name);
  }
  if (asked.empty()) return Fail(absl::InvalidArgumentError("bench-grasps: no --methods"));
  const auto wants = [&](const std::string& n) {
    return std::find(asked.begin(), asked.end(), n) != asked.end();
  };

  std::unique_ptr<LearnedChecker> learned;
  std::string learned_name;
  if (wants("learned")) {
    auto checker = MakeLearned(a, &learned_name);
    if (!checker.ok()) return Fail(checker.status());
    learned = *std::move(checker);
  }
  // The baselines by name from the catalogue, on its default parameters.
  checkers::CheckerEnvironment env;
  env.threads = a.checker_threads;
  std::vector<std::unique_ptr<CollisionChecker>> owned;
  // Rows in the order asked for.
  std::vector<std::pair<std::string, const CollisionChecker*>> checkers;
  for (const std::string& n : asked) {
    if (n == "learned") {
      checkers.emplace_back(learned_name, learned.get());
      continue;
    }
    auto created = checkers::BuiltinCheckers().Create(n, {}, env);
    if (!created.ok()) return Fail(created.status());
    owned.push_back(std::move(created->checker));
    checkers.emplace_back(n, owned.back().get());
  }

  auto result = benchmarks::RunGraspBenchmark(a.options, checkers);
  if (!result.ok()) return Fail(result.status());
  std::fputs(benchmarks::GraspBenchmarkMarkdown(*result).c_str(), stdout);
  const absl::Status written = benchmarks::WriteGraspBenchmarkFiles(*result, a.json, a.markdown);
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace

void RegisterBenchGraspsCommand(CLI::App& app) {
  auto a = std::make_shared<GraspArgs>();
  benchmarks::GraspBenchmarkOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand(
      "bench-grasps", "grasp benchmark: FCL-labelled antipodal grasps vs the collision checkers");
  cmd->add_option("--scenes", o.scenes, "scenes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "seed of scenes, grasps and random weights")
      ->capture_default_str();
  cmd->add_option("--categories", a->categories, "one category per scene, cycled")
      ->capture_default_str();
  cmd->add_option("--methods", a->methods,
                  absl::StrCat("checkers to compare, comma-separated, from: ",
                               absl::StrJoin(GraspMethodNames(), ", ")))
      ->capture_default_str();
  cmd->add_option("--min-objects", o.min_objects, "objects per scene, at least")
      ->capture_default_str();
  cmd->add_option("--max-objects", o.max_objects, "objects per scene, at most")
      ->capture_default_str();
  cmd->add_option("--grasps-per-object", o.grasps_per_object,
                  "antipodal grasps sampled per object (before the approach filter)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--pregrasp-offset", o.pregrasp_offset, "pre-grasp offset along approach, m")
      ->capture_default_str();
  cmd->add_option("--max-approach-angle", o.max_approach_angle_deg,
                  "drop grasps approaching more than this many degrees off straight down "
                  "(90: never from below the horizontal; 180: keep all)")
      ->capture_default_str();
  cmd->add_option("--min-contact-height", o.min_contact_height,
                  "drop grasps with a contact below this height above the table, m (negative: "
                  "keep all)")
      ->capture_default_str();
  cmd->add_option("--friction-cone", o.sampler.friction_cone_deg, "friction cone half-angle, deg")
      ->capture_default_str();
  cmd->add_option("--approach-angles", o.sampler.approach_angles,
                  "approach angles tried per antipodal contact pair")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--standoff-step", o.sampler.standoff_step,
                  "step of the back-off from the contacts until the gripper is free of the "
                  "object, m")
      ->capture_default_str();
  cmd->add_option("--max-standoff", o.sampler.max_standoff,
                  "largest back-off, m (default: the pads' reach past the TCP)")
      ->capture_default_str();
  cmd->add_flag("--table-as-plane", o.table_as_plane,
                "score the gripper as the planner does: against the scene without its table "
                "points, the table tested exactly");
  cmd->add_option("--threads", o.threads, "sampling and labelling threads (0 = all)")
      ->capture_default_str();
  cmd->add_option("--model", a->model,
                  "learned model file, or 'random' for calibrated random --config weights "
                  "(timing only)")
      ->capture_default_str();
  cmd->add_option("--config", a->config, "preset for random weights")->capture_default_str();
  cmd->add_option("--checker-threads", a->checker_threads, "threads per checker call (0 = all)")
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the results as JSON");
  cmd->add_option("--markdown", a->markdown, "write the results table as markdown");
  cmd->callback([a]() {
    EnsurePassiveOpenMpWait();
    std::exit(Run(*a));
  });
}

}  // namespace scn::tools
