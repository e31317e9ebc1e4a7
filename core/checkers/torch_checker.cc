#include "core/checkers/torch_checker.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/common/stopwatch.h"
#include "core/engine/learned_inputs.h"
#include "core/model/inputs.h"
#include "core/training/collision_net.h"
#include "core/training/net_torch.h"
#include "core/training/pair_inputs.h"

namespace scn {
namespace {

class TorchSceneEncoding final : public SceneEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + static_cast<size_t>(vox_term.numel()) * sizeof(float);
  }
  uint32_t fingerprint = 0;
  torch::Tensor vox_term;  // [Vc, h1] on the device
};

class TorchObjectEncoding final : public ObjectEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + static_cast<size_t>(obj_term.numel()) * sizeof(float);
  }
  uint32_t fingerprint = 0;
  torch::Tensor obj_term;  // [1, h1] on the device
};

template <typename Enc, typename Base>
absl::StatusOr<const Enc*> Cast(const Base& base, uint32_t fingerprint, const char* what) {
  const Enc* e = dynamic_cast<const Enc*>(&base);
  if (e == nullptr)
    return absl::InvalidArgumentError(
        absl::StrCat(what, " encoding was not made by a libtorch learned checker"));
  if (e->fingerprint != fingerprint)
    return absl::InvalidArgumentError(
        absl::StrCat(what, " encoding was made with a different model"));
  return e;
}

// Host staging tensors: pinned when the device is CUDA, so copies to it
// are DMA transfers (libtorch caches pinned blocks across calls).
torch::TensorOptions Host(torch::Dtype dtype, const torch::Device& device) {
  return torch::TensorOptions().dtype(dtype).pinned_memory(device.is_cuda());
}

absl::Status TorchError(const char* stage, const std::exception& e) {
  return absl::InternalError(absl::StrCat("libtorch ", stage, " failed: ", e.what()));
}

}  // namespace

TorchLearnedChecker::~TorchLearnedChecker() = default;

absl::StatusOr<std::unique_ptr<TorchLearnedChecker>> TorchLearnedChecker::Load(
    const std::string& model_path, const TorchCheckerOptions& options) {
  auto file = ReadModelFile(model_path);
  if (!file.ok()) return file.status();
  return FromModelFile(*std::move(file), options, model_path);
}

absl::StatusOr<std::unique_ptr<TorchLearnedChecker>> TorchLearnedChecker::FromModelFile(
    ModelFile file, const TorchCheckerOptions& options, const std::string& source) {
  if (options.max_scene_points < 0)
    return absl::InvalidArgumentError(absl::StrCat(
        "max_scene_points must be >= 0 (0: the model's), got ", options.max_scene_points));
  if (options.max_batch_rows < 1)
    return absl::InvalidArgumentError(
        absl::StrCat("max_batch_rows must be >= 1, got ", options.max_batch_rows));
  if (options.cpu_threads < 0 || options.cpu_threads > 256)
    return absl::InvalidArgumentError(
        absl::StrCat("cpu_threads must be in [0, 256], got ", options.cpu_threads));
  const uint32_t fingerprint = ModelFingerprint(file);
  auto loaded = LoadModelFromFile(std::move(file), source);
  if (!loaded.ok()) return loaded.status();
  // The device is checked first, so a CPU-only libtorch answers with what
  // is missing rather than a model error.
  SCN_ASSIGN_OR_RETURN(const torch::Device device, internal::ParseDevice(options.device));
  auto net = CollisionNet::FromLoaded(*loaded, options.device);
  if (!net.ok()) return net.status();
  if (device.is_cpu() && options.cpu_threads > 0) SetModelThreads(options.cpu_threads);
  std::unique_ptr<TorchLearnedChecker> checker(new TorchLearnedChecker());
  checker->options_ = options;
  checker->fingerprint_ = fingerprint;
  // Take the network's state out of its facade: this checker owns it.
  checker->state_ = std::make_unique<internal::NetState>((*net)->state());
  checker->state_->net->eval();
  return checker;
}

