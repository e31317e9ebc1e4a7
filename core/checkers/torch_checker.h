// The learned checker on a libtorch device: the GPU path of the service
// ("a planner process talking to a GPU server"). Same model file, same
// inputs as the torch-free CPU engine (core/engine/learned_inputs.h: the
// scene points kept, the object resampling, the pose features and the
// out-of-volume rule), with core/training's libtorch modules running the
// network's three stages on the device:
//   - a scene encodes to W_vox f_vox per coarse voxel (Vc x h1, on the
//     device), an object to W_obj f_obj + b1 (h1) and its centroid: the
//     factorised first layer of the classifier, as the engine caches it;
//   - a batch of poses is one gather-add plus the classifier's remaining
//     layers, run over up to max_batch_rows rows per device call (robot
//     queries: every link of every configuration in one batch).
// Probabilities equal the engine's float32 answers to float rounding (the
// unit test checks 1e-4 on the CPU device); out-of-volume poses get 0 and
// their flag, as every checker.
//
// Devices: "cuda", "cuda:N" (FailedPrecondition when this libtorch has no
// usable CUDA device: Debian's libtorch is CPU-only) and "cpu" (libtorch's
// CPU kernels: the reference the tests compare, not a fast path; the
// torch-free engine is the CPU checker to serve).
//
// Frames, layouts, validation and thread safety: see
// core/engine/collision_checker.h. Concurrent calls share the device (on
// CUDA they queue on its default stream); float32 only.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"

namespace scn {

namespace internal {
struct NetState;  // core/training/net_torch.h
}  // namespace internal

struct TorchCheckerOptions {
  std::string device = "cuda";  // "cuda", "cuda:N" or "cpu"
  // Scene point budget: 0 keeps the model's config.scene_points (as
  // LearnedCheckerOptions::max_scene_points).
  int64_t max_scene_points = 0;
  uint64_t sampling_seed = 0;  // scene/object subsampling, as the engine's
  // Pose rows (poses, or links x configurations) per device call: bounds
  // the device memory of one call (about 4 x h1 floats a row).
  int64_t max_batch_rows = 262'144;
  // libtorch's CPU threads (process-wide) when the device is "cpu"; 0
  // leaves them as they are.
  int cpu_threads = 0;
};

class TorchLearnedChecker : public CollisionChecker {
 public:
  ~TorchLearnedChecker() override;

  // Errors as LearnedChecker::Load, plus FailedPrecondition for a CUDA
  // device this libtorch cannot use and InvalidArgument for a bad device
  // name or option.
  static absl::StatusOr<std::unique_ptr<TorchLearnedChecker>> Load(
      const std::string& model_path, const TorchCheckerOptions& options = {});
  static absl::StatusOr<std::unique_ptr<TorchLearnedChecker>> FromModelFile(
      ModelFile file, const TorchCheckerOptions& options = {},
      const std::string& source = "model");

  CheckerCapabilities capabilities() const override;
  const ModelConfig& config() const;
  const TorchCheckerOptions& options() const { return options_; }
  std::string device() const;  // as libtorch names it: "cpu", "cuda:0"
  int64_t scene_point_budget() const;
  uint32_t fingerprint() const { return fingerprint_; }

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;
  absl::Status DoScoreLinks(const SceneEncoding& scene, const ObjectEncoding* const* links,
                            int num_links, const float* poses, int64_t num_configs,
                            float* probabilities, uint8_t* out_of_volume) const override;

 private:
  TorchLearnedChecker() = default;
  // Scores rows r in [0, rows): pose row r against objects[r % num_objects].
  absl::Status ScoreRows(const SceneEncoding& scene, const ObjectEncoding* const* objects,
                         int num_objects, const float* poses, int64_t rows,
                         float* probabilities, uint8_t* out_of_volume) const;

  TorchCheckerOptions options_;
  uint32_t fingerprint_ = 0;
  std::unique_ptr<internal::NetState> state_;
};

}  // namespace scn
