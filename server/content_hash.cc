#include "server/content_hash.h"

#include <algorithm>
#include <cstring>

namespace scn::service {
namespace {

constexpr uint64_t kC1 = 0x87c37b91114253d5ULL;
constexpr uint64_t kC2 = 0x4cf5ad432745937fULL;

inline uint64_t Rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

// The splitmix64 finaliser: every input bit affects every output bit.
inline uint64_t Avalanche(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

inline uint64_t Load64(const unsigned char* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace

std::string Hash128::Hex() const {
  static const char kDigits[] = "0123456789abcdef";
  std::string s(32, '0');
  for (int i = 0; i < 16; ++i) {
    s[15 - i] = kDigits[(hi >> (4 * i)) & 0xf];
    s[31 - i] = kDigits[(lo >> (4 * i)) & 0xf];
  }
  return s;
}

Hasher128::Hasher128() : a_(0x9e3779b97f4a7c15ULL), b_(0x6a09e667f3bcc909ULL) {}

void Hasher128::Block(uint64_t k1, uint64_t k2) {
  a_ ^= Rotl(k1 * kC1, 31) * kC2;
  a_ = Rotl(a_, 27) + b_;
  a_ = a_ * 5 + 0x52dce729;
  b_ ^= Rotl(k2 * kC2, 33) * kC1;
  b_ = Rotl(b_, 31) + a_;
  b_ = b_ * 5 + 0x38495ab5;
}

void Hasher128::Update(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  total_ += size;
  if (tail_size_ > 0) {
    const size_t take = std::min(size, 16 - tail_size_);
    std::memcpy(tail_ + tail_size_, p, take);
    tail_size_ += take;
    p += take;
    size -= take;
    if (tail_size_ < 16) return;
    Block(Load64(tail_), Load64(tail_ + 8));
    tail_size_ = 0;
  }
  while (size >= 16) {
    Block(Load64(p), Load64(p + 8));
    p += 16;
    size -= 16;
  }
  std::memcpy(tail_, p, size);
  tail_size_ = size;
}

Hash128 Hasher128::Finish() {
  unsigned char last[16] = {0};
  std::memcpy(last, tail_, tail_size_);
  Block(Load64(last) ^ tail_size_, Load64(last + 8));
  a_ ^= total_;
  b_ ^= Rotl(total_, 32);
  a_ += b_;
  b_ += a_;
  a_ = Avalanche(a_);
  b_ = Avalanche(b_ ^ kC1);
  a_ += b_;
  b_ += a_;
  return Hash128{a_, b_};
}

}  // namespace scn::service
