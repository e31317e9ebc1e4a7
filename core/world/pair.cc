#include "core/world/pair.h"

#include "core/common/status.h"

namespace scn {

bool IsEndOfData(const absl::Status& s) { return absl::IsOutOfRange(s) || absl::IsNotFound(s); }

absl::StatusOr<PairSample> NextWrapping(PairSource& source) {
  auto pair = source.Next();
  if (pair.ok() || !IsEndOfData(pair.status()) || source.size() == 0) {
    if (!pair.ok() && source.size() == 0) {
      return absl::FailedPreconditionError("the training data holds no pairs");
    }
    return pair;
  }
  SCN_RETURN_IF_ERROR(source.Rewind());
  return source.Next();
}

absl::Status SkipPairs(PairSource& source, int64_t n) {
  const int64_t size = source.size();
  if (size > 0) n %= size;
  for (int64_t i = 0; i < n; ++i) {
    auto pair = NextWrapping(source);
    if (!pair.ok()) return pair.status();
  }
  return absl::OkStatus();
}

}  // namespace scn
