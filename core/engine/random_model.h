// Random-weight models for tests and benchmarks when no trained model is at
// hand. Plain RandomModelFile weights (uniform +-1/sqrt(fan_in)) shrink the
// activations layer by layer, so every probability comes out near one value
// and a decision-agreement test would be vacuous. This scales weights to
// He-uniform (+-sqrt(6/fan_in)) and then calibrates the output layer on
// probe queries of a synthetic pair: the median probability sits at the
// model's default threshold and logits have standard deviation `logit_std`
// (a pessimistic case for decision flips: half the queries lie on each side
// of the threshold, many of them close to it).
#pragma once

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"

namespace scn {

absl::StatusOr<ModelFile> CalibratedRandomModel(const ModelConfig& config, uint64_t seed,
                                                double logit_std = 2.0);

}  // namespace scn
