// Internal to core/training (its tests, and the libtorch checker
// core/checkers/torch_checker.cc): the libtorch modules of SceneCollisionNet.
// This header includes <torch/torch.h>; never include it from a public header.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "core/model/model_config.h"
#include "core/model/model_file.h"
#include "core/training/pair_inputs.h"

namespace scn::internal {

// A batch of B pairs on one device. Points and queries of all pairs are
// concatenated; indices are global (pair b's fine voxel v is b * V + v).
struct BatchTensors {
  int64_t batch_size = 0;
  torch::Tensor scene_rel;             // [Ns, 3] float
  torch::Tensor scene_voxel;           // [Ns] int64 in [0, B * V_fine)
  torch::Tensor obj_g1;                // [B, S1, K1, 3]
  torch::Tensor obj_g2;                // [B, S2, K2, 3]
  torch::Tensor obj_idx2;              // [B * S2 * K2] int64 in [0, B * S1)
  torch::Tensor obj_c2;                // [B, S2, 3]
  torch::Tensor query_features;        // [Nq, 9]
  torch::Tensor query_voxel;           // [Nq] int64 in [0, B * V_coarse)
  torch::Tensor query_pair;            // [Nq] int64 in [0, B)
  torch::Tensor labels;                // [Nq] float 0/1
  std::vector<int64_t> query_offsets;  // B + 1 prefix sums

  BatchTensors To(const torch::Device& device) const;
};

// CPU tensors for `pairs` (which must outlive nothing: data are copied).
BatchTensors Collate(const ModelConfig& config, const std::vector<const PreparedPair*>& pairs);

// Max over the rows of `features` ([N, C], values >= 0) that share a voxel
// id; voxels without rows are 0. Result [num_voxels, C]. CPU: a custom
// kernel with an argmax backward; CUDA: scatter_reduce("amax").
torch::Tensor VoxelMax(const torch::Tensor& features, const torch::Tensor& voxel,
                       int64_t num_voxels);
// CPU only, no autograd: {max [num_voxels, C], argmax row [num_voxels, C]
// int32, -1 where a voxel has no rows}.
std::pair<torch::Tensor, torch::Tensor> VoxelMaxArgmax(const torch::Tensor& features,
                                                       const torch::Tensor& voxel,
                                                       int64_t num_voxels);

// x -> ReLU(W_k ... ReLU(W_0 x)) over the last dimension.
torch::Tensor ApplyMlp(const torch::nn::ModuleList& layers, torch::Tensor x);

class SceneEncoderImpl : public torch::nn::Module {
 public:
  explicit SceneEncoderImpl(const ModelConfig& config);
  // Returns [B * V_coarse, 2 * conv1] coarse voxel features (A then B).
  torch::Tensor forward(const torch::Tensor& scene_rel, const torch::Tensor& scene_voxel,
                        int64_t batch_size);
  // Stage outputs of the last forward when `keep_stages` is set (tests).
  bool keep_stages = false;
  std::vector<std::pair<std::string, torch::Tensor>> stages;
  // Training on the CPU: back-propagate only through the points that win a
  // voxel max (see net.cc); false: the plain full-cloud graph.
  bool sparse_point_backward = true;

  torch::nn::ModuleList mlp;
  torch::nn::Conv3d conv1{nullptr}, conv2{nullptr};
  torch::nn::ConvTranspose3d deconv{nullptr};

 private:
  torch::Tensor PointMaxWithSparseBackward(const torch::Tensor& scene_rel,
                                           const torch::Tensor& scene_voxel, int64_t num_voxels);
  std::array<int, 3> dims_;
};
TORCH_MODULE(SceneEncoder);

class SetAbstractionImpl : public torch::nn::Module {
 public:
  SetAbstractionImpl(int in, const std::vector<int>& widths);
  torch::nn::ModuleList mlp;
};
TORCH_MODULE(SetAbstraction);

class ObjectEncoderImpl : public torch::nn::Module {
 public:
  explicit ObjectEncoderImpl(const ModelConfig& config);
  // [B, object feature width].
  torch::Tensor forward(const BatchTensors& batch);
  bool keep_stages = false;
  std::vector<std::pair<std::string, torch::Tensor>> stages;

  SetAbstraction sa1{nullptr}, sa2{nullptr}, sa3{nullptr};
  torch::nn::ModuleList fc;
};
TORCH_MODULE(ObjectEncoder);

class ClassifierImpl : public torch::nn::Module {
 public:
  explicit ClassifierImpl(const ModelConfig& config);
  // Logits [Nq]. The first layer is factorised: W_obj f_obj per pair,
  // W_vox f_vox per coarse voxel, W_pose x per query, gathered and summed.
  torch::Tensor forward(const torch::Tensor& object_features, const torch::Tensor& voxel_features,
                        const torch::Tensor& query_features, const torch::Tensor& query_voxel,
                        const torch::Tensor& query_pair);
  // The same function through the plain concatenation (reference, tests).
  torch::Tensor ForwardConcat(const torch::Tensor& object_features,
                              const torch::Tensor& voxel_features,
                              const torch::Tensor& query_features, const torch::Tensor& query_voxel,
                              const torch::Tensor& query_pair);

  // The factorised first layer in parts, for callers that cache encodings
  // (torch_checker.cc): W_obj f_obj + b1 per pair [B, H], W_vox f_vox per
  // coarse voxel [B Vc, H], and the logits [Nq] from the gathered sum h of
  // both plus W_pose x added here. forward() is exactly these.
  torch::Tensor PairTerm(const torch::Tensor& object_features);
  torch::Tensor VoxelTerm(const torch::Tensor& voxel_features);
  torch::Tensor LogitsFromTerms(torch::Tensor h, const torch::Tensor& query_features);

  torch::nn::ModuleList fc;

 private:
  torch::Tensor Tail(torch::Tensor h);
  int object_width_, voxel_width_;
};
TORCH_MODULE(Classifier);

class SceneCollisionNetImpl : public torch::nn::Module {
 public:
  explicit SceneCollisionNetImpl(const ModelConfig& config);
  torch::Tensor forward(const BatchTensors& batch);  // logits [Nq]
  // He-normal weights, zero biases (called by the constructor; seeded by
  // torch::manual_seed).
  void InitWeights();

  SceneEncoder scene{nullptr};
  ObjectEncoder object{nullptr};
  Classifier classifier{nullptr};
};
TORCH_MODULE(SceneCollisionNet);

// Parameters in ExpectedTensors(config) order (names and shapes checked).
std::vector<std::pair<std::string, torch::Tensor>> OrderedParameters(const ModelConfig& config,
                                                                     SceneCollisionNet& net);

// Copies tensors `prefix + name` of `file` into the parameters (shapes must
// match; ValidateModelTensors first for a friendly error).
absl::Status ImportParameters(const ModelFile& file, const std::string& prefix,
                              const std::vector<std::pair<std::string, torch::Tensor>>& params);
// Appends the parameters (as CPU float32 copies) to `file`, names prefixed.
void ExportParameters(const std::vector<std::pair<std::string, torch::Tensor>>& params,
                      const std::string& prefix, ModelFile* file);

absl::StatusOr<torch::Device> ParseDevice(const std::string& device);

// Behind CollisionNet.
struct NetState {
  ModelConfig config;
  torch::Device device{torch::kCPU};
  SceneCollisionNet net{nullptr};
};

}  // namespace scn::internal
