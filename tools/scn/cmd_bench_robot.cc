// bench-robot: Panda configurations reaching into table-top scenes, every
// checker scored through RobotCollisionChecker against FCL on the link
// meshes (core/benchmarks/robot_benchmark.h); markdown, JSON and a PNG of
// the precision-recall curves.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "core/benchmarks/methods.h"
#include "core/benchmarks/robot_benchmark.h"
#include "core/checkers/catalogue.h"
#include "core/common/file_io.h"
#include "core/common/openmp_env.h"
#include "scn_shipped_model.h"
#include "tools/scn/commands.h"
#include "tools/scn/world_flags.h"

namespace scn::tools {
namespace {

struct RobotArgs {
  int scenes = 8;
  int ik_configs = 64, random_configs = 64;
  double held_fraction = 0.5;
  uint64_t seed = 2000;
  std::string model = SCN_SHIPPED_MODEL_PATH;
  std::string methods = "learned,mc-fcl,mc-sdf-scene,mc-sdf-object";
  std::string learned_device = "cpu";
  double learned_threshold = benchmarks::kLearnedRobotLinkThreshold;
  std::string base_pose;  // empty: the robot benchmark layout's
  double joint_noise = 0.1, max_tilt_deg = 60;
  int points_per_link = 1024, held_object_points = 1024;
  int threads = 0;
  std::string json, markdown, png;
  bool progress = true;
  WorldFlags world;
};

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

// "x,y,z,yaw_deg" (metres, degrees about the model z axis) -> X_MB.
absl::StatusOr<Pose> ParseBasePose(const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  double v[4];
  if (parts.size() != 4)
    return absl::InvalidArgumentError("--base-pose wants x,y,z,yaw_deg, got '" + text + "'");
  for (int i = 0; i < 4; ++i)
    if (!absl::SimpleAtod(parts[i], &v[i]) || !std::isfinite(v[i]))
      return absl::InvalidArgumentError("--base-pose: bad number '" + parts[i] + "'");
  Pose X_MB = Pose::Identity();
  X_MB.linear() = Eigen::AngleAxisd(v[3] * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
  X_MB.translation() = Vec3(v[0], v[1], v[2]);
  return X_MB;
}

int Run(RobotArgs& a) {
  const std::vector<std::string> names = absl::StrSplit(a.methods, ',', absl::SkipEmpty());
  std::unique_ptr<CollisionChecker> learned;
  if (std::find(names.begin(), names.end(), "learned") != names.end()) {
    checkers::CheckerEnvironment env;
    env.threads = a.threads;
    auto loaded = checkers::BuiltinCheckers().Create(
        "learned", {{"model", a.model}, {"device", a.learned_device}}, env);
    if (!loaded.ok()) return Fail(loaded.status());
    learned = std::move(loaded->checker);
  }
  benchmarks::BaselineSetOptions bo;
  bo.threads = a.threads;
  auto baselines = benchmarks::MakeBaselineSet(bo);
  if (!baselines.ok()) return Fail(baselines.status());
  auto methods =
      benchmarks::MakeRobotMethods(names, learned.get(), **baselines, a.learned_threshold);
  if (!methods.ok()) return Fail(methods.status());

  // The pair generator's world: table, objects (--objects), camera, scene
  // points and depth noise exactly as held-out pairs get them.
  auto generator = MakeGenerator(a.world, a.seed);
  if (!generator.ok()) return Fail(generator.status());
  absl::StatusOr<Pose> base = benchmarks::DefaultRobotBasePose();
  if (!a.base_pose.empty()) base = ParseBasePose(a.base_pose);
  if (!base.ok()) return Fail(base.status());

  benchmarks::RobotBenchmarkOptions o;
  o.scenes = a.scenes;
  o.ik_configs = a.ik_configs;
  o.random_configs = a.random_configs;
  o.held_fraction = a.held_fraction;
  o.seed = a.seed;
  o.sampler.X_MB = *base;
  o.sampler.joint_noise = a.joint_noise;
  o.sampler.max_tilt_deg = a.max_tilt_deg;
  o.render = (*generator)->options();
  o.objects = (*generator)->source();
  o.robot_meshes_dir = a.world.robot_meshes;
  o.points_per_link = a.points_per_link;
  o.held_object_points = a.held_object_points;
  o.threads = a.threads;
  o.progress = a.progress;
  auto result = benchmarks::RunRobotBenchmark(o, *methods);
  if (!result.ok()) return Fail(result.status());

  const std::string md = benchmarks::RobotBenchmarkMarkdown(*result);
  std::printf("%s", md.c_str());
  if (!a.markdown.empty()) {
    if (auto st = WriteFile(a.markdown, md); !st.ok()) return Fail(st);
  }
  if (!a.json.empty()) {
    if (auto st = WriteFile(a.json, benchmarks::RobotBenchmarkJson(*result)); !st.ok())
      return Fail(st);
  }
  if (!a.png.empty()) {
    if (auto st = benchmarks::WriteRobotBenchmarkPlot(*result, a.png); !st.ok()) return Fail(st);
  }
  return kExitOk;
}

}  // namespace

void RegisterBenchRobotCommand(CLI::App& app) {
  auto a = std::make_shared<RobotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench-robot",
      "robot benchmark: Panda configurations in table-top scenes, every checker through the "
      "robot query path vs FCL on the link meshes (query-trajectory flags are unused)");
  cmd->add_option("--scenes", a->scenes, "scenes")->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--ik-configs", a->ik_configs,
                  "configurations per scene by IK to random TCP poses plus joint noise")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--random-configs", a->random_configs,
                  "configurations per scene uniform in the joint limits")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--held-fraction", a->held_fraction,
                  "share of each kind holding an object at a grasp")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed (never one used in training)")->capture_default_str();
  cmd->add_option("--model", a->model, "learned model file")->capture_default_str();
  cmd->add_option("--methods", a->methods,
                  "comma-separated: learned, mc-fcl, mc-fcl-tuned, mc-sdf-scene, mc-sdf-object, "
                  "mc-fcl-fill")
      ->capture_default_str();
  cmd->add_option("--learned-device", a->learned_device,
                  "the learned checker's device: cpu (torch-free engine), cuda, cuda:N, "
                  "torch-cpu (libtorch builds)")
      ->capture_default_str();
  cmd->add_option("--learned-threshold", a->learned_threshold,
                  "collision threshold of the learned row (the spec's robot-link 0.4; baselines "
                  "use their defaults)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  // --robot-meshes comes with the world flags (AddWorldFlags below): the
  // same directory gives the ground-truth link meshes here.
  cmd->add_option("--base-pose", a->base_pose,
                  "robot base X_MB in the model frame as x,y,z,yaw_deg (table top z = 0, "
                  "table x in [-0.5, 0.5], y in [-0.8, 0.8]; default: the robot benchmark "
                  "layout's, -0.6,0,0,0)");
  cmd->add_option("--joint-noise", a->joint_noise, "std of the noise on IK solutions, rad")
      ->check(CLI::Range(0.0, 3.0))
      ->capture_default_str();
  cmd->add_option("--max-tilt", a->max_tilt_deg,
                  "IK targets: approach axis within this angle of straight down, degrees")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  cmd->add_option("--points-per-link", a->points_per_link, "points sampled on each link")
      ->check(CLI::Range(1, 1 << 16))
      ->capture_default_str();
  cmd->add_option("--held-object-points", a->held_object_points,
                  "points sampled over the held object's mesh")
      ->check(CLI::Range(1, 1 << 16))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "threads per checker call (0 = every core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the results as JSON");
  cmd->add_option("--markdown", a->markdown, "write the tables as markdown");
  cmd->add_option("--png", a->png, "write the precision-recall curves (PNG)");
  cmd->add_flag_function(
      "--no-progress", [a](int64_t) { a->progress = false; }, "no progress bar");
  AddWorldFlags(cmd, &a->world);
  cmd->callback([a]() {
    EnsurePassiveOpenMpWait();
    std::exit(Run(*a));
  });
}

}  // namespace scn::tools
