// AVX-512 kernels (AVX512F for float, AVX512_BF16 for the reduced-precision
// products). This file alone is compiled with -mavx512f -mavx512bf16 ...;
// everything in it has internal linkage except Avx512Table(), and it uses
// no standard-library templates, so no AVX-512 code can leak into callers
// through the linker's choice among inline definitions.
// GCC 12's AVX-512 headers self-initialise their "undefined" vectors, which
// -Wmaybe-uninitialized reports at every use (a known false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "core/engine/internal/kernels.h"

namespace scn::internal {
namespace {

template <int MR, int NZ>
inline void Micro(const float* const* a, int k, const float* b, int64_t ps, float* const* c) {
  __m512 acc[MR][NZ];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) acc[i][z] = _mm512_loadu_ps(c[i] + z * kPanel);
  const float* ap[MR];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i) ap[i] = a[i];
  for (int kk = 0; kk < k; ++kk) {
    __m512 w[NZ];
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) w[z] = _mm512_loadu_ps(b + z * ps + kk * kPanel);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const __m512 x = _mm512_set1_ps(ap[i][kk]);
#pragma GCC unroll 4
      for (int z = 0; z < NZ; ++z) acc[i][z] = _mm512_fmadd_ps(x, w[z], acc[i][z]);
    }
  }
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) _mm512_storeu_ps(c[i] + z * kPanel, acc[i][z]);
}

template <int MR, int NZ>
inline void MicroBf16(const uint16_t* const* a, int k, const uint16_t* b, int64_t ps,
                      float* const* c) {
  __m512 acc[MR][NZ];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) acc[i][z] = _mm512_loadu_ps(c[i] + z * kPanel);
  const uint16_t* ap[MR];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i) ap[i] = a[i];
  const int pairs = k / 2;
  for (int kp = 0; kp < pairs; ++kp) {
    __m512bh w[NZ];
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) w[z] = (__m512bh)_mm512_loadu_si512(b + z * ps + kp * 2 * kPanel);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      int32_t pair;
      std::memcpy(&pair, ap[i] + 2 * kp, sizeof(pair));
      const __m512bh x = (__m512bh)_mm512_set1_epi32(pair);
#pragma GCC unroll 4
      for (int z = 0; z < NZ; ++z) acc[i][z] = _mm512_dpbf16_ps(acc[i][z], x, w[z]);
    }
  }
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int z = 0; z < NZ; ++z) _mm512_storeu_ps(c[i] + z * kPanel, acc[i][z]);
}

template <typename T>
void Epilogue(const GemmArgsT<T>& a, int pc, int nz, const float* cs) {
  const int w = nz * kPanel;
  __mmask16 masks[4];
  int zmax = 0;
  for (int z = 0; z < nz; ++z) {
    const int col0 = (pc + z) * kPanel;
    if (col0 >= a.n) break;
    const int valid = a.n - col0 < kPanel ? a.n - col0 : kPanel;
    masks[z] = static_cast<__mmask16>((1u << valid) - 1u);
    zmax = z + 1;
  }
  const __m512 zero = _mm512_setzero_ps();
  __m512 bias[4];
  for (int z = 0; z < zmax; ++z)
    bias[z] =
        a.bias != nullptr ? _mm512_maskz_loadu_ps(masks[z], a.bias + (pc + z) * kPanel) : zero;
  if (a.mode == EpilogueMode::kMax) {
    // Rows mostly arrive grouped by output row (points sorted by voxel,
    // neighbours by centroid): keep a running max, write once per group.
    const __m512 init = a.relu ? zero : _mm512_set1_ps(-3.0e38f);
    for (int z = 0; z < zmax; ++z) {
      const int col0 = (pc + z) * kPanel;
      const __mmask16 m = masks[z];
      int r = 0;
      while (r < a.m) {
        const int64_t orow = a.out_row != nullptr ? a.out_row[r] : r;
        __m512 run = init;
        for (; r < a.m && (a.out_row != nullptr ? a.out_row[r] : r) == orow; ++r)
          run = _mm512_max_ps(
              run, _mm512_add_ps(_mm512_loadu_ps(cs + static_cast<int64_t>(r) * w + z * kPanel),
                                 bias[z]));
        float* out = a.out + orow * a.ldo + col0;
        _mm512_mask_storeu_ps(out, m, _mm512_max_ps(_mm512_maskz_loadu_ps(m, out), run));
      }
    }
    return;
  }
  for (int r = 0; r < a.m; ++r) {
    const int64_t orow = a.out_row != nullptr ? a.out_row[r] : r;
    float* out = a.out + orow * a.ldo;
    __m512 dot_acc = zero;
    for (int z = 0; z < zmax; ++z) {
      const int col0 = (pc + z) * kPanel;
      const __mmask16 m = masks[z];
      __m512 v =
          _mm512_add_ps(_mm512_loadu_ps(cs + static_cast<int64_t>(r) * w + z * kPanel), bias[z]);
      if (a.relu) v = _mm512_max_ps(v, zero);
      if (a.mode == EpilogueMode::kStore) {
        _mm512_mask_storeu_ps(out + col0, m, v);
      } else {
        dot_acc = _mm512_fmadd_ps(v, _mm512_maskz_loadu_ps(m, a.dot + col0), dot_acc);
      }
    }
    if (a.mode == EpilogueMode::kDot) a.out[orow] += _mm512_reduce_add_ps(dot_acc);
  }
}

