// The client's consistent-hash ring: deterministic, balanced, and removing
// a replica moves only that replica's keys.
#include "client/hash_ring.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

namespace scn::client {
namespace {

std::vector<std::string> Names(int n) {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) v.push_back("10.0.0." + std::to_string(i + 1) + ":50051");
  return v;
}

TEST(HashRing, HashIsStable) {
  // Fixed values: a ring must map keys the same way in every process.
  EXPECT_EQ(RingHash(""), 0x552d3fb62b3c344full);
  EXPECT_EQ(RingHash("planner-1"), 0x59e53f9e66476d8eull);
  EXPECT_NE(RingHash("planner-1"), RingHash("planner-2"));
  EXPECT_EQ(RingHash("planner-1"), RingHash(std::string("planner-") + "1"));
}

TEST(HashRing, KeysSpreadEvenly) {
  HashRing ring(Names(3));
  std::map<int, int> count;
  for (int k = 0; k < 30000; ++k) ++count[ring.Lookup("key-" + std::to_string(k))];
  ASSERT_EQ(count.size(), 3u);
  for (const auto& [replica, n] : count) {
    EXPECT_GT(n, 30000 / 3 * 0.8) << replica;
    EXPECT_LT(n, 30000 / 3 * 1.2) << replica;
  }
}

TEST(HashRing, ExcludingAReplicaMovesOnlyItsKeys) {
  HashRing ring(Names(4));
  int moved = 0;
  for (int k = 0; k < 4000; ++k) {
    const std::string key = "key-" + std::to_string(k);
    const int home = ring.Lookup(key);
    const int now = ring.Lookup(key, [](int r) { return r == 2; });
    ASSERT_NE(now, 2);
    if (home != 2) {
      EXPECT_EQ(now, home) << key;
    } else {
      ++moved;
    }
  }
  EXPECT_GT(moved, 4000 / 4 * 0.7);
  // The same as a ring built without that replica.
  std::vector<std::string> three = Names(4);
  three.erase(three.begin() + 2);
  HashRing smaller(three);
  for (int k = 0; k < 1000; ++k) {
    const std::string key = "key-" + std::to_string(k);
    EXPECT_EQ(ring.replicas()[ring.Lookup(key, [](int r) { return r == 2; })],
              smaller.replicas()[smaller.Lookup(key)]);
  }
}

TEST(HashRing, AllExcludedOrEmpty) {
  HashRing ring(Names(2));
  EXPECT_EQ(ring.Lookup("k", [](int) { return true; }), -1);
  HashRing empty({});
  EXPECT_EQ(empty.Lookup("k"), -1);
}

}  // namespace
}  // namespace scn::client
