// The portable kernels compiled for AVX2 + FMA (this file alone gets those
// flags; called only after a CPU check), with an intrinsics micro-kernel.
// Internal linkage throughout except avx2::FillPortableTable, and no
// standard-library templates, as in kernels_avx512.cc.
#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "core/engine/internal/kernels.h"

namespace scn::internal::avx2 {
namespace {

// MR rows x NZ panels (2 NZ ymm registers per row) of C += A B.
template <int MR, int NZ>
inline void Micro(const float* const* a, int k, const float* b, int64_t ps, float* const* c) {
  constexpr int kV = 2 * NZ;
  __m256 acc[MR][kV];
#pragma GCC unroll 8
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < kV; ++j) acc[i][j] = _mm256_loadu_ps(c[i] + 8 * j);
  const float* ap[MR];
#pragma GCC unroll 8
  for (int i = 0; i < MR; ++i) ap[i] = a[i];
  for (int kk = 0; kk < k; ++kk) {
    __m256 w[kV];
#pragma GCC unroll 4
    for (int j = 0; j < kV; ++j)
      w[j] = _mm256_loadu_ps(b + (j / 2) * ps + kk * kPanel + (j % 2) * 8);
#pragma GCC unroll 8
    for (int i = 0; i < MR; ++i) {
      const __m256 x = _mm256_broadcast_ss(ap[i] + kk);
#pragma GCC unroll 4
      for (int j = 0; j < kV; ++j) acc[i][j] = _mm256_fmadd_ps(x, w[j], acc[i][j]);
    }
  }
#pragma GCC unroll 8
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < kV; ++j) _mm256_storeu_ps(c[i] + 8 * j, acc[i][j]);
}

}  // namespace

// 6 rows x 1 panel: 12 accumulators of the 16 ymm registers.
#define SCN_PORTABLE_HAVE_MICRO
#define SCN_ENGINE_MR 6
#define SCN_ENGINE_NZ 1
#include "core/engine/internal/kernels_portable.inc"
}  // namespace scn::internal::avx2
