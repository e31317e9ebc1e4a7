// Helpers shared by the model tests: a small config and an in-memory source.
#pragma once

#include <vector>

#include "core/model/model_config.h"
#include "core/world/pair.h"

namespace scn::testing {

// Tiny widths and fewer points: seconds to train on two cores.
ModelConfig TinyConfig();

// A finite PairSource over a vector of pairs.
class VectorPairSource : public PairSource {
 public:
  explicit VectorPairSource(std::vector<PairSample> pairs) : pairs_(std::move(pairs)) {}
  absl::StatusOr<PairSample> Next() override;
  absl::Status Rewind() override {
    next_ = 0;
    return absl::OkStatus();
  }
  int64_t size() const override { return static_cast<int64_t>(pairs_.size()); }

 private:
  std::vector<PairSample> pairs_;
  size_t next_ = 0;
};

// `count` synthetic pairs with seeds first_seed, first_seed + 1, ...
std::vector<PairSample> SyntheticPairs(int count, uint64_t first_seed, int scene_points,
                                       int object_points, int queries);

}  // namespace scn::testing
