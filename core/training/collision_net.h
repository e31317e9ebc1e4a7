// SceneCollisionNet inference facade (libtorch hidden behind a pointer to
// implementation, so including this header costs nothing).
//
// Frames and units: scene clouds are in the model frame M, object clouds in
// the object's centroid frame Q, poses are X_MQ rows [tx ty tz qw qx qy qz]
// (metres, unit quaternion), all row-major float32. Thread-safety: Predict()
// and Export() may be called concurrently; training (trainer.h) must not run
// on the same instance at the same time.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"
#include "core/world/pair.h"

namespace scn {

namespace internal {
struct NetState;  // libtorch module and device; core/training/net_torch.h
}  // namespace internal

// Sets libtorch's intra-op thread count (process-wide; libtorch starts with
// one thread here).
void SetModelThreads(int threads);

class CollisionNet {
 public:
  ~CollisionNet();
  CollisionNet(const CollisionNet&) = delete;
  CollisionNet& operator=(const CollisionNet&) = delete;

  // A freshly initialised network (libtorch default init, seeded).
  // `device` is "cpu", "cuda" or "cuda:N"; FailedPrecondition when this
  // libtorch has no CUDA.
  static absl::StatusOr<std::unique_ptr<CollisionNet>> Create(const ModelConfig& config,
                                                              uint64_t seed,
                                                              const std::string& device = "cpu");
  // Reads and validates a model file (model_file.h errors pass through).
  static absl::StatusOr<std::unique_ptr<CollisionNet>> Load(const std::string& path,
                                                            const std::string& device = "cpu");
  static absl::StatusOr<std::unique_ptr<CollisionNet>> FromLoaded(const LoadedModel& model,
                                                                  const std::string& device);

  // Collision probabilities of n poses of one object in one scene.
  // probability[i] is in [0, 1] and in_volume[i] = 1 for poses inside the
  // scene volume; out-of-volume poses get NaN and in_volume[i] = 0 (the
  // network does not score them). Both buffers hold n values, owned by the
  // caller. InvalidArgument for an empty or non-finite object cloud.
  absl::Status Predict(const PointCloud& scene_M, const PointCloud& object_Q,
                       const PoseArray& poses_MQ, float* probability, uint8_t* in_volume) const;

  // The weights and metadata as a model file; `training_json` is a JSON
  // object recorded under metadata["training"] ("{}" for none).
  ModelFile Export(const std::string& training_json = "{}") const;
  absl::Status Save(const std::string& path, const std::string& training_json = "{}") const;

  const ModelConfig& config() const;
  std::string device() const;
  int64_t num_parameters() const;

  internal::NetState& state() { return *state_; }
  const internal::NetState& state() const { return *state_; }

 private:
  explicit CollisionNet(std::unique_ptr<internal::NetState> state);
  std::unique_ptr<internal::NetState> state_;
};

}  // namespace scn
