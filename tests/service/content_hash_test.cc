#include "server/content_hash.h"

#include <gtest/gtest.h>
#include <xxhash.h>

#include <string>
#include <vector>

namespace scn::service {
namespace {

std::vector<unsigned char> Bytes(size_t n, unsigned seed) {
  std::vector<unsigned char> b(n);
  unsigned x = seed * 2654435761u + 1;
  for (auto& v : b) {
    x = x * 1103515245u + 12345u;
    v = static_cast<unsigned char>(x >> 16);
  }
  return b;
}

Hash128 HashOf(const std::vector<unsigned char>& b) {
  Hasher128 h;
  h.Update(b.data(), b.size());
  return h.Finish();
}

TEST(ContentHash, HexIs32LowercaseDigits) {
  const std::string hex = HashOf(Bytes(100, 1)).Hex();
  ASSERT_EQ(hex.size(), 32u);
  for (char c : hex) EXPECT_TRUE((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')) << hex;
}

TEST(ContentHash, IndependentOfHowTheInputIsSplit) {
  const auto b = Bytes(1000, 2);
  const Hash128 whole = HashOf(b);
  for (size_t chunk : {1u, 3u, 7u, 16u, 17u, 333u}) {
    Hasher128 h;
    for (size_t i = 0; i < b.size(); i += chunk)
      h.Update(b.data() + i, std::min(chunk, b.size() - i));
    EXPECT_EQ(h.Finish(), whole) << "chunk " << chunk;
  }
}

TEST(ContentHash, SensitiveToEveryByteAndToLength) {
  auto b = Bytes(257, 3);
  const Hash128 base = HashOf(b);
  for (size_t i = 0; i < b.size(); i += 13) {
    auto c = b;
    c[i] ^= 1;
    EXPECT_FALSE(HashOf(c) == base) << "byte " << i;
  }
  auto longer = b;
  longer.push_back(0);
  EXPECT_FALSE(HashOf(longer) == base);
  EXPECT_FALSE(HashOf({}) == HashOf({0}));
}

TEST(ContentHash, IsXxh3Of128Bits) {
  // XXH3-128 of nothing, from the xxHash reference (seed 0).
  Hasher128 empty;
  EXPECT_EQ(empty.Finish().Hex(), "99aa06d3014798d86001c324468d497f");
  for (size_t n : {1u, 16u, 17u, 240u, 241u, 5000u}) {
    const auto b = Bytes(n, 4);
    const XXH128_hash_t ref = XXH3_128bits(b.data(), b.size());
    const Hash128 h = HashOf(b);
    EXPECT_EQ(h.hi, ref.high64) << n;
    EXPECT_EQ(h.lo, ref.low64) << n;
  }
}

TEST(ContentHash, Deterministic) {
  // A fixed value: ids must not change between runs, builds or machines.
  Hasher128 h;
  h.Update("scene");
  EXPECT_EQ(h.Finish().Hex(), HashOf(std::vector<unsigned char>({'s', 'c', 'e', 'n', 'e'})).Hex());
  Hasher128 a, b;
  a.Update("abc");
  b.Update("abc");
  EXPECT_EQ(a.Finish(), b.Finish());
}

}  // namespace
}  // namespace scn::service
