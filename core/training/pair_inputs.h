// The network inputs of one labelled pair (core/world/pair.h): the scene and
// object inputs of core/model/inputs.h plus the query pose features and the
// labels of the in-volume queries. Training, evaluation and the libtorch
// checker use these; the serving engine computes its own query features
// (core/engine/learned_inputs.h) by the same rule.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/inputs.h"
#include "core/model/model_config.h"
#include "core/world/pair.h"

namespace scn {

// Queries: pose features for the classifier. Poses are n x 7
// [tx ty tz qw qx qy qz] = X_MQ; the quaternion is normalised.
struct QueryInput {
  std::vector<float> features;     // m x 9: offset (3), R00 R10 R20 R01 R11 R21
  std::vector<int32_t> voxel;      // m, flat coarse voxel index, x-major
  std::vector<int32_t> index;      // m, row of the pose in the input
  std::vector<uint8_t> in_volume;  // n, per input pose
  int64_t size() const { return static_cast<int64_t>(voxel.size()); }
};
// A pose is in the volume iff its translation t satisfies lower <= t < upper
// on every axis (PointInVolume, core/geometry/pose_rows.h: every checker's
// rule); its coarse voxel is j = floor((t - lower) / (2 voxel)) clamped to
// the grid. Non-finite or zero quaternions count as out of volume.
QueryInput PrepareQueries(const ModelConfig& config, const PoseArray& poses_MQ);

// Everything the network needs for one pair, plus labels of the in-volume
// queries (training and evaluation).
struct PreparedPair {
  uint64_t pair_index = 0;
  SceneInput scene;
  ObjectInput object;
  QueryInput queries;
  std::vector<float> labels;  // queries.size(), 0 or 1
};
absl::StatusOr<PreparedPair> PreparePair(const ModelConfig& config, const PairSample& pair);

}  // namespace scn
