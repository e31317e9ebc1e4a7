// SceneCollisionNet architecture and scene-volume configuration. Torch-free:
// the serving engine, the model file reader and the baselines use it.
//
// Frames: the network works in the model frame M (table top at z = 0, table
// centre at the origin, metres). X_MW maps the caller's world frame W into M
// (p_M = X_MW * p_W); datasets are already expressed in M.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/pose_rows.h"
#include "core/geometry/types.h"

namespace scn {

// One PointNet++ single-scale set-abstraction level.
struct SetAbstractionConfig {
  int centroids = 0;     // farthest-point samples; 0 = group-all
  double radius = 0.0;   // ball radius in metres (unused for group-all)
  int neighbours = 0;    // points per ball (unused for group-all)
  std::vector<int> mlp;  // output widths of the shared MLP layers
};

struct ModelConfig {
  std::string name = "paper";  // preset name, informational
  // Scene volume in M (metres) and fine voxel size; see GridDims().
  Vec3 volume_lower{kModelVolumeMin_M[0], kModelVolumeMin_M[1], kModelVolumeMin_M[2]};
  Vec3 volume_upper{kModelVolumeMax_M[0], kModelVolumeMax_M[1], kModelVolumeMax_M[2]};
  Vec3 voxel_size{0.125, 0.1, 0.09};
  Pose X_MW = Pose::Identity();

  // Scene encoder.
  std::vector<int> scene_point_mlp{128, 256};
  int scene_conv1 = 512;  // also the deconvolution's output width
  int scene_conv2 = 1024;
  // Object encoder (PointNet++ SSG): SA1, SA2, then group-all SA3 and FC.
  SetAbstractionConfig sa1{256, 0.02, 64, {64, 128}};
  SetAbstractionConfig sa2{64, 0.04, 128, {128, 256}};
  std::vector<int> sa3_mlp{256, 512};
  std::vector<int> object_fc{1024, 1024};
  // Classifier hidden widths; a final 1-wide layer gives the logit.
  std::vector<int> classifier{1024, 256};

  int object_points = 1024;         // object cloud resampled to exactly this many
  int scene_points = 32768;         // scene cloud capped at this many (in-volume)
  double default_threshold = 0.45;  // collision iff probability > threshold
  // The planner's operating point, when the model card chose one from the
  // rearrangement episodes (0: none, the planner uses default_threshold).
  // default_threshold maximises per-query accuracy on validation pairs; a
  // planner trades objects placed for contacts, and reads its point off a
  // threshold sweep of the episodes (scn_bench_rearrange --thresholds).
  double planner_threshold = 0;
  // Per-question operating points of the planner's checks (0: the one
  // above), when a model card chose them on the planner's recorded,
  // labelled questions and its episodes: the gripper poses of grasp
  // selection, the arm's configurations (grasps, pre-grasps, placements),
  // MPPI's rollout checks (planning::ThresholdOverrides' fields). A user's
  // planner flags still override them.
  double planner_gripper_threshold = 0;
  double planner_configuration_threshold = 0;
  double planner_mppi_threshold = 0;

  // Derived sizes.
  std::array<int, 3> GridDims() const;        // fine grid, e.g. 8 x 16 x 4
  std::array<int, 3> CoarseGridDims() const;  // after one 2x pooling
  int NumFineVoxels() const;
  int NumCoarseVoxels() const;
  int SceneFeatureWidth() const { return 2 * scene_conv1; }
  int ObjectFeatureWidth() const { return object_fc.empty() ? 0 : object_fc.back(); }
  static constexpr int kPoseFeatureWidth = 9;  // offset 3 + rotation 6
  int ClassifierInputWidth() const {
    return ObjectFeatureWidth() + SceneFeatureWidth() + kPoseFeatureWidth;
  }
};

// Named presets: "paper" (the published sizes) and "compact" (every width
// halved; same volume, voxels, sampling). NotFound for other names.
absl::StatusOr<ModelConfig> ModelConfigPreset(const std::string& name);
std::vector<std::string> ModelConfigPresetNames();

// Consistency checks: positive sizes, grid dims that are integers and
// divisible by 4 (two poolings), centroids <= points, and so on.
absl::Status ValidateModelConfig(const ModelConfig& config);

// JSON text of the config (stable key names, documented in
// docs/model_format.md) and its inverse, which also validates.
std::string ModelConfigToJson(const ModelConfig& config, int indent = -1);
absl::StatusOr<ModelConfig> ModelConfigFromJson(const std::string& json_text);

// Name and shape of every weight tensor a model of this config has, in the
// file's canonical order. Layouts are libtorch's: Linear [out, in], Conv3d
// [out, in, k, k, k], ConvTranspose3d [in, out, k, k, k].
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
};
std::vector<TensorSpec> ExpectedTensors(const ModelConfig& config);
int64_t NumParameters(const ModelConfig& config);

}  // namespace scn
