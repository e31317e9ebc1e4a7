#include "core/checkers/torch_learned.h"

#include "core/checkers/catalogue.h"
#include "core/checkers/torch_checker.h"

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
    CreatedChecker created;
    created.metadata = LearnedModelMetadata((*checker)->config(), (*checker)->fingerprint(),
                                            (*checker)->scene_point_budget(), request.model);
    created.metadata["kind"] = "learned";
    created.metadata["kernels"] = "libtorch";
    created.metadata["device"] = (*checker)->device();
    created.metadata["precision"] = "float32";
    created.checker = std::move(*checker);
    return created;
  });
}

}  // namespace scn::checkers
