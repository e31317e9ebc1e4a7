// The encoding cache: scene and object encodings by content id, least
// recently used first out, under a byte budget.
//
// Entries are handed out as shared_ptr<const CacheEntry>: eviction and
// Release only drop the cache's reference, so a query that already holds an
// entry finishes with it (its memory is freed when the last holder lets go).
// Thread-safe; every method takes one mutex briefly.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "core/engine/collision_checker.h"
#include "core/geometry/types.h"

namespace scn::service {

struct CacheEntry {
  enum class Kind { kScene, kObject };
  Kind kind = Kind::kScene;
  std::string id;
  std::string checker;                           // the checker that made the encoding
  std::shared_ptr<const SceneEncoding> scene;    // kScene
  std::shared_ptr<const ObjectEncoding> object;  // kObject
  // Scenes uploaded with X_WM: query poses arrive in W and become
  // X_MO = X_MW * X_WO. has_frame false: W is M.
  bool has_frame = false;
  Pose X_MW = Pose::Identity();
  Pose X_WM = Pose::Identity();
  size_t bytes = 0;  // charged against the budget
};

struct CacheStats {
  int64_t entries = 0;
  int64_t bytes = 0;
  int64_t budget_bytes = 0;
  int64_t hits = 0;
  int64_t misses = 0;
  int64_t evictions = 0;
  int64_t releases = 0;
  int64_t evicted_bytes = 0;
};

class EncodingCache {
 public:
  explicit EncodingCache(int64_t budget_bytes);

  // The entry for `id`, marked most recently used; null when absent.
  // Counts a hit or a miss.
  std::shared_ptr<const CacheEntry> Lookup(const std::string& id);
  // As Lookup, without touching statistics or recency.
  std::shared_ptr<const CacheEntry> Peek(const std::string& id) const;

  // Inserts (or replaces) an entry, then evicts least recently used entries
  // until the total is within the budget. An entry larger than the whole
  // budget is still inserted, alone: a query must be able to use what it
  // just uploaded. Returns the number of entries evicted.
  int Insert(std::shared_ptr<const CacheEntry> entry);

  // Drops `id`; false when it was not cached.
  bool Release(const std::string& id);

  CacheStats stats() const;

 private:
  void EvictLocked(const std::string& keep_id);

  using LruList = std::list<std::shared_ptr<const CacheEntry>>;  // front: most recent
  const int64_t budget_bytes_;
  mutable std::mutex mu_;
  LruList lru_;
  std::unordered_map<std::string, LruList::iterator> index_;
  int64_t bytes_ = 0;
  int64_t hits_ = 0, misses_ = 0, evictions_ = 0, releases_ = 0, evicted_bytes_ = 0;
};

}  // namespace scn::service
