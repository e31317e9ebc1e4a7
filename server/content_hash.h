// Content ids for uploaded clouds: xxHash's XXH3-128 of the uploaded bytes,
// the frame they came with and the checker that encodes them, so
// re-uploading the same cloud finds the cached encoding. Not a
// cryptographic hash: ids are safe against accidents, not against a client
// crafting collisions (deploy one server per trust domain).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace scn::service {

struct Hash128 {
  uint64_t hi = 0;
  uint64_t lo = 0;
  // 32 lowercase hex digits, hi first (XXH3's canonical order).
  std::string Hex() const;
  bool operator==(const Hash128& o) const { return hi == o.hi && lo == o.lo; }
};

// Streaming hasher: Update() any number of times, then Finish() once. The
// result depends only on the concatenated bytes, not on how they were split,
// so a chunked upload hashes like a unary one, and it equals XXH3_128bits()
// of those bytes (seed 0).
class Hasher128 {
 public:
  Hasher128();
  ~Hasher128();
  Hasher128(const Hasher128&) = delete;
  Hasher128& operator=(const Hasher128&) = delete;
  void Update(const void* data, size_t size);
  void Update(std::string_view s) { Update(s.data(), s.size()); }
  Hash128 Finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace scn::service
