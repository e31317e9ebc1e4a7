// Consistent-hash ring over replica names, for client-side scene affinity
// without a balancer: a route key maps to one replica, and removing (or
// skipping) a replica moves only the keys that mapped to it. Each replica
// owns `points_per_replica` points on a 64-bit ring; a key goes to the
// first point at or after its hash whose replica is not excluded.
// Deterministic across processes and builds (FNV-1a with a 64-bit mixer,
// not std::hash). Immutable after construction: safe to share by threads.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace scn::client {

// 64-bit hash of `s`: FNV-1a followed by the splitmix64 finalizer (FNV alone
// clusters short, similar strings such as "replica-1", "replica-2").
uint64_t RingHash(const std::string& s);

class HashRing {
 public:
  // replicas: distinct names (the test uses host:port targets).
  explicit HashRing(std::vector<std::string> replicas, int points_per_replica = 160);

  // Index into replicas() for `key`, skipping replicas for which
  // excluded(index) is true; -1 when every replica is excluded.
  int Lookup(const std::string& key, const std::function<bool(int)>& excluded = nullptr) const;

  const std::vector<std::string>& replicas() const { return replicas_; }

 private:
  std::vector<std::string> replicas_;
  std::vector<std::pair<uint64_t, int>> points_;  // sorted by hash
};

}  // namespace scn::client
