// What the baselines share: volume validation, the split of a pose range over
// threads and the pose loop built on them (the volume rule is in
// core/geometry/pose_rows.h).
#pragma once

#include <cstdint>
#include <exception>
#include <functional>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/geometry/pose_rows.h"  // ModelVolume, CentroidInVolume
#include "core/geometry/types.h"

namespace scn::baselines {

// InvalidArgument unless `volume_M` is finite with min < max on every axis.
absl::Status ValidateVolume(const Aabb& volume_M);

// 0 means std::thread::hardware_concurrency() (at least 1).
int ResolveThreads(int threads);

// Runs fn(begin, end) over [0, n) split into contiguous chunks, one per
// thread (the caller's thread runs the first); fewer threads when n is
// small (at least `min_per_thread` items each). Returns the first non-OK
// status of any chunk. fn must be thread-safe.
absl::Status ParallelFor(int64_t n, int threads, int64_t min_per_thread,
                         const std::function<absl::Status(int64_t, int64_t)>& fn);

// The pose loop every baseline's ScorePoses shares: poses [0, n) (rows of
// 12 floats) split by ParallelFor; a pose whose centroid leaves the volume
// (CentroidInVolume) gets probability 0 and out_of_volume 1, any other
// score(row) and 0. An exception thrown by score (FCL's) becomes
// InternalError("<failure>: <what>").
template <typename Score>
absl::Status ScorePosesInVolume(const float* poses, int64_t n, const Vec3& centroid_O,
                                const Aabb& volume_M, int threads, int64_t min_per_thread,
                                const char* failure, float* probabilities,
                                uint8_t* out_of_volume, const Score& score) {
  return ParallelFor(n, threads, min_per_thread, [&](int64_t b, int64_t e) {
    try {
      for (int64_t i = b; i < e; ++i) {
        const float* row = poses + 12 * i;
        if (!CentroidInVolume(row, centroid_O, volume_M)) {
          probabilities[i] = 0.f;
          out_of_volume[i] = 1;
          continue;
        }
        out_of_volume[i] = 0;
        probabilities[i] = score(row);
      }
    } catch (const std::exception& ex) {
      return absl::InternalError(absl::StrCat(failure, ": ", ex.what()));
    }
    return absl::OkStatus();
  });
}

}  // namespace scn::baselines
