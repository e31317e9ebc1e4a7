// What the baselines share: volume validation and the pose loop, split over
// threads by core/common's ParallelFor (the volume rule is in
// core/geometry/pose_rows.h).
#pragma once

#include <cstdint>
#include <exception>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/common/parallel_for.h"
#include "core/geometry/pose_rows.h"  // ModelVolume, CentroidInVolume
#include "core/geometry/types.h"

namespace scn::baselines {

// InvalidArgument unless `volume_M` is finite with min < max on every axis.
absl::Status ValidateVolume(const Aabb& volume_M);

// The pose loop every baseline's ScorePoses shares: poses [0, n) (rows of
// 12 floats) split by scn::ParallelFor over `threads` threads (0: every
// hardware thread) in chunks of at least `min_per_thread` poses; the first
// failing chunk stops the loop. A pose whose centroid leaves the volume
// (CentroidInVolume) gets probability 0 and out_of_volume 1, any other
// score(row) and 0. An exception thrown by score (FCL's) becomes
// InternalError("<failure>: <what>").
template <typename Score>
absl::Status ScorePosesInVolume(const float* poses, int64_t n, const Vec3& centroid_O,
                                const Aabb& volume_M, int threads, int64_t min_per_thread,
                                const char* failure, float* probabilities,
                                uint8_t* out_of_volume, const Score& score) {
  const int64_t grain = GrainFor(n, threads, min_per_thread);
  return ParallelFor(n, grain, threads, [&](int64_t b, int64_t e) -> absl::Status {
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
