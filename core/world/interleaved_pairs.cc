#include "core/world/interleaved_pairs.h"

#include <utility>

#include "core/common/random.h"
#include "core/common/status.h"

namespace scn {
bool InterleavedPairSource::FromSecond(uint64_t seed, int64_t index, double second_share) {
  Rng draw(Rng::Mix(seed, static_cast<uint64_t>(index)));
  return draw.Uniform() < second_share;
}

InterleavedPairSource::InterleavedPairSource(std::unique_ptr<PairSource> first,
                                             std::unique_ptr<PairSource> second,
                                             double second_share, uint64_t seed)
    : first_(std::move(first)),
      second_(std::move(second)),
      second_share_(second_share),
      seed_(seed) {}

absl::StatusOr<std::unique_ptr<InterleavedPairSource>> InterleavedPairSource::Create(
    std::unique_ptr<PairSource> first, std::unique_ptr<PairSource> second, double second_share,
    uint64_t seed, int64_t first_pair) {
  if (!first || !second) return absl::InvalidArgumentError("interleaving needs two sources");
  if (first->size() == 0 || second->size() == 0) {
    return absl::InvalidArgumentError("interleaving: a source holds no pairs");
  }
  if (!(second_share >= 0.0 && second_share <= 1.0)) {
    return absl::InvalidArgumentError("interleaving: the second source's share must be in [0, 1]");
  }
  if (first_pair < 0) return absl::InvalidArgumentError("interleaving: negative first pair");
  int64_t from_second = 0;
  for (int64_t i = 0; i < first_pair; ++i) from_second += FromSecond(seed, i, second_share);
  SCN_RETURN_IF_ERROR(SkipPairs(*first, first_pair - from_second));
  SCN_RETURN_IF_ERROR(SkipPairs(*second, from_second));
  std::unique_ptr<InterleavedPairSource> source(
      new InterleavedPairSource(std::move(first), std::move(second), second_share, seed));
  source->next_index_ = first_pair;
  return source;
}

absl::StatusOr<PairSample> InterleavedPairSource::Next() {
  const bool second = FromSecond(seed_, next_index_, second_share_);
  SCN_ASSIGN_OR_RETURN(PairSample pair, NextWrapping(second ? *second_ : *first_));
  ++next_index_;
  return pair;
}

absl::Status InterleavedPairSource::Rewind() {
  SCN_RETURN_IF_ERROR(first_->Rewind());
  SCN_RETURN_IF_ERROR(second_->Rewind());
  next_index_ = 0;
  return absl::OkStatus();
}

}  // namespace scn
