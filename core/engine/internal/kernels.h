// Internal to core/engine: the dense kernels behind the learned checker.
// Three builds of the same driver (kernels_impl.inc) exist: AVX-512 (AVX512F
// + BF16 intrinsics), AVX2 + FMA and baseline (the portable loops of
// kernels_portable.inc), each in its own translation unit with its own
// target flags; Kernels() picks by CPU at run time. This header is plain C++
// (no Eigen, no intrinsics) so every build can include it.
//
// The product everything reduces to is C = A * B with
//   A: m rows, each the concatenation of `nseg` segments; row r of segment s
//      is seg[s].rows[r] (k contiguous values) or null (all zeros: skipped);
//   B: K x n, packed in column panels of 16: element (k, col) at
//      b[((col / 16) * K + k) * 16 + col % 16] (bf16: pairs of k adjacent,
//      b[(((col / 16) * (K / 2) + k / 2) * 16 + col % 16) * 2 + k % 2]);
//   an epilogue that adds a bias, optionally applies ReLU, then stores,
//   max-reduces into, or dot-reduces rows of the output.
#pragma once

#include <cstddef>
#include <cstdint>

namespace scn::internal {

constexpr int kPanel = 16;        // output columns per packed panel (one zmm)
constexpr int kKBlock = 256;       // k values per inner block (B block stays in L1)
constexpr int kMaxTileRows = 16;   // bounds on any build's micro tile (scratch size)
constexpr int kMaxTilePanels = 4;

enum class EpilogueMode : uint8_t {
  kStore,  // out[orow * ldo + col] = act(c + bias)
  kMax,    // out[orow * ldo + col] = max(out[...], act(c + bias))
  kDot,    // out[orow] += sum_col act(c + bias)[col] * dot[col]
};

// Row r of a segment is rows[r] when `rows` is set (a null entry is a row
// of zeros, skipped when a whole tile is null), else base + r * stride.
template <typename T>
struct GemmSegment {
  const T* const* rows = nullptr;
  const T* base = nullptr;
  int64_t stride = 0;
  int k = 0;         // values per row in this segment (even for bf16)
  int b_offset = 0;  // first k row of B that this segment multiplies
};

template <typename T>  // float, or uint16_t holding bf16
struct GemmArgsT {
  int m = 0;
  const GemmSegment<T>* segs = nullptr;
  int nseg = 0;
  const T* b = nullptr;                // packed, see above
  int k_total = 0;                     // K of the packed B
  int n = 0;                           // true output width; columns >= n are masked
  int panel_begin = 0, panel_end = 0;  // panels [begin, end) of ceil(n / 16)
  EpilogueMode mode = EpilogueMode::kStore;
  bool relu = false;
  const float* bias = nullptr;  // n values (absolute columns) or null
  const float* dot = nullptr;   // kDot: n values
  float* out = nullptr;         // absolute columns; rows through out_row
  int64_t ldo = 0;
  const int32_t* out_row = nullptr;  // m values or null (identity)
  float* scratch = nullptr;          // >= GemmScratchFloats(m) floats
};
using GemmArgs = GemmArgsT<float>;
using GemmArgsBf16 = GemmArgsT<uint16_t>;

// Scratch a Gemm call needs for m rows.
size_t GemmScratchFloats(int m);

// The classifier's first layer over p poses, factorised:
//   h[i] = relu(obj_term + vox_term[voxel[i]] + W_pose x_i),
// x_i the 9 pose features of pose i, W_pose stored 9 x h (row k holds the
// weights of feature k for every unit). first_layer writes float rows
// (out, ldo), first_layer_bf16 bf16 rows (out_bf16, ldo_bf16).
struct FirstLayerArgs {
  int p = 0;
  int h = 0;
  const float* features = nullptr;  // p x 9
  const int32_t* voxel = nullptr;   // p
  const float* obj_term = nullptr;  // h (includes the bias)
  const float* vox_term = nullptr;  // voxels x h
  const float* w_pose = nullptr;    // 9 x h
  float* out = nullptr;
  int64_t ldo = 0;
  uint16_t* out_bf16 = nullptr;
  int64_t ldo_bf16 = 0;
};

struct KernelTable {
  const char* name = "";
  bool native_bf16 = false;  // bf16 products run in hardware
  void (*gemm)(const GemmArgs&) = nullptr;
  void (*gemm_bf16)(const GemmArgsBf16&) = nullptr;
  void (*first_layer)(const FirstLayerArgs&) = nullptr;
  void (*first_layer_bf16)(const FirstLayerArgs&) = nullptr;
  // out[i] = bf16(in[i]) for i < n (round to nearest even).
  void (*to_bf16)(const float* in, int64_t n, uint16_t* out) = nullptr;
};

// The best table for this CPU: "avx512", else "avx2", else "generic".
// SCN_ENGINE_KERNELS=generic or =avx2 caps the choice (tests, benchmarks).
const KernelTable& Kernels();
const KernelTable& GenericKernels();
// Null when the CPU lacks AVX2 or FMA.
const KernelTable* Avx2Kernels();
// Null when the CPU lacks AVX512F/BW/DQ/VL; its bf16 entries are the
// generic (emulated) ones when it lacks AVX512_BF16.
const KernelTable* Avx512Kernels();

// float -> bf16, round to nearest even (NaN kept quiet), and back.
uint16_t FloatToBf16(float x);
float Bf16ToFloat(uint16_t x);

}  // namespace scn::internal
