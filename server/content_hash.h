// Content ids for uploaded clouds: a 128-bit hash of the uploaded bytes, the
// frame they came with and the checker that encodes them, so re-uploading
// the same cloud finds the cached encoding. Not a cryptographic hash: ids
// are safe against accidents, not against a client crafting collisions
// (deploy one server per trust domain).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace scn::service {

struct Hash128 {
  uint64_t hi = 0;
  uint64_t lo = 0;
  // 32 lowercase hex digits, hi first.
  std::string Hex() const;
  bool operator==(const Hash128& o) const { return hi == o.hi && lo == o.lo; }
};

// Streaming hasher: Update() any number of times, then Finish() once. The
// result depends only on the concatenated bytes, not on how they were split,
// so a chunked upload hashes like a unary one.
class Hasher128 {
 public:
  Hasher128();
  void Update(const void* data, size_t size);
  void Update(std::string_view s) { Update(s.data(), s.size()); }
  Hash128 Finish();

 private:
  void Block(uint64_t k1, uint64_t k2);
  uint64_t a_, b_;
  uint64_t total_ = 0;
  unsigned char tail_[16];
  size_t tail_size_ = 0;
};

}  // namespace scn::service
