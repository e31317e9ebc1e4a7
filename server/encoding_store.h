// The encodings the server holds, with no proto in sight: the loaded
// checkers by name, uploads (validated, content-hashed, moved from W into
// the checker's frame M when they come with X_WM, encoded by their checker
// and inserted into the encoding cache), and the resolution of a decoded
// query into a QueryJob against the cache.
//
// Thread-safe: checkers are added before serving and only read afterwards;
// the cache locks itself.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <optional>

#include "absl/status/statusor.h"
#include "server/config.h"
#include "server/encoding_cache.h"
#include "server/loaded_checker.h"
#include "server/query_job.h"

namespace scn::service {

// One upload: a cloud of n = num_values / 3 points, x y z per point, in
// metres; scenes in W (moved into M by X_WM when given), objects in their
// own frame O.
struct UploadInput {
  bool is_scene = true;
  std::string checker;  // empty: the default checker
  const float* points = nullptr;
  int64_t num_values = 0;
  // X_WM as 12 floats (R row-major, then t); null: W is M.
  const float* x_wm = nullptr;
  int x_wm_size = 0;
};

struct UploadResult {
  std::string id;
  bool cache_hit = false;
  std::shared_ptr<const CacheEntry> entry;
};

// A query as decoded at the edge, before the cache is consulted.
struct QuerySpec {
  bool robot = false;
  bool trajectory = false;
  std::string scene_id;
  // Poses: the posed object (required). Robot and trajectory: the attached
  // object (may be empty).
  std::string object_id;
  std::optional<float> threshold;  // none: the checker's default
  PoseInput poses;
  RobotInput robot_input;
  TrajectoryInput trajectory_input;
};

class EncodingStore {
 public:
  // Called after each encode: kind ("scene" or "object"), seconds.
  using EncodeObserver = std::function<void(const char* kind, double seconds)>;

  EncodingStore(const ServerConfig& config, EncodeObserver observer);

  // Before serving only.
  void AddChecker(std::shared_ptr<const LoadedChecker> checker);
  const std::map<std::string, std::shared_ptr<const LoadedChecker>>& checkers() const {
    return checkers_;
  }
  bool HasChecker(const std::string& name) const { return checkers_.count(name) != 0; }
  // `name` empty: the default checker. NotFound listing the loaded ones.
  absl::StatusOr<std::shared_ptr<const LoadedChecker>> FindChecker(const std::string& name) const;

  // Validates, hashes and (on a cache miss) encodes `in`. `fields` gets the
  // log fields as far as it got. InvalidArgument for a bad cloud or frame,
  // ResourceExhausted over --max-cloud-points, NotFound for an unknown
  // checker, the checker's status when encoding fails.
  absl::StatusOr<UploadResult> Upload(const UploadInput& in, std::string* fields);

  // The cache entries and checker for `spec`; fills info->threshold.
  // NotFound for ids not cached, InvalidArgument for mismatched kinds or
  // checkers, FailedPrecondition for robot queries on a checker without
  // robot support.
  absl::StatusOr<QueryJob> Resolve(const QuerySpec& spec, float* threshold);

  bool Release(const std::string& id) { return cache_.Release(id); }
  CacheStats cache_stats() const { return cache_.stats(); }

 private:
  absl::StatusOr<std::shared_ptr<const CacheEntry>> LookupObject(const std::string& id,
                                                                 const char* field,
                                                                 const CacheEntry& scene);
  const ServerConfig& config_;
  EncodeObserver observer_;
  std::map<std::string, std::shared_ptr<const LoadedChecker>> checkers_;
  EncodingCache cache_;
  std::atomic<uint64_t> next_trajectory_key_{0};
};

}  // namespace scn::service
