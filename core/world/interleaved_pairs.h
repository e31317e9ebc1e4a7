// Training on two pair sources at once: generated pairs and the planner's
// recorded questions (scn queries-to-shards). The second set is small and
// its share has to be set, not left to its size: a few hundred recorded
// questions beside 8,192 generated pairs would be 3% of what the model sees.
#pragma once

#include <cstdint>
#include <memory>

#include "absl/status/statusor.h"
#include "core/world/pair.h"

namespace scn {

// Yields pair i from `second` when a seeded draw for i falls under
// `second_share`, else from `first`. The draw depends only on (seed, i), so
// a source opened at pair n (a resumed run) continues the same sequence:
// Create replays the first n draws and skips each source by its count.
// Each source rewinds when it runs out; the interleaving is endless.
class InterleavedPairSource : public PairSource {
 public:
  // InvalidArgument for a null or empty source or a share outside [0, 1].
  static absl::StatusOr<std::unique_ptr<InterleavedPairSource>> Create(
      std::unique_ptr<PairSource> first, std::unique_ptr<PairSource> second, double second_share,
      uint64_t seed, int64_t first_pair = 0);

  absl::StatusOr<PairSample> Next() override;
  // Back to pair 0 of the sequence and of both sources.
  absl::Status Rewind() override;
  int64_t size() const override { return -1; }

  // Whether pair `index` of the sequence comes from the second source.
  static bool FromSecond(uint64_t seed, int64_t index, double second_share);

 private:
  InterleavedPairSource(std::unique_ptr<PairSource> first, std::unique_ptr<PairSource> second,
                        double second_share, uint64_t seed);

  std::unique_ptr<PairSource> first_, second_;
  double second_share_;
  uint64_t seed_;
  int64_t next_index_ = 0;
};

}  // namespace scn