CheckerCapabilities TorchLearnedChecker::capabilities() const {
  const ModelConfig& c = state_->config;
  CheckerCapabilities caps;
  caps.name = "learned";
  caps.exact = false;
  caps.probabilistic = true;
  caps.default_threshold = c.default_threshold;
  caps.volume_M.min = c.volume_lower;
  caps.volume_M.max = c.volume_upper;
  return caps;
}

const ModelConfig& TorchLearnedChecker::config() const { return state_->config; }
std::string TorchLearnedChecker::device() const { return state_->device.str(); }
int64_t TorchLearnedChecker::scene_point_budget() const {
  const int64_t model = state_->config.scene_points;
  return options_.max_scene_points > 0 ? std::min<int64_t>(options_.max_scene_points, model)
                                       : model;
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> TorchLearnedChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  const auto t0 = SteadyClock::now();
  SortedScene sorted;
  SampleScene(state_->config, scene_point_budget(), options_.sampling_seed, cloud_M, n, &sorted);
  const int64_t m = sorted.size();
  auto enc = std::make_shared<TorchSceneEncoding>();
  enc->fingerprint = fingerprint_;
  enc->points_in = n;
  enc->points_kept = m;
  enc->points_outside = n - sorted.in_volume;
  try {
    torch::NoGradGuard no_grad;
    const torch::Device& dev = state_->device;
    torch::Tensor rel = torch::empty({m, 3}, Host(torch::kFloat, dev));
    torch::Tensor voxel = torch::empty({m}, Host(torch::kInt64, dev));
    if (m > 0) std::memcpy(rel.data_ptr<float>(), sorted.rel.data(), m * 3 * sizeof(float));
    int64_t* vp = voxel.data_ptr<int64_t>();
    for (int64_t i = 0; i < m; ++i) vp[i] = sorted.voxel[i];
    rel = rel.to(dev, /*non_blocking=*/true);
    voxel = voxel.to(dev, /*non_blocking=*/true);
    auto& net = state_->net;
    const torch::Tensor features = net->scene->forward(rel, voxel, /*batch_size=*/1);
    enc->vox_term = net->classifier->VoxelTerm(features).contiguous();
  } catch (const std::exception& e) {
    return TorchError("scene encoding", e);
  }
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> TorchLearnedChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  const auto t0 = SteadyClock::now();
  const ModelConfig& c = state_->config;
  SCN_ASSIGN_OR_RETURN(SampledObject sampled,
                       SampleObject(c, options_.sampling_seed, cloud_O, n));
  PreparedPair pair;
  SCN_ASSIGN_OR_RETURN(pair.object, PrepareObject(c, sampled.centred));
  auto enc = std::make_shared<TorchObjectEncoding>();
  enc->fingerprint = fingerprint_;
  enc->centroid_O = sampled.centroid_O;
  enc->points_in = n;
  try {
    torch::NoGradGuard no_grad;
    // A batch of one pair with no scene points and no queries: only the
    // object tensors are read.
    const internal::BatchTensors batch = internal::Collate(c, {&pair}).To(state_->device);
    auto& net = state_->net;
    enc->obj_term = net->classifier->PairTerm(net->object->forward(batch)).contiguous();
  } catch (const std::exception& e) {
    return TorchError("object encoding", e);
  }
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(enc));
}

absl::Status TorchLearnedChecker::DoScorePoses(const SceneEncoding& scene,
                                               const ObjectEncoding& object, const float* poses,
                                               int64_t n, float* probabilities,
                                               uint8_t* out_of_volume) const {
  const ObjectEncoding* objects[1] = {&object};
  return ScoreRows(scene, objects, 1, poses, n, probabilities, out_of_volume);
}

