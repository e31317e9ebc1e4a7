// The checkers compiled into scn_server.
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/checker_registry.h"
#include "server/checkers/point_distance_checker.h"

#ifdef SCN_HAVE_LEARNED_CHECKER
#include <algorithm>
#include <thread>

#include "core/engine/learned_checker.h"
#include "core/engine/random_model.h"
#endif

namespace scn::service {

#ifdef SCN_HAVE_LEARNED_CHECKER
namespace {

// Engine threads per call: the flag, else the cores shared among the
// workers that may call at once (oversubscribing 2 cores costs more than
// it gives).
LearnedCheckerOptions EngineOptions(const CheckerOptions& options) {
  LearnedCheckerOptions lo;
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  lo.threads =
      options.threads > 0 ? options.threads : std::max(1, hw / std::max(1, options.workers));
  return lo;
}

absl::StatusOr<CreatedChecker> Finish(absl::StatusOr<std::unique_ptr<LearnedChecker>> checker,
                                      const std::string& source, const std::string& kind) {
  if (!checker.ok()) return checker.status();
  const ModelConfig& mc = (*checker)->config();
  CreatedChecker created;
  created.metadata["kind"] = kind;
  created.metadata["model"] = source;
  created.metadata["model_preset"] = mc.name;
  created.metadata["fingerprint"] = absl::StrFormat("%08x", (*checker)->fingerprint());
  created.metadata["scene_points"] = absl::StrFormat("%d", (*checker)->scene_point_budget());
  created.metadata["object_points"] = absl::StrFormat("%d", mc.object_points);
  created.metadata["default_threshold"] = absl::StrFormat("%g", mc.default_threshold);
  created.metadata["kernels"] = (*checker)->kernel_name();
  created.metadata["threads"] = absl::StrFormat("%d", (*checker)->threads());
  created.metadata["precision"] = EnginePrecisionName((*checker)->options().precision);
  created.checker = std::move(*checker);
  return created;
}

absl::StatusOr<LearnedCheckerOptions> LearnedOptions(const CheckerOptions& options) {
  LearnedCheckerOptions lo = EngineOptions(options);
  auto it = options.params.find("precision");
  if (it != options.params.end()) {
    auto p = ParseEnginePrecision(it->second);
    if (!p.ok()) return p.status();
    lo.precision = *p;
  }
  it = options.params.find("max_scene_points");
  if (it != options.params.end()) {
    int64_t v = 0;
    if (!absl::SimpleAtoi(it->second, &v) || v < 0)
      return absl::InvalidArgumentError(absl::StrCat(
          "max_scene_points must be a non-negative integer (0: the model's), got '", it->second,
          "'"));
    lo.max_scene_points = v;
  }
  return lo;
}

}  // namespace
#endif

void RegisterBuiltinCheckers(CheckerRegistry* registry) {
  registry->Register(
      "point-distance",
      "exact nearest-point distance between the posed object cloud and the scene cloud; "
      "collision when closer than the clearance (non-learned baseline)",
      [](const CheckerOptions& options) -> absl::StatusOr<CreatedChecker> {
        PointDistanceOptions pd;
        pd.clearance = options.clearance;
        pd.max_object_points = options.max_object_points;
        auto checker = PointDistanceChecker::Create(pd);
        if (!checker.ok()) return checker.status();
        CreatedChecker created;
        created.metadata["kind"] = "baseline";
        created.metadata["clearance_m"] = absl::StrFormat("%g", pd.clearance);
        created.metadata["max_object_points"] = absl::StrFormat("%d", pd.max_object_points);
        created.checker = std::move(*checker);
        return created;
      });

#ifdef SCN_HAVE_LEARNED_CHECKER
  registry->Register(
      "learned", "the SceneCollisionNet network (scene voxel encoder, object PointNet++, MLP)",
      [](const CheckerOptions& options) -> absl::StatusOr<CreatedChecker> {
        if (options.model_path.empty())
          return absl::InvalidArgumentError("the learned checker needs --model PATH");
        auto lo = LearnedOptions(options);
        if (!lo.ok()) return lo.status();
        return Finish(LearnedChecker::Load(options.model_path, *lo), options.model_path, "learned");
      });
  // The same engine on calibrated random weights: answers are meaningless,
  // costs are real. For load tests and benchmarks without a trained model.
  registry->Register(
      "learned-random",
      "the learned engine on random calibrated weights (load tests only: answers are noise)",
      [](const CheckerOptions& options) -> absl::StatusOr<CreatedChecker> {
        auto lo = LearnedOptions(options);
        if (!lo.ok()) return lo.status();
        uint64_t seed = 1;
        auto it = options.params.find("seed");
        if (it != options.params.end()) seed = std::stoull(it->second);
        auto file = CalibratedRandomModel(ModelConfig{}, seed);
        if (!file.ok()) return file.status();
        return Finish(LearnedChecker::FromModelFile(std::move(*file), *lo, "random"),
                      absl::StrFormat("random weights, seed %d", seed), "random");
      });
#endif
}

}  // namespace scn::service
