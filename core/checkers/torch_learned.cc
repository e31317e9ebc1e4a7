#include "core/checkers/torch_learned.h"

#include "absl/strings/str_format.h"
#include "core/checkers/catalogue.h"
#include "core/model/torch_checker.h"

namespace scn::checkers {

void InstallTorchLearnedDevices() {
  InstallLearnedDeviceFactory([](const LearnedDeviceRequest& request,
                                 const CheckerEnvironment& env)
                                  -> absl::StatusOr<CreatedChecker> {
    TorchCheckerOptions options;
    options.device = request.device;
    options.max_scene_points = request.max_scene_points;
    options.cpu_threads = env.threads;
    auto checker = TorchLearnedChecker::Load(request.model, options);
    if (!checker.ok()) return checker.status();
    const ModelConfig& mc = (*checker)->config();
    CreatedChecker created;
    created.metadata["kind"] = "learned";
    created.metadata["model"] = request.model;
    created.metadata["model_preset"] = mc.name;
    created.metadata["fingerprint"] = absl::StrFormat("%08x", (*checker)->fingerprint());
    created.metadata["scene_points"] = absl::StrFormat("%d", (*checker)->scene_point_budget());
    created.metadata["object_points"] = absl::StrFormat("%d", mc.object_points);
    created.metadata["default_threshold"] = absl::StrFormat("%g", mc.default_threshold);
    created.metadata["kernels"] = "libtorch";
    created.metadata["device"] = (*checker)->device();
    created.metadata["precision"] = "float32";
    created.checker = std::move(*checker);
    return created;
  });
}

}  // namespace scn::checkers
