#include "server/encoding_cache.h"

#include <gtest/gtest.h>

namespace scn::service {
namespace {

std::shared_ptr<CacheEntry> Entry(const std::string& id, size_t bytes) {
  auto e = std::make_shared<CacheEntry>();
  e->id = id;
  e->bytes = bytes;
  return e;
}

TEST(EncodingCache, HitsMissesAndRecency) {
  EncodingCache cache(300);
  cache.Insert(Entry("a", 100));
  cache.Insert(Entry("b", 100));
  cache.Insert(Entry("c", 100));
  EXPECT_NE(cache.Lookup("a"), nullptr);  // a is now the most recent
  EXPECT_EQ(cache.Lookup("zzz"), nullptr);
  EXPECT_EQ(cache.Insert(Entry("d", 100)), 1);  // evicts b, the least recent
  EXPECT_EQ(cache.Peek("b"), nullptr);
  EXPECT_NE(cache.Peek("a"), nullptr);
  const CacheStats s = cache.stats();
  EXPECT_EQ(s.hits, 1);
  EXPECT_EQ(s.misses, 1);
  EXPECT_EQ(s.evictions, 1);
  EXPECT_EQ(s.entries, 3);
  EXPECT_EQ(s.bytes, 300);
  EXPECT_EQ(s.budget_bytes, 300);
  EXPECT_EQ(s.evicted_bytes, 100);
}

TEST(EncodingCache, EvictionNeverPullsAnEntryFromItsHolder) {
  EncodingCache cache(150);
  cache.Insert(Entry("a", 100));
  std::shared_ptr<const CacheEntry> held = cache.Lookup("a");
  cache.Insert(Entry("b", 100));  // evicts a
  EXPECT_EQ(cache.Peek("a"), nullptr);
  ASSERT_NE(held, nullptr);
  EXPECT_EQ(held->id, "a");  // still valid for the query holding it
}

TEST(EncodingCache, OversizeEntryIsKeptAlone) {
  EncodingCache cache(100);
  cache.Insert(Entry("a", 50));
  cache.Insert(Entry("big", 500));
  EXPECT_NE(cache.Peek("big"), nullptr);
  EXPECT_EQ(cache.Peek("a"), nullptr);
  EXPECT_EQ(cache.stats().entries, 1);
}

TEST(EncodingCache, ReplaceAndRelease) {
  EncodingCache cache(1000);
  cache.Insert(Entry("a", 100));
  cache.Insert(Entry("a", 200));  // same id: replaced, not double counted
  EXPECT_EQ(cache.stats().bytes, 200);
  EXPECT_TRUE(cache.Release("a"));
  EXPECT_FALSE(cache.Release("a"));
  const CacheStats s = cache.stats();
  EXPECT_EQ(s.entries, 0);
  EXPECT_EQ(s.bytes, 0);
  EXPECT_EQ(s.releases, 1);
}

}  // namespace
}  // namespace scn::service
