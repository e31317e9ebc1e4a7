// The portable kernels at baseline target flags, the run-time kernel choice
// (AVX-512, else AVX2 + FMA, else baseline), and bf16 conversion.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/engine/internal/kernels.h"

namespace scn::internal {

#ifdef SCN_HAVE_X86_KERNELS
void FillAvx512Table(KernelTable* table, bool native_bf16);  // kernels_avx512.cc
namespace avx2 {
void FillPortableTable(KernelTable* t, const char* name);  // kernels_avx2.cc
}  // namespace avx2
#endif

uint16_t FloatToBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof(u));
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x40u);  // NaN
  const uint32_t lsb = (u >> 16) & 1u;
  u += 0x7fffu + lsb;
  return static_cast<uint16_t>(u >> 16);
}

float Bf16ToFloat(uint16_t x) {
  const uint32_t u = static_cast<uint32_t>(x) << 16;
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}

namespace generic {
#include "core/engine/internal/kernels_portable.inc"
}  // namespace generic

// Enough for every build's tiles (kernels.h bounds them).
size_t GemmScratchFloats(int m) {
  return static_cast<size_t>(m + kMaxTileRows) * kMaxTilePanels * kPanel + kMaxTilePanels * kPanel;
}

const KernelTable& GenericKernels() {
  static const KernelTable table = [] {
    KernelTable t;
    generic::FillPortableTable(&t, "generic");
    return t;
  }();
  return table;
}

const KernelTable* Avx2Kernels() {
#ifdef SCN_HAVE_X86_KERNELS
  static const KernelTable* table = []() -> const KernelTable* {
    __builtin_cpu_init();
    if (!(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) return nullptr;
    auto* t = new KernelTable();
    avx2::FillPortableTable(t, "avx2");
    return t;
  }();
  return table;
#else
  return nullptr;
#endif
}

const KernelTable* Avx512Kernels() {
#ifdef SCN_HAVE_X86_KERNELS
  static const KernelTable* table = []() -> const KernelTable* {
    __builtin_cpu_init();
    if (!(__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))) {
      return nullptr;
    }
    auto* t = new KernelTable(Avx2Kernels() != nullptr ? *Avx2Kernels() : GenericKernels());
    FillAvx512Table(t, __builtin_cpu_supports("avx512bf16"));
    return t;
  }();
  return table;
#else
  return nullptr;
#endif
}

const KernelTable& Kernels() {
  static const KernelTable* table = [] {
    const char* env = std::getenv("SCN_ENGINE_KERNELS");
    const std::string want = env != nullptr ? env : "";
    if (want == "generic") return &GenericKernels();
    const KernelTable* t = want == "avx2" ? nullptr : Avx512Kernels();
    if (t == nullptr) t = Avx2Kernels();
    return t != nullptr ? t : &GenericKernels();
  }();
  return *table;
}

}  // namespace scn::internal
