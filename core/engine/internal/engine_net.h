// Internal to core/engine: SceneCollisionNet inference without libtorch.
// Weights come from a model file (core/model/model_file.h), packed once for
// the kernels in kernels.h; the three stages (scene encoder, object
// encoder, classifier) run on a ThreadPool.
//
// Layouts: point clouds n x 3 float row-major (metres); voxel features are
// rows (voxel-major, channel fastest), flat voxel index x-major
// ((i0 * D1 + i1) * D2 + i2) as in the model.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/parallel_for.h"
#include "core/engine/internal/kernels.h"
#include "core/engine/learned_inputs.h"  // SortedScene
#include "core/model/inputs.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"

namespace scn::internal {

// A 64-byte aligned array (packed weights are read with full-width loads).
template <typename T>
class AlignedArray {
 public:
  AlignedArray() = default;
  explicit AlignedArray(size_t n) { Resize(n); }
  void Resize(size_t n) {
    const size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    data_.reset(static_cast<T*>(std::aligned_alloc(64, bytes == 0 ? 64 : bytes)));
    size_ = n;
  }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  size_t size() const { return size_; }
  T& operator[](size_t i) { return data_.get()[i]; }
  const T& operator[](size_t i) const { return data_.get()[i]; }

 private:
  struct Free {
    void operator()(T* p) const { std::free(p); }
  };
  std::unique_ptr<T, Free> data_;
  size_t size_ = 0;
};

// B = K x N packed in 16-column panels (float, and bf16 when asked).
struct PackedMatrix {
  int k = 0, n = 0;
  AlignedArray<float> f32;
  AlignedArray<uint16_t> bf16;  // empty unless packed for bf16
  int panels() const { return (n + kPanel - 1) / kPanel; }
};

// One Linear / conv layer as a product: weights B and a bias (n values,
// or empty).
struct PackedLayer {
  PackedMatrix w;
  std::vector<float> bias;
  const float* bias_or_null() const { return bias.empty() ? nullptr : bias.data(); }
};

struct ClassifierWeights {
  int h1 = 0;          // first-layer width
  PackedMatrix w_obj;  // obj_width x h1 (with bias b1 applied at encode)
  std::vector<float> b1;
  PackedMatrix w_vox;               // vox_width x h1
  std::vector<float> w_pose;        // 9 x h1
  std::vector<PackedLayer> hidden;  // layers 2 .. last hidden
  std::vector<float> w_out;         // last hidden width
  float b_out = 0.0f;
};

// Per-thread reusable buffers (grow only).
struct Scratch {
  std::vector<float> a, b, c, gemm;
  std::vector<uint16_t> a16, b16;
  std::vector<float> features;
  std::vector<int32_t> voxel, index;
  std::vector<float> logits;
};
Scratch& ThreadScratch();

// bf16 refinement: probabilities within `margin` of any of `thresholds`
// are recomputed in float32.
struct Bf16Refine {
  float margin = 0;
  std::vector<float> thresholds;
  bool Near(float p) const {
    for (float t : thresholds)
      if (p - t < margin && t - p < margin) return true;
    return false;
  }
};

class EngineNet {
 public:
  // Packs the weights of `file` (validated against `config` by the caller).
  // `bf16` also packs the classifier's layers 2+ in bf16; `bf16_encoders`
  // runs the encoders' large products in bf16 (point-MLP layers after the
  // first, both 3D convolutions; layers of odd input width stay float).
  static absl::StatusOr<std::unique_ptr<EngineNet>> Create(const ModelConfig& config,
                                                           const ModelFile& file, bool bf16,
                                                           bool bf16_encoders = false);
  // Whether the classifier can run in bf16: at least two hidden layers, of
  // even widths (Create refuses bf16 otherwise).
  static bool ClassifierAllowsBf16(const ModelConfig& config);

  const ModelConfig& config() const { return config_; }
  int h1() const { return cls_.h1; }
  int coarse_voxels() const { return config_.NumCoarseVoxels(); }

  // vox_term: coarse_voxels() x h1 floats, W_vox f_vox per coarse voxel.
  void EncodeScene(const SortedScene& scene, ThreadPool& pool, float* vox_term) const;

  // The grouped SA1/SA2 neighbourhoods of core/model/inputs.h (only the
  // distinct leading neighbours of each ball, n1 / n2, are used; the rest
  // repeat the first); obj_term: h1 floats, W_obj f_obj + b1.
  void EncodeObject(const ObjectInput& input, ThreadPool& pool, float* obj_term) const;

  // Logits of p <= kMaxBlock poses (features p x 9, coarse voxel per pose).
  static constexpr int kMaxBlock = 256;
  void ScoreBlock(int p, const float* features, const int32_t* voxel, const float* obj_term,
                  const float* vox_term, bool bf16, Scratch& scratch, float* logits) const;

  const KernelTable& kernels() const { return *kernels_; }
  void set_kernels(const KernelTable* k) { kernels_ = k; }
  bool has_bf16() const { return has_bf16_; }

 private:
  EngineNet() = default;
  // Rows [0, m) of a point MLP; the last layer max-reduces into
  // out[out_row[r]] (ldo). `segs0` are the first layer's input segments.
  void RunPointMlp(const std::vector<PackedLayer>& layers, int m, const GemmSegment<float>* segs0,
                   int nseg0, float* out, int64_t ldo, const int32_t* out_row, Scratch& s) const;

  ModelConfig config_;
  const KernelTable* kernels_ = nullptr;
  bool has_bf16_ = false;
  std::vector<PackedLayer> scene_mlp_;
  PackedLayer conv1_, conv2_, deconv_;  // deconv: K = 8 * conv2 (offset-major)
  std::vector<PackedLayer> sa1_, sa2_, sa3_, fc_;
  ClassifierWeights cls_;
  // Static grid tables.
  std::vector<int32_t> conv1_rows_;  // row r -> fine voxel (coarse-block-major)
  std::vector<int32_t> conv1_out_;   // row r -> coarse voxel
  std::vector<int32_t> conv1_nbr_;   // [27][V_fine] neighbour fine voxel per row, or -1
  std::vector<int32_t> conv2_rows_, conv2_out_, conv2_nbr_;  // on the coarse grid
  std::vector<int32_t> deconv_child_;  // [8][V_coarse2] input voxel -> coarse voxel
};

}  // namespace scn::internal
