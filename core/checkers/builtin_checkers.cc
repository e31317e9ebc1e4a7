// The project's checkers in the catalogue. The options each factory builds
// are the ones the paper's benchmarks use (docs/baselines.md), so a name
// means the same checker in the service, the benchmarks and the tools.
#include <algorithm>
#include <limits>
#include <mutex>

#include "absl/strings/str_format.h"
#include "core/baselines/mesh_checker.h"
#include "core/baselines/point_distance_checker.h"
#include "core/baselines/sdf_checker.h"
#include "core/checkers/catalogue.h"
#include "core/common/status.h"
#include "core/engine/learned_checker.h"
#include "core/engine/random_model.h"

namespace scn::checkers {
namespace {

CheckerInfo MakeInfo(std::string name, std::string description, bool exact, bool probabilistic) {
  CheckerInfo info;
  info.name = std::move(name);
  info.description = std::move(description);
  info.exact = exact;
  info.probabilistic = probabilistic;
  return info;
}

const std::vector<CheckerParam> kLearnedParams = {
    {"precision", "auto",
     "auto (bf16 where the CPU has AVX512_BF16, else float32) | float32 | bf16 (classifier in "
     "bf16, refined in float32 near the model's thresholds) | bf16-full (encoders too)"},
    {"max_scene_points", "0", "scene point budget (0: the model's)"},
    {"free_space_margin", "-1",
     "score 0 without the network for a pose whose object stays farther than this (m) from "
     "every scene point in the volume (below 0: off)"},
};

absl::StatusOr<int64_t> MaxScenePoints(const CheckerParams& p) {
  return p.Int("max_scene_points", 0, std::numeric_limits<int32_t>::max());
}

absl::StatusOr<double> FreeSpaceMargin(const CheckerParams& p) {
  return p.Double("free_space_margin", -1e9, 10);
}

absl::StatusOr<LearnedCheckerOptions> LearnedOptions(const CheckerParams& p,
                                                     const CheckerEnvironment& env) {
  LearnedCheckerOptions lo;
  // The environment's threads per call, else (0) every core, as the
  // baselines take. The engine's pool shares its workers among concurrent
  // calls (each caller works on its own loop too), so with several server
  // workers busy at once the machine runs at most workers + cores - 1
  // threads; a lone client (a planner waiting on its one policy call) gets
  // every core (scripts/bench_checker_threads.sh measures both).
  lo.threads = env.threads;
  auto precision = ParseEnginePrecision(p.String("precision"));
  if (!precision.ok())
    return absl::InvalidArgumentError(
        absl::StrCat("checker parameter precision: ", precision.status().message()));
  lo.precision = *precision;
  SCN_ASSIGN_OR_RETURN(lo.max_scene_points, MaxScenePoints(p));
  SCN_ASSIGN_OR_RETURN(lo.free_space_margin, FreeSpaceMargin(p));
  return lo;
}

absl::StatusOr<CreatedChecker> LearnedCreated(
    absl::StatusOr<std::unique_ptr<LearnedChecker>> checker, const std::string& source,
    const std::string& kind) {
  if (!checker.ok()) return checker.status();
  CreatedChecker created;
  created.metadata = LearnedModelMetadata((*checker)->config(), (*checker)->fingerprint(),
                                          (*checker)->scene_point_budget(), source);
  created.metadata["kind"] = kind;
  created.metadata["kernels"] = (*checker)->kernel_name();
  created.metadata["threads"] = absl::StrFormat("%d", (*checker)->threads());
  created.metadata["precision"] = EnginePrecisionName((*checker)->options().precision);
  if ((*checker)->options().free_space_margin >= 0)
    created.metadata["free_space_margin"] =
        absl::StrFormat("%g", (*checker)->options().free_space_margin);
  created.checker = std::move(*checker);
  return created;
}

template <typename T>
absl::StatusOr<CreatedChecker> Baseline(absl::StatusOr<std::unique_ptr<T>> checker) {
  if (!checker.ok()) return checker.status();
  CreatedChecker created;
  created.metadata["kind"] = "baseline";
  created.checker = std::move(*checker);
  return created;
}

CheckerParam ContainmentParam(bool on) {
  return {"containment", on ? "true" : "false",
          "also collide when one reconstructed solid contains the other"};
}

// mc-fcl-tuned and mc-fcl-fill: point fields (scene 1 cm / 7.5 mm balls,
// object 5 mm / 4 mm), fill below seen surfaces on or off.
absl::StatusOr<CreatedChecker> TunedMcFcl(const CheckerParams& p, const CheckerEnvironment& env,
                                          bool fill_below) {
  baselines::McFclOptions o;
  o.threads = env.threads;
  o.scene_field.fill_below = fill_below;
  o.object_field.fill_below = fill_below;
  SCN_ASSIGN_OR_RETURN(o.containment, p.Bool("containment"));
  return Baseline(baselines::McFclChecker::Create(o));
}

// mc-sdf-*: point fields without the table-top fill (the paper's protocol).
absl::StatusOr<baselines::McSdfOptions> SdfOptions(const CheckerEnvironment& env) {
  baselines::McSdfOptions o;
  o.threads = env.threads;
  o.scene_field.fill_below = false;
  o.object_field.fill_below = false;
  return o;
}

std::mutex& DeviceFactoryMutex() {
  static std::mutex mu;
  return mu;
}
LearnedDeviceFactory& DeviceFactory() {
  static LearnedDeviceFactory factory;
  return factory;
}

// "learned" on a device other than the CPU engine.
absl::StatusOr<CreatedChecker> LearnedOnDevice(const CheckerParams& p,
                                               const CheckerEnvironment& env,
                                               const std::string& device) {
  // auto is float32 on a libtorch device.
  if (p.String("precision") != "float32" && p.String("precision") != "auto")
    return absl::InvalidArgumentError(absl::StrCat(
        "checker 'learned': precision=", p.String("precision"),
        " is the CPU engine's; device=", device, " runs float32"));
  SCN_ASSIGN_OR_RETURN(const double free_space_margin, FreeSpaceMargin(p));
  if (free_space_margin >= 0)
    return absl::InvalidArgumentError(absl::StrCat(
        "checker 'learned': free_space_margin is the CPU engine's; device=", device,
        " scores every pose"));
  LearnedDeviceRequest request;
  request.model = p.String("model");
  // torch-cpu: libtorch's own CPU kernels (a reference; "cpu" is the engine).
  request.device = device == "torch-cpu" ? "cpu" : device;
  SCN_ASSIGN_OR_RETURN(request.max_scene_points, MaxScenePoints(p));
  LearnedDeviceFactory factory;
  {
    std::lock_guard<std::mutex> lock(DeviceFactoryMutex());
    factory = DeviceFactory();
  }
  if (!factory)
    return absl::FailedPreconditionError(absl::StrCat(
        "checker 'learned': device=", device,
        " needs the libtorch learned checker, which this build leaves out (its serving "
        "binaries link no libtorch); build with -DSCN_LIBTORCH_CHECKER=ON against a CUDA "
        "libtorch (scripts/gpu_bench.sh)"));
  return factory(request, env);
}

void RegisterLearned(CheckerCatalogue* c) {
  CheckerInfo learned = MakeInfo("learned",
                      "the SceneCollisionNet network (scene voxel encoder, object PointNet++, "
                      "MLP), torch-free inference",
                      /*exact=*/false, /*probabilistic=*/true);
  learned.precisions = {"auto", "float32", "bf16", "bf16-full"};
  learned.params = kLearnedParams;
  learned.params.insert(learned.params.begin(), {"model", "", "model file (required)"});
  learned.params.push_back(
      {"device", "cpu",
       "cpu (the torch-free engine) | cuda | cuda:N | torch-cpu (libtorch's CPU kernels, a "
       "reference): libtorch devices need a build with SCN_LIBTORCH_CHECKER"});
  c->Register(learned, [](const CheckerParams& p, const CheckerEnvironment& env)
                           -> absl::StatusOr<CreatedChecker> {
    const std::string& model = p.String("model");
    if (model.empty())
      return absl::InvalidArgumentError("checker 'learned' needs its model file (parameter model)");
    const std::string& device = p.String("device");
    if (device != "cpu") return LearnedOnDevice(p, env, device);
    SCN_ASSIGN_OR_RETURN(LearnedCheckerOptions lo, LearnedOptions(p, env));
    return LearnedCreated(LearnedChecker::Load(model, lo), model, "learned");
  });

  // The same engine on calibrated random weights: answers are meaningless,
  // costs are real. For load tests and benchmarks without a trained model.
  CheckerInfo random = MakeInfo("learned-random",
                     "the learned engine on random calibrated weights (load tests only: answers "
                     "are noise)",
                     /*exact=*/false, /*probabilistic=*/true);
  random.precisions = learned.precisions;
  random.params = kLearnedParams;
  random.params.push_back({"seed", "1", "seed of the random weights"});
  c->Register(random, [](const CheckerParams& p, const CheckerEnvironment& env)
                          -> absl::StatusOr<CreatedChecker> {
    SCN_ASSIGN_OR_RETURN(LearnedCheckerOptions lo, LearnedOptions(p, env));
    SCN_ASSIGN_OR_RETURN(const uint64_t seed, p.Uint64("seed"));
    SCN_ASSIGN_OR_RETURN(ModelFile file, CalibratedRandomModel(ModelConfig{}, seed));
    return LearnedCreated(LearnedChecker::FromModelFile(std::move(file), lo, "random"),
                          absl::StrFormat("random weights, seed %d", seed), "random");
  });
}

void RegisterBaselines(CheckerCatalogue* c) {
  CheckerInfo pd = MakeInfo("point-distance",
                 "exact nearest-point distance between the posed object cloud and the scene "
                 "cloud; collision when closer than the clearance (non-learned baseline)",
                 /*exact=*/true, /*probabilistic=*/false);
  pd.params = {{"clearance", "0.01", "collision when a point pair is closer than this (m)"},
               {"max_object_points", "1024", "object clouds subsampled to this many (0: all)"}};
  c->Register(pd, [](const CheckerParams& p,
                     const CheckerEnvironment&) -> absl::StatusOr<CreatedChecker> {
    baselines::PointDistanceOptions o;
    SCN_ASSIGN_OR_RETURN(o.clearance, p.Double("clearance", 0.002, 0.1));
    SCN_ASSIGN_OR_RETURN(o.max_object_points,
                         p.Int("max_object_points", 0, std::numeric_limits<int32_t>::max()));
    SCN_ASSIGN_OR_RETURN(CreatedChecker created,
                         Baseline(baselines::PointDistanceChecker::Create(o)));
    created.metadata["clearance_m"] = absl::StrFormat("%g", o.clearance);
    created.metadata["max_object_points"] = absl::StrFormat("%d", o.max_object_points);
    return created;
  });

  CheckerInfo mc = MakeInfo("mc-fcl",
                 "the published reconstruction baseline: 1 cm occupancy grids of both clouds, "
                 "marching cubes, FCL mesh-mesh",
                 /*exact=*/false, /*probabilistic=*/false);
  mc.params = {{"pitch", "0.01", "occupancy grid pitch of both clouds (m)"},
               ContainmentParam(false)};
  c->Register(mc, [](const CheckerParams& p,
                     const CheckerEnvironment& env) -> absl::StatusOr<CreatedChecker> {
    baselines::McFclOptions o;
    o.threads = env.threads;
    o.reconstruction = baselines::MeshReconstruction::kOccupancy;
    SCN_ASSIGN_OR_RETURN(o.scene_occupancy.pitch, p.Double("pitch", 0.002, 0.1));
    o.object_occupancy.pitch = o.scene_occupancy.pitch;
    SCN_ASSIGN_OR_RETURN(o.containment, p.Bool("containment"));
    return Baseline(baselines::McFclChecker::Create(o));
  });

  CheckerInfo tuned = MakeInfo("mc-fcl-tuned",
                    "marching cubes on point fields (scene 1 cm / 7.5 mm balls, object 5 mm / "
                    "4 mm), FCL mesh-mesh, containment check",
                    /*exact=*/false, /*probabilistic=*/false);
  tuned.params = {ContainmentParam(true)};
  c->Register(tuned, [](const CheckerParams& p, const CheckerEnvironment& env) {
    return TunedMcFcl(p, env, /*fill_below=*/false);
  });
  CheckerInfo fill = MakeInfo("mc-fcl-fill",
                   "mc-fcl-tuned with the table-top fill (space below seen surfaces is solid)",
                   /*exact=*/false, /*probabilistic=*/false);
  fill.params = {ContainmentParam(true)};
  c->Register(fill, [](const CheckerParams& p, const CheckerEnvironment& env) {
    return TunedMcFcl(p, env, /*fill_below=*/true);
  });

  CheckerInfo sdf_scene = MakeInfo("mc-sdf-scene",
                        "object cloud points looked up in the scene's point field (trilinear)",
                        /*exact=*/false, /*probabilistic=*/true);
  sdf_scene.params = {{"max_object_points", "1024", "object query points (>= 1)"}};
  c->Register(sdf_scene, [](const CheckerParams& p, const CheckerEnvironment& env)
                             -> absl::StatusOr<CreatedChecker> {
    SCN_ASSIGN_OR_RETURN(baselines::McSdfOptions o, SdfOptions(env));
    SCN_ASSIGN_OR_RETURN(o.max_object_points,
                         p.Int("max_object_points", 1, std::numeric_limits<int32_t>::max()));
    return Baseline(baselines::McSdfSceneChecker::Create(o));
  });
  CheckerInfo sdf_object = MakeInfo("mc-sdf-object",
                         "scene points near the object looked up in the object's point field, "
                         "plus containment",
                         /*exact=*/false, /*probabilistic=*/true);
  c->Register(sdf_object, [](const CheckerParams&, const CheckerEnvironment& env)
                              -> absl::StatusOr<CreatedChecker> {
    SCN_ASSIGN_OR_RETURN(baselines::McSdfOptions o, SdfOptions(env));
    return Baseline(baselines::McSdfObjectChecker::Create(o));
  });

  CheckerInfo gt = MakeInfo("ground-truth",
                 "FCL on the true meshes with the dataset labeller's rule (the reference; "
                 "needs meshes, so benchmarks only)",
                 /*exact=*/true, /*probabilistic=*/false);
  gt.robot_links = false;
  gt.input = CheckerInput::kMeshes;
  c->Register(gt, [](const CheckerParams&,
                     const CheckerEnvironment& env) -> absl::StatusOr<CreatedChecker> {
    baselines::GroundTruthOptions o;
    o.threads = env.threads;
    SCN_ASSIGN_OR_RETURN(CreatedChecker created,
                         Baseline(baselines::GroundTruthChecker::Create(o)));
    created.metadata["kind"] = "reference";
    return created;
  });
}

}  // namespace

std::map<std::string, std::string> LearnedModelMetadata(const ModelConfig& mc,
                                                        uint32_t fingerprint,
                                                        int64_t scene_point_budget,
                                                        const std::string& source) {
  std::map<std::string, std::string> m = {
      {"model", source},
      {"model_preset", mc.name},
      {"fingerprint", absl::StrFormat("%08x", fingerprint)},
      {"scene_points", absl::StrFormat("%d", scene_point_budget)},
      {"object_points", absl::StrFormat("%d", mc.object_points)},
      {"default_threshold", absl::StrFormat("%g", mc.default_threshold)}};
  // The planner reads it from ServerInfo (client/service_scorer.cc).
  if (mc.planner_threshold > 0)
    m["planner_threshold"] = absl::StrFormat("%g", mc.planner_threshold);
  // Per-question operating points, under the keys a service scorer reads
  // (planner_threshold.<ThresholdOverrides field>).
  for (const auto& [key, t] : {std::pair{"gripper_pose", mc.planner_gripper_threshold},
                               std::pair{"configuration", mc.planner_configuration_threshold},
                               std::pair{"mppi", mc.planner_mppi_threshold}})
    if (t > 0) m[absl::StrCat("planner_threshold.", key)] = absl::StrFormat("%g", t);
  return m;
}

void InstallLearnedDeviceFactory(LearnedDeviceFactory factory) {
  std::lock_guard<std::mutex> lock(DeviceFactoryMutex());
  DeviceFactory() = std::move(factory);
}

void RegisterBuiltinCheckers(CheckerCatalogue* catalogue) {
  RegisterLearned(catalogue);
  RegisterBaselines(catalogue);
}

}  // namespace scn::checkers