#include "core/engine/internal/kernels_impl.inc"
static_assert(kMaxTileRows >= kMR && kMaxTilePanels >= kNZ, "scratch bound");

void Gemm(const GemmArgs& a) { GemmDriver(a); }
void GemmBf16(const GemmArgsBf16& a) { GemmDriver(a); }

template <bool kBf16>
inline void StoreRow(const FirstLayerArgs& a, int i, int c, __mmask16 m, __m512 v) {
  if constexpr (kBf16) {
    const __m256i hb = (__m256i)_mm512_cvtneps_pbh(v);
    _mm256_mask_storeu_epi16(a.out_bf16 + i * a.ldo_bf16 + c, m, hb);
  } else {
    _mm512_mask_storeu_ps(a.out + i * a.ldo + c, m, v);
  }
}

// Four poses per pass, so each 16-unit slice of W_pose is loaded once for
// all four.
template <bool kBf16>
void FirstLayerT(const FirstLayerArgs& a) {
  constexpr int kPoses = 4;
  const int full = a.h / kPanel * kPanel;
  const __mmask16 tail = static_cast<__mmask16>((1u << (a.h - full)) - 1u);
  const __m512 zero = _mm512_setzero_ps();
  int i0 = 0;
  for (; i0 + kPoses <= a.p; i0 += kPoses) {
    const float* f = a.features + 9 * static_cast<int64_t>(i0);
    const float* vt[kPoses];
    for (int q = 0; q < kPoses; ++q)
      vt[q] = a.vox_term + static_cast<int64_t>(a.voxel[i0 + q]) * a.h;
    for (int c = 0; c < a.h; c += kPanel) {
      const __mmask16 m = c < full ? static_cast<__mmask16>(0xffff) : tail;
      __m512 wp[9];
#pragma GCC unroll 9
      for (int j = 0; j < 9; ++j) wp[j] = _mm512_maskz_loadu_ps(m, a.w_pose + j * a.h + c);
      const __m512 obj = _mm512_maskz_loadu_ps(m, a.obj_term + c);
#pragma GCC unroll 4
      for (int q = 0; q < kPoses; ++q) {
        __m512 v = _mm512_add_ps(obj, _mm512_maskz_loadu_ps(m, vt[q] + c));
#pragma GCC unroll 9
        for (int j = 0; j < 9; ++j) v = _mm512_fmadd_ps(_mm512_set1_ps(f[9 * q + j]), wp[j], v);
        StoreRow<kBf16>(a, i0 + q, c, m, _mm512_max_ps(v, zero));
      }
    }
  }
  for (int i = i0; i < a.p; ++i) {
    const float* f = a.features + 9 * static_cast<int64_t>(i);
    const float* vt = a.vox_term + static_cast<int64_t>(a.voxel[i]) * a.h;
    for (int c = 0; c < a.h; c += kPanel) {
      const __mmask16 m = c < full ? static_cast<__mmask16>(0xffff) : tail;
      __m512 v =
          _mm512_add_ps(_mm512_maskz_loadu_ps(m, a.obj_term + c), _mm512_maskz_loadu_ps(m, vt + c));
#pragma GCC unroll 9
      for (int j = 0; j < 9; ++j)
        v = _mm512_fmadd_ps(_mm512_set1_ps(f[j]), _mm512_maskz_loadu_ps(m, a.w_pose + j * a.h + c),
                            v);
      StoreRow<kBf16>(a, i, c, m, _mm512_max_ps(v, zero));
    }
  }
}

void ToBf16(const float* in, int64_t n, uint16_t* out) {
  int64_t i = 0;
  for (; i + kPanel <= n; i += kPanel)
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i),
                        (__m256i)_mm512_cvtneps_pbh(_mm512_loadu_ps(in + i)));
  if (i < n) {
    const __mmask16 m = static_cast<__mmask16>((1u << (n - i)) - 1u);
    _mm256_mask_storeu_epi16(out + i, m, (__m256i)_mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(m, in + i)));
  }
}

void FirstLayer(const FirstLayerArgs& a) { FirstLayerT<false>(a); }
void FirstLayerBf16(const FirstLayerArgs& a) { FirstLayerT<true>(a); }

}  // namespace

// Fills the AVX-512 entries; the bf16 ones only when `native_bf16` (the
// caller checked AVX512_BF16), else the caller keeps the generic ones.
void FillAvx512Table(KernelTable* table, bool native_bf16) {
  table->name = "avx512";
  table->gemm = &Gemm;
  table->first_layer = &FirstLayer;
  table->native_bf16 = native_bf16;
  if (native_bf16) {
    table->gemm_bf16 = &GemmBf16;
    table->first_layer_bf16 = &FirstLayerBf16;
    table->to_bf16 = &ToBf16;
  }
}

}  // namespace scn::internal
