#include "client/hash_ring.h"

#include <algorithm>

namespace scn::client {

uint64_t RingHash(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

HashRing::HashRing(std::vector<std::string> replicas, int points_per_replica)
    : replicas_(std::move(replicas)) {
  const int points = std::max(1, points_per_replica);
  points_.reserve(replicas_.size() * points);
  for (int i = 0; i < static_cast<int>(replicas_.size()); ++i)
    for (int p = 0; p < points; ++p)
      points_.emplace_back(RingHash(replicas_[i] + "#" + std::to_string(p)), i);
  std::sort(points_.begin(), points_.end());
}

int HashRing::Lookup(const std::string& key, const std::function<bool(int)>& excluded) const {
  if (points_.empty()) return -1;
  const uint64_t h = RingHash(key);
  auto it = std::lower_bound(points_.begin(), points_.end(), std::make_pair(h, -1));
  // One lap at most; a replica seen excluded stays excluded for this lookup.
  for (size_t step = 0; step < points_.size(); ++step, ++it) {
    if (it == points_.end()) it = points_.begin();
    if (!excluded || !excluded(it->second)) return it->second;
  }
  return -1;
}

}  // namespace scn::client
