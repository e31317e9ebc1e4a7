#include "core/baselines/common.h"

#include <algorithm>
#include <cmath>
#include <system_error>
#include <thread>
#include <vector>

namespace scn::baselines {

absl::Status ValidateVolume(const Aabb& volume_M) {
  if (!volume_M.min.allFinite() || !volume_M.max.allFinite() ||
      !(volume_M.min.array() < volume_M.max.array()).all())
    return absl::InvalidArgumentError("volume_M must be finite with min < max on every axis");
  return absl::OkStatus();
}

int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

absl::Status ParallelFor(int64_t n, int threads, int64_t min_per_thread,
                         const std::function<absl::Status(int64_t, int64_t)>& fn) {
  if (n <= 0) return absl::OkStatus();
  const int64_t by_size = std::max<int64_t>(1, n / std::max<int64_t>(1, min_per_thread));
  const int t = static_cast<int>(std::min<int64_t>(ResolveThreads(threads), by_size));
  if (t == 1) return fn(0, n);
  std::vector<absl::Status> status(t);
  auto range = [&](int i) { status[i] = fn(n * i / t, n * (i + 1) / t); };
  std::vector<std::thread> workers;
  workers.reserve(t - 1);
  int started = 1;
  try {
    for (; started < t; ++started) workers.emplace_back(range, started);
  } catch (const std::system_error&) {
    // No more threads to be had: the caller runs the remaining chunks.
  }
  range(0);
  for (int i = started; i < t; ++i) range(i);
  for (auto& w : workers) w.join();
  for (const auto& st : status)
    if (!st.ok()) return st;
  return absl::OkStatus();
}

}  // namespace scn::baselines
