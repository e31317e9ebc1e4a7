// The learned collision checker: SceneCollisionNet served on the CPU without
// libtorch (packed weights, AVX-512 kernels when the CPU has them, a
// persistent thread pool, core/common's).
//
// Encodings cache only what a query needs: a scene is the projected first
// layer term W_vox f_vox of each of the 64 coarse voxels (64 x h1 floats), an
// object is W_obj f_obj + b1 (h1 floats) and its centroid. A query then costs
// a 9-wide product (offset and rotation) plus the remaining layers, run as
// blocked matrix products over blocks of poses.
//
// Frames, layouts, validation and thread safety: see collision_checker.h.
// Specifically for this checker:
//   - Scene clouds are in the model frame M; points outside the model volume
//     [lower, upper) are dropped; if more than the point budget remain
//     (config.scene_points, or max_scene_points when smaller), a seeded
//     uniform subset of that size is kept (same cloud, same subset).
//   - Object clouds are in their frame O and centred on their centroid c
//     (InvalidArgument if a point lies more than 100 m from it);
//     resampled to exactly config.object_points: used as given when the
//     count matches, cycled (point i mod n) when fewer, a seeded uniform
//     subset in input order when more.
//   - A pose X_MO scores the network query X_MQ = X_MO * Translation(c). The
//     query position t_MQ = R c + t is rounded to float (as the model's pose
//     input is); it is out of volume unless lower <= t_MQ < upper on every
//     axis (CentroidInVolume, core/geometry/pose_rows.h: every checker's rule). Out-of-volume poses are flagged and get probability 0; they are
//     never run through the network.
//   - Probabilities equal core/training's libtorch forward (CollisionNet) within
//     1e-4 in float32. bf16 (opt-in) runs the classifier's layers 2+ with
//     bf16 weights and activations (float accumulation): faster, with
//     probabilities moved a little (both measured in docs/engine.md,
//     Precision); queries near the refine thresholds are re-scored in
//     float32 (see LearnedCheckerOptions).
//     bf16-full (opt-in) also runs the encoders' large products in bf16:
//     the scene point-MLP layers after the first, both 3D convolutions and
//     the object's set-abstraction MLP layers after the first (inputs
//     rounded to bf16, float accumulation). Encodings then differ from
//     float32 everywhere, so the refinement re-scores only the classifier;
//     its effect on accuracy is measured by the trajectory benchmark.
//   - Encodings from another LearnedChecker over the same weights are
//     accepted (the model fingerprint must match); others are rejected with
//     InvalidArgument.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"

