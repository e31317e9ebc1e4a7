// Little-endian encoding of integers and IEEE floats: the one codec behind
// the model file format, dataset shards and binary STL/PLY meshes (PLY may
// also be big-endian, hence the byte-order argument on LoadScalar). The
// bytes are the same on any host: values are byte-swapped where the host is
// big-endian and copied unchanged where it is little-endian.
#pragma once

#include <algorithm>
#include <cstring>
#include <string>
#include <type_traits>

namespace scn {

constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

// Appends the sizeof(T) bytes of `v` to `out`, least significant first.
template <typename T>
void AppendLittleEndian(std::string* out, T v) {
  static_assert(std::is_arithmetic<T>::value, "integers and floating point only");
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  if (!kHostLittleEndian) std::reverse(bytes, bytes + sizeof(T));
  out->append(bytes, sizeof(T));
}

// Writes the sizeof(T) bytes of `v` at `p` (any alignment), least significant first.
template <typename T>
void StoreLittleEndian(char* p, T v) {
  static_assert(std::is_arithmetic<T>::value, "integers and floating point only");
  std::memcpy(p, &v, sizeof(T));
  if (!kHostLittleEndian) std::reverse(p, p + sizeof(T));
}

// The T stored at `p` (sizeof(T) bytes, any alignment) in the given byte order.
template <typename T>
T LoadScalar(const char* p, bool little_endian) {
  static_assert(std::is_arithmetic<T>::value, "integers and floating point only");
  char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (little_endian != kHostLittleEndian) std::reverse(bytes, bytes + sizeof(T));
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return v;
}

// The T stored little-endian at `p`.
template <typename T>
T LoadLittleEndian(const char* p) {
  return LoadScalar<T>(p, /*little_endian=*/true);
}

}  // namespace scn
