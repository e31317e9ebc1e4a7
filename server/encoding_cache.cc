#include "server/encoding_cache.h"

namespace scn::service {

EncodingCache::EncodingCache(int64_t budget_bytes) : budget_bytes_(budget_bytes) {}

std::shared_ptr<const CacheEntry> EncodingCache::Lookup(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = index_.find(id);
  if (it == index_.end()) {
    ++misses_;
    return nullptr;
  }
  ++hits_;
  lru_.splice(lru_.begin(), lru_, it->second);
  return *it->second;
}

std::shared_ptr<const CacheEntry> EncodingCache::Peek(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : *it->second;
}

int EncodingCache::Insert(std::shared_ptr<const CacheEntry> entry) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string id = entry->id;
  auto it = index_.find(id);
  if (it != index_.end()) {
    bytes_ -= static_cast<int64_t>((*it->second)->bytes);
    lru_.erase(it->second);
    index_.erase(it);
  }
  bytes_ += static_cast<int64_t>(entry->bytes);
  lru_.push_front(std::move(entry));
  index_[id] = lru_.begin();
  const int64_t before = evictions_;
  EvictLocked(id);
  return static_cast<int>(evictions_ - before);
}

void EncodingCache::EvictLocked(const std::string& keep_id) {
  while (bytes_ > budget_bytes_ && !lru_.empty()) {
    const auto& victim = lru_.back();
    if (victim->id == keep_id) break;  // the only entry left is the new one
    bytes_ -= static_cast<int64_t>(victim->bytes);
    evicted_bytes_ += static_cast<int64_t>(victim->bytes);
    ++evictions_;
    index_.erase(victim->id);
    lru_.pop_back();
  }
}

bool EncodingCache::Release(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = index_.find(id);
  if (it == index_.end()) return false;
  bytes_ -= static_cast<int64_t>((*it->second)->bytes);
  lru_.erase(it->second);
  index_.erase(it);
  ++releases_;
  return true;
}

CacheStats EncodingCache::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  CacheStats s;
  s.entries = static_cast<int64_t>(index_.size());
  s.bytes = bytes_;
  s.budget_bytes = budget_bytes_;
  s.hits = hits_;
  s.misses = misses_;
  s.evictions = evictions_;
  s.releases = releases_;
  s.evicted_bytes = evicted_bytes_;
  return s;
}

}  // namespace scn::service