namespace scn {

class ThreadPool;  // core/common/parallel_for.h

namespace internal {
class EngineNet;
struct Bf16Refine;
}  // namespace internal

enum class EnginePrecision {
  kFloat32,   // default; equal to the libtorch forward within 1e-4
  kBf16,      // classifier layers 2+ in bf16 (needs AVX512_BF16)
  kBf16Full,  // and the encoders' large products (see above)
  // kBf16 where the CPU has AVX512_BF16 and the model's classifier allows
  // it, else kFloat32; resolved when the checker is made (options()
  // then names the one in use). The service's default: with refinement at
  // the model's stored thresholds it decides as float32 there, and the
  // planner's episodes placed and touched the same (docs/engine.md).
  kAuto,
};

enum class EngineKernels {
  kAuto,     // AVX-512 when the CPU has it, else AVX2 + FMA, else portable loops
  kAvx2,     // AVX2 + FMA (FailedPrecondition without them; no bf16)
  kGeneric,  // portable loops only (tests; bf16 then runs emulated)
};

struct LearnedCheckerOptions {
  int threads = 0;  // threads per call, the caller included; 0 = hardware threads
  EnginePrecision precision = EnginePrecision::kFloat32;
  EngineKernels kernels = EngineKernels::kAuto;
  uint64_t sampling_seed = 0;  // scene/object subsampling
  // Scene point budget: 0 keeps the model's config.scene_points; a smaller
  // value subsamples the scene to it. The per-voxel max-pool makes the model
  // robust to it: the compact model, trained on 32,768 points, scores as
  // well with 4,096 (docs/benchmarks.md, row learned-fast), and the scene
  // encode, most of the per-pair cost, shrinks with the point MLP's share.
  int64_t max_scene_points = 0;
  // bf16 only: a query whose bf16 probability lies within this margin of a
  // refine threshold is scored again in float32, so decisions at those
  // thresholds agree with float32 unless the bf16 error exceeds the margin
  // (the largest measured error is below it: docs/engine.md, Precision). 0
  // turns refinement off.
  double bf16_refine_margin = 0.02;
  // Empty: the model's default threshold and the planner operating points
  // its file stores (ModelConfig::planner_*threshold).
  std::vector<double> bf16_refine_thresholds;
  // Free-space skip (off below 0): a pose whose object cannot come within
  // this many metres of any scene point kept in the volume scores 0 without
  // the network. The bound: up to 8 spheres covering the object's whole
  // cloud (as uploaded), each against a grid of lower bounds on the distance
  // to the scene's points (core/geometry's DistanceBoundGrid, cells of
  // free_space_cell metres), so a skipped pose
  // is one whose every point stays farther than the margin from every point
  // the model was given. Most robot links of a configuration are such
  // poses; what the network would have said there (it may infer hidden
  // surfaces near what it saw, not far from it) is what the margin bounds,
  // and the margin a model ships with is chosen on recorded, labelled
  // questions (docs/engine.md, Free-space skip). Such poses are not flagged
  // out of volume.
  double free_space_margin = -1;
  double free_space_cell = 0.015;
};

// Parses "float32" / "bf16" / "bf16-full"; InvalidArgument otherwise.
absl::StatusOr<EnginePrecision> ParseEnginePrecision(const std::string& name);
std::string EnginePrecisionName(EnginePrecision precision);

class LearnedChecker : public CollisionChecker {
 public:
  ~LearnedChecker() override;

  // Reads a model file (core/model/model_file.h): NotFound when the file is
  // missing, InvalidArgument when it is not a valid model (messages name the
  // file and the problem), InvalidArgument for bad options,
  // FailedPrecondition for bf16 on a CPU without AVX512_BF16 (kAuto falls
  // back to float32 there).
  static absl::StatusOr<std::unique_ptr<LearnedChecker>> Load(
      const std::string& model_path, const LearnedCheckerOptions& options = {});
  // The same from a model file in memory (validated the same way).
  static absl::StatusOr<std::unique_ptr<LearnedChecker>> FromModelFile(
      ModelFile file, const LearnedCheckerOptions& options = {},
      const std::string& source = "model");

  CheckerCapabilities capabilities() const override;
  const ModelConfig& config() const;
  const LearnedCheckerOptions& options() const { return options_; }
  int threads() const;
  // Scene points kept at most: config().scene_points, or max_scene_points
  // when that is set and smaller.
  int64_t scene_point_budget() const;
  // "avx512", "avx2" or "generic".
  std::string kernel_name() const;
  // CRC-32 over the model's metadata and weights.
  uint32_t fingerprint() const { return fingerprint_; }
  // Poses the free-space skip answered without the network, since loading.
  int64_t free_space_skips() const { return free_space_skips_.load(std::memory_order_relaxed); }
  // Poses the network scored, since loading.
  int64_t network_poses() const { return network_poses_.load(std::memory_order_relaxed); }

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
  LearnedChecker() = default;

  LearnedCheckerOptions options_;
  uint32_t fingerprint_ = 0;
  std::unique_ptr<internal::EngineNet> net_;
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<internal::Bf16Refine> refine_;
  mutable std::atomic<int64_t> free_space_skips_{0};
  mutable std::atomic<int64_t> network_poses_{0};
};

}  // namespace scn
