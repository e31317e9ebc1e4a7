// What the baselines share: the default scene volume, the out-of-volume rule
// and the split of a pose range over threads.
#pragma once

#include <cstdint>
#include <functional>

#include "absl/status/status.h"
#include "core/geometry/types.h"

namespace scn::baselines {

// The learned model's scene volume in M (x [-0.5, 0.5], y [-0.8, 0.8],
// z [-0.06, 0.30]), the default of every baseline so all methods answer
// the same queries.
Aabb ModelVolume();

// InvalidArgument unless `volume_M` is finite with min < max on every axis.
absl::Status ValidateVolume(const Aabb& volume_M);

// The learned checker's out-of-volume rule: the object centroid c (in O)
// placed by the pose row X_MO (12 floats), t = R c + t computed in double
// and rounded to float, is in the volume iff min <= t < max on every axis.
bool CentroidInVolume(const float* pose_row, const Vec3& centroid_O, const Aabb& volume_M);

// 0 means std::thread::hardware_concurrency() (at least 1).
int ResolveThreads(int threads);

// Runs fn(begin, end) over [0, n) split into contiguous chunks, one per
// thread (the caller's thread runs the first); fewer threads when n is
// small (at least `min_per_thread` items each). Returns the first non-OK
// status of any chunk. fn must be thread-safe.
absl::Status ParallelFor(int64_t n, int threads, int64_t min_per_thread,
                         const std::function<absl::Status(int64_t, int64_t)>& fn);

}  // namespace scn::baselines