absl::Status TorchLearnedChecker::DoScoreLinks(const SceneEncoding& scene,
                                               const ObjectEncoding* const* links, int num_links,
                                               const float* poses, int64_t num_configs,
                                               float* probabilities,
                                               uint8_t* out_of_volume) const {
  // Configuration-major rows: row q * L + l is link l of configuration q.
  return ScoreRows(scene, links, num_links, poses, num_configs * num_links, probabilities,
                   out_of_volume);
}

absl::Status TorchLearnedChecker::ScoreRows(const SceneEncoding& scene_base,
                                            const ObjectEncoding* const* objects,
                                            int num_objects, const float* poses, int64_t rows,
                                            float* probabilities,
                                            uint8_t* out_of_volume) const {
  SCN_ASSIGN_OR_RETURN(const TorchSceneEncoding* scene,
                       (Cast<TorchSceneEncoding>(scene_base, fingerprint_, "scene")));
  std::vector<const TorchObjectEncoding*> objs(num_objects);
  for (int l = 0; l < num_objects; ++l) {
    SCN_ASSIGN_OR_RETURN(objs[l],
                         (Cast<TorchObjectEncoding>(*objects[l], fingerprint_, "object")));
  }
  if (rows == 0) return absl::OkStatus();
  const QueryGeometry g = QueryGeometryOf(state_->config);
  const torch::Device& dev = state_->device;
  try {
    torch::NoGradGuard no_grad;
    auto& classifier = state_->net->classifier;
    // Every object's term in one [L, h1] table, gathered per row.
    std::vector<torch::Tensor> terms;
    for (const TorchObjectEncoding* o : objs) terms.push_back(o->obj_term);
    const torch::Tensor obj_table = torch::cat(terms, 0);
    const int64_t chunk = std::min(rows, options_.max_batch_rows);
    torch::Tensor features = torch::empty({chunk, 9}, Host(torch::kFloat, dev));
    torch::Tensor voxel = torch::empty({chunk}, Host(torch::kInt64, dev));
    torch::Tensor object = torch::empty({chunk}, Host(torch::kInt64, dev));
    std::vector<int64_t> row_of(chunk);
    for (int64_t r0 = 0; r0 < rows; r0 += chunk) {
      const int64_t r1 = std::min(rows, r0 + chunk);
      float* fp = features.data_ptr<float>();
      int64_t* vp = voxel.data_ptr<int64_t>();
      int64_t* op = object.data_ptr<int64_t>();
      int64_t m = 0;
      int32_t cell = 0;
      for (int64_t r = r0; r < r1; ++r) {
        const int l = static_cast<int>(r % num_objects);
        if (PoseFeatures(g, poses + 12 * r, objs[l]->centroid_O, fp + 9 * m, &cell)) {
          out_of_volume[r] = 0;
          vp[m] = cell;
          op[m] = l;
          row_of[m++] = r;
        } else {
          out_of_volume[r] = 1;
          probabilities[r] = 0.0f;
        }
      }
      if (m == 0) continue;
      // The staging buffers are refilled next chunk: safe, because the
      // blocking copy of the answers back waits for these transfers.
      const torch::Tensor f = features.narrow(0, 0, m).to(dev, /*non_blocking=*/true);
      const torch::Tensor v = voxel.narrow(0, 0, m).to(dev, /*non_blocking=*/true);
      const torch::Tensor o = object.narrow(0, 0, m).to(dev, /*non_blocking=*/true);
      torch::Tensor h = scene->vox_term.index_select(0, v) + obj_table.index_select(0, o);
      const torch::Tensor p =
          torch::sigmoid(classifier->LogitsFromTerms(std::move(h), f)).to(torch::kCPU).contiguous();
      const float* pp = p.data_ptr<float>();
      for (int64_t j = 0; j < m; ++j) probabilities[row_of[j]] = pp[j];
    }
  } catch (const std::exception& e) {
    return TorchError("pose scoring", e);
  }
  return absl::OkStatus();
}

}  // namespace scn
