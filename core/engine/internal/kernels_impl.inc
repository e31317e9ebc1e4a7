// The Gemm driver shared by every kernel build (AVX-512, AVX2, baseline).
// Included inside the namespace of one build, after that build has defined:
//   template <int MR, int NZ> void Micro(const float* const* a, int k,
//       const float* b, int64_t panel_stride, float* const* c);
//   template <int MR, int NZ> void MicroBf16(const uint16_t* const* a, int k,
//       const uint16_t* b, int64_t panel_stride, float* const* c);
//   template <typename T> void Epilogue(const GemmArgsT<T>& a, int panel, int nz,
//       const float* cs);
// Micro adds A_tile (MR rows, k values) x B_panels (NZ panels) into the
// MR rows c[i] of NZ * 16 values. The tile size is the build's choice
// (SCN_ENGINE_MR / SCN_ENGINE_NZ before inclusion; measured on this CPU for
// AVX-512: 8 x 2 panels 207 GFLOPS per core, 8 x 3: 191, 12 x 2: 197,
// 6 x 4: 201, 16 x 1: 147). No standard-library templates here: this file
// is compiled with different target flags in different translation units,
// and only internal-linkage code may differ between them.

#ifndef SCN_ENGINE_MR
#define SCN_ENGINE_MR 8
#define SCN_ENGINE_NZ 2
#endif
constexpr int kMR = SCN_ENGINE_MR;  // rows per micro tile
constexpr int kNZ = SCN_ENGINE_NZ;  // panels per micro tile

alignas(64) const float kZerosF[kKBlock] = {};
alignas(64) const uint16_t kZerosH[kKBlock] = {};

inline int MinI(int a, int b) { return a < b ? a : b; }
inline const float* ZeroRow(const float*) { return kZerosF; }
inline const uint16_t* ZeroRow(const uint16_t*) { return kZerosH; }

template <int MR, int NZ>
inline void MicroT(const float* const* a, int k, const float* b, int64_t ps, float* const* c) {
  Micro<MR, NZ>(a, k, b, ps, c);
}
template <int MR, int NZ>
inline void MicroT(const uint16_t* const* a, int k, const uint16_t* b, int64_t ps,
                   float* const* c) {
  MicroBf16<MR, NZ>(a, k, b, ps, c);
}

// Scratch: the C strip (m_pad x kNZ * 16) and one dummy C row.
inline size_t StripFloats(int m) {
  return static_cast<size_t>((m + kMR - 1) / kMR * kMR) * kNZ * kPanel;
}
inline size_t ScratchFloatsFor(int m) { return StripFloats(m) + kNZ * kPanel; }
// (GemmScratchFloats in kernels.h covers this for every build.)

constexpr int kRowGroup = 512;  // rows compacted at a time (stack lists)

// One chunk of NZ panels starting at `pc`, all rows, all segments. Each
// segment is multiplied over its non-null rows only (compacted into tiles),
// so zero rows (empty voxels, padding) cost nothing.
template <typename T, int NZ>
void GemmChunk(const GemmArgsT<T>& a, int pc, float* cs) {
  const int w = NZ * kPanel;
  const size_t strip = StripFloats(a.m);
  for (size_t i = 0; i < strip; ++i) cs[i] = 0.0f;
  float* dummy = cs + strip;
  const T* act_a[kRowGroup];
  int32_t act_r[kRowGroup];
  const int64_t ps = static_cast<int64_t>(a.k_total) * kPanel;  // elements per panel
  const T* zero = ZeroRow(a.b);
  for (int s = 0; s < a.nseg; ++s) {
    const GemmSegment<T>& seg = a.segs[s];
    for (int g0 = 0; g0 < a.m; g0 += kRowGroup) {
      const int g1 = MinI(a.m, g0 + kRowGroup);
      int n = 0;
      for (int r = g0; r < g1; ++r) {
        const T* p =
            seg.rows != nullptr ? seg.rows[r] : seg.base + static_cast<int64_t>(r) * seg.stride;
        if (p == nullptr) continue;
        act_a[n] = p;
        act_r[n++] = r;
      }
      for (int kb = 0; kb < seg.k; kb += kKBlock) {
        const int kk = MinI(kKBlock, seg.k - kb);
        const T* bp = a.b + (static_cast<int64_t>(pc) * a.k_total + seg.b_offset + kb) * kPanel;
        for (int t0 = 0; t0 < n; t0 += kMR) {
          const T* rows[kMR];
          float* crow[kMR];
          for (int i = 0; i < kMR; ++i) {
            if (t0 + i < n) {
              rows[i] = act_a[t0 + i] + kb;
              crow[i] = cs + static_cast<int64_t>(act_r[t0 + i]) * w;
            } else {
              rows[i] = zero;
              crow[i] = dummy;
            }
          }
          MicroT<kMR, NZ>(rows, kk, bp, ps, crow);
        }
      }
    }
  }
  Epilogue(a, pc, NZ, cs);
}

template <typename T>
void GemmDriver(const GemmArgsT<T>& a) {
  if (a.m <= 0) return;
  int pc = a.panel_begin;
  for (; pc + kNZ <= a.panel_end; pc += kNZ) GemmChunk<T, kNZ>(a, pc, a.scratch);
  for (; pc < a.panel_end; ++pc) GemmChunk<T, 1>(a, pc, a.scratch);
}
