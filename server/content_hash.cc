#include "server/content_hash.h"

#include <xxhash.h>

#include <cstdlib>

namespace scn::service {

// XXH3's state is large (about 576 bytes, 64-byte aligned); its own
// allocator keeps the alignment.
struct Hasher128::State {
  State() : s(XXH3_createState()) {
    if (s == nullptr || XXH3_128bits_reset(s) != XXH_OK) std::abort();
  }
  ~State() { XXH3_freeState(s); }
  XXH3_state_t* s;
};

std::string Hash128::Hex() const {
  static const char kDigits[] = "0123456789abcdef";
  std::string s(32, '0');
  for (int i = 0; i < 16; ++i) {
    s[15 - i] = kDigits[(hi >> (4 * i)) & 0xf];
    s[31 - i] = kDigits[(lo >> (4 * i)) & 0xf];
  }
  return s;
}

Hasher128::Hasher128() : state_(std::make_unique<State>()) {}
Hasher128::~Hasher128() = default;

void Hasher128::Update(const void* data, size_t size) {
  if (size == 0) return;
  if (XXH3_128bits_update(state_->s, data, size) != XXH_OK) std::abort();
}

Hash128 Hasher128::Finish() {
  const XXH128_hash_t h = XXH3_128bits_digest(state_->s);
  return Hash128{h.high64, h.low64};
}

}  // namespace scn::service
