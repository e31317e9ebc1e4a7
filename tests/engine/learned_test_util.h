// Shared by the learned checker's tests: a compact random-weight model
// file, synthetic pairs and random poses.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/model/model_config.h"
#include "core/world/pair.h"

namespace scn::testing_util {

ModelConfig Compact();
// A compact random-weight model (calibrated: probabilities spread around
// the default threshold, see random_model.h) saved to a temporary file, once
// per process.
const std::string& CompactModelPath();
// A synthetic pair: by default scene and object counts that need no
// subsampling (below config.scene_points; exactly config.object_points).
PairSample Pair(uint64_t seed, int scene_points = 20000, int object_points = 1024);
// n random poses X_MO (rows of 12): translations over the volume plus
// `margin` (so some are outside), uniform rotations.
std::vector<float> RandomPoses(int64_t n, uint64_t seed, double margin = 0.05);

}  // namespace scn::testing_util
