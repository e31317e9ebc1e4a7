// Portable kernels (plain loops the compiler vectorises), included inside a
// build's namespace: kernels_generic.cc (baseline x86-64 / any CPU) and
// kernels_avx2.cc (-mavx2 -mfma). Defines FillPortableTable() there. bf16
// products are emulated: operands rounded to bf16, multiplied in float.
// As in kernels_impl.inc: no standard-library templates.

namespace {

#ifndef SCN_PORTABLE_HAVE_MICRO
// Accumulators in a local array the compiler may keep in vector registers
// (MR x NZ x 16 = 64 floats: 16 SSE registers). Builds with intrinsics
// define SCN_PORTABLE_HAVE_MICRO and their own Micro first.
template <int MR, int NZ>
void Micro(const float* const* a, int k, const float* b, int64_t ps, float* const* c) {
  float acc[MR][NZ * kPanel];
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NZ * kPanel; ++j) acc[i][j] = c[i][j];
  for (int kk = 0; kk < k; ++kk) {
    for (int z = 0; z < NZ; ++z) {
      const float* __restrict w = b + z * ps + kk * kPanel;
      for (int i = 0; i < MR; ++i) {
        const float x = a[i][kk];
        for (int l = 0; l < kPanel; ++l) acc[i][z * kPanel + l] += x * w[l];
      }
    }
  }
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NZ * kPanel; ++j) c[i][j] = acc[i][j];
}
#endif

template <int MR, int NZ>
void MicroBf16(const uint16_t* const* a, int k, const uint16_t* b, int64_t ps, float* const* c) {
  for (int kp = 0; kp < k / 2; ++kp) {
    for (int i = 0; i < MR; ++i) {
      const float x0 = Bf16ToFloat(a[i][2 * kp]), x1 = Bf16ToFloat(a[i][2 * kp + 1]);
      for (int z = 0; z < NZ; ++z) {
        const uint16_t* w = b + z * ps + kp * 2 * kPanel;
        float* ci = c[i] + z * kPanel;
        for (int l = 0; l < kPanel; ++l)
          ci[l] += x0 * Bf16ToFloat(w[2 * l]) + x1 * Bf16ToFloat(w[2 * l + 1]);
      }
    }
  }
}

template <typename T>
void Epilogue(const GemmArgsT<T>& a, int pc, int nz, const float* cs) {
  const int w = nz * kPanel;
  for (int r = 0; r < a.m; ++r) {
    const int64_t orow = a.out_row != nullptr ? a.out_row[r] : r;
    float* out = a.out + orow * a.ldo;
    float dot = 0.0f;
    for (int z = 0; z < nz; ++z) {
      for (int l = 0; l < kPanel; ++l) {
        const int col = (pc + z) * kPanel + l;
        if (col >= a.n) break;
        float v = cs[static_cast<int64_t>(r) * w + z * kPanel + l];
        if (a.bias != nullptr) v += a.bias[col];
        if (a.relu && v < 0.0f) v = 0.0f;
        switch (a.mode) {
          case EpilogueMode::kStore:
            out[col] = v;
            break;
          case EpilogueMode::kMax:
            if (v > out[col]) out[col] = v;
            break;
          case EpilogueMode::kDot:
            dot += v * a.dot[col];
            break;
        }
      }
    }
    if (a.mode == EpilogueMode::kDot) a.out[orow] += dot;
  }
}

// Smaller tiles than the AVX-512 build: 16 vector registers here.
#ifndef SCN_ENGINE_MR
#define SCN_ENGINE_MR 4
#define SCN_ENGINE_NZ 1
#endif
#include "core/engine/internal/kernels_impl.inc"
#undef SCN_ENGINE_MR
#undef SCN_ENGINE_NZ
static_assert(kMaxTileRows >= kMR && kMaxTilePanels >= kNZ, "scratch bound");

void Gemm(const GemmArgs& a) { GemmDriver(a); }
void GemmBf16(const GemmArgsBf16& a) { GemmDriver(a); }

template <bool kBf16>
void FirstLayerT(const FirstLayerArgs& a) {
  for (int i = 0; i < a.p; ++i) {
    const float* f = a.features + 9 * static_cast<int64_t>(i);
    const float* vt = a.vox_term + static_cast<int64_t>(a.voxel[i]) * a.h;
    for (int c = 0; c < a.h; ++c) {
      float v = a.obj_term[c] + vt[c];
      for (int j = 0; j < 9; ++j) v += f[j] * a.w_pose[j * a.h + c];
      if (v < 0.0f) v = 0.0f;
      if constexpr (kBf16) {
        a.out_bf16[i * a.ldo_bf16 + c] = FloatToBf16(v);
      } else {
        a.out[i * a.ldo + c] = v;
      }
    }
  }
}

void ToBf16(const float* in, int64_t n, uint16_t* out) {
  for (int64_t i = 0; i < n; ++i) out[i] = FloatToBf16(in[i]);
}

}  // namespace

void FillPortableTable(KernelTable* t, const char* name) {
  t->name = name;
  t->native_bf16 = false;
  t->gemm = &Gemm;
  t->gemm_bf16 = &GemmBf16;
  t->first_layer = &FirstLayerT<false>;
  t->first_layer_bf16 = &FirstLayerT<true>;
  t->to_bf16 = &ToBf16;
}
