// SceneCollisionNet in libtorch: modules, batching, the voxel max kernel,
// weight import/export, and the CollisionNet facade.
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"
#include "core/training/collision_net.h"
#include "core/training/cpu_allocator.h"
#include "core/training/net_torch.h"

namespace scn {
namespace internal {
namespace {

namespace nn = torch::nn;
using torch::Tensor;

// 1 / (typical spread of coordinate inputs, metres); see InitWeights().
constexpr double kCoordinateInitScale = 20.0;

template <typename T>
Tensor FromVector(const std::vector<T>& v, torch::Dtype dtype, std::vector<int64_t> shape) {
  Tensor t = torch::empty(shape, torch::TensorOptions().dtype(dtype));
  SCN_CHECK(static_cast<size_t>(t.numel()) == v.size());
  if (!v.empty()) std::memcpy(t.data_ptr(), v.data(), v.size() * sizeof(T));
  return t;
}

nn::ModuleList MakeMlp(int in, const std::vector<int>& widths) {
  nn::ModuleList list;
  for (int w : widths) {
    list->push_back(nn::Linear(in, w));
    in = w;
  }
  return list;
}

// CPU voxel max with an argmax backward.
class VoxelMaxFunction : public torch::autograd::Function<VoxelMaxFunction> {
 public:
  static Tensor forward(torch::autograd::AutogradContext* ctx, const Tensor& features,
                        const Tensor& voxel, int64_t num_voxels) {
    auto [out, arg] = VoxelMaxArgmax(features, voxel, num_voxels);
    ctx->save_for_backward({arg});
    ctx->saved_data["n"] = features.size(0);
    return out;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const Tensor arg = ctx->get_saved_variables()[0];
    const int64_t n = ctx->saved_data["n"].toInt();
    const Tensor g = grads[0].contiguous();
    const int64_t v = arg.size(0), c = arg.size(1);
    Tensor gx = torch::zeros({n, c}, g.options());
    const float* gp = g.data_ptr<float>();
    const int32_t* ap = arg.data_ptr<int32_t>();
    float* xp = gx.data_ptr<float>();
    // Each point lies in one voxel, so every (point, channel) target is
    // written at most once.
    at::parallel_for(0, v, 8, [&](int64_t v0, int64_t v1) {
      for (int64_t j = v0; j < v1; ++j) {
        for (int64_t k = 0; k < c; ++k) {
          const int32_t a = ap[j * c + k];
          if (a >= 0) xp[a * c + k] = gp[j * c + k];
        }
      }
    });
    return {gx, Tensor(), Tensor()};
  }
};

}  // namespace

// Each (voxel, channel) cell is owned by one thread (parallel over channel
// blocks), so the result is deterministic.
std::pair<Tensor, Tensor> VoxelMaxArgmax(const Tensor& features, const Tensor& voxel,
                                         int64_t num_voxels) {
  const Tensor x = features.contiguous();
  const Tensor vox = voxel.contiguous();
  const int64_t n = x.size(0), c = x.size(1);
  Tensor out = torch::zeros({num_voxels, c}, x.options());
  Tensor arg = torch::full({num_voxels, c}, -1, x.options().dtype(torch::kInt32));
  const float* xp = x.data_ptr<float>();
  const int64_t* vp = vox.data_ptr<int64_t>();
  float* op = out.data_ptr<float>();
  int32_t* ap = arg.data_ptr<int32_t>();
  at::parallel_for(0, c, 16, [&](int64_t c0, int64_t c1) {
    for (int64_t i = 0; i < n; ++i) {
      const float* row = xp + i * c;
      float* orow = op + vp[i] * c;
      int32_t* arow = ap + vp[i] * c;
      for (int64_t k = c0; k < c1; ++k) {
        if (row[k] > orow[k]) {
          orow[k] = row[k];
          arow[k] = static_cast<int32_t>(i);
        }
      }
    }
  });
  return {out, arg};
}

BatchTensors BatchTensors::To(const torch::Device& device) const {
  if (device.is_cpu()) return *this;
  BatchTensors b = *this;
  for (Tensor* t : {&b.scene_rel, &b.scene_voxel, &b.obj_g1, &b.obj_g2, &b.obj_idx2, &b.obj_c2,
                    &b.query_features, &b.query_voxel, &b.query_pair, &b.labels}) {
    if (t->defined()) *t = t->to(device, /*non_blocking=*/true);
  }
  return b;
}

BatchTensors Collate(const ModelConfig& config, const std::vector<const PreparedPair*>& pairs) {
  const int64_t b = static_cast<int64_t>(pairs.size());
  const int64_t vf = config.NumFineVoxels(), vc = config.NumCoarseVoxels();
  const int s1 = config.sa1.centroids, k1 = config.sa1.neighbours;
  const int s2 = config.sa2.centroids, k2 = config.sa2.neighbours;
  int64_t ns = 0, nq = 0;
  for (const auto* p : pairs) {
    ns += p->scene.size();
    nq += p->queries.size();
  }
  BatchTensors t;
  t.batch_size = b;
  t.scene_rel = torch::empty({ns, 3});
  t.scene_voxel = torch::empty({ns}, torch::kInt64);
  t.obj_g1 = torch::empty({b, s1, k1, 3});
  t.obj_g2 = torch::empty({b, s2, k2, 3});
  t.obj_idx2 = torch::empty({b * s2 * k2}, torch::kInt64);
  t.obj_c2 = torch::empty({b, s2, 3});
  t.query_features = torch::empty({nq, 9});
  t.query_voxel = torch::empty({nq}, torch::kInt64);
  t.query_pair = torch::empty({nq}, torch::kInt64);
  t.labels = torch::empty({nq});
  t.query_offsets.assign(1, 0);
  float* rel = t.scene_rel.data_ptr<float>();
  int64_t* sv = t.scene_voxel.data_ptr<int64_t>();
  float* g1 = t.obj_g1.data_ptr<float>();
  float* g2 = t.obj_g2.data_ptr<float>();
  int64_t* idx2 = t.obj_idx2.data_ptr<int64_t>();
  float* c2 = t.obj_c2.data_ptr<float>();
  float* qf = t.query_features.data_ptr<float>();
  int64_t* qv = t.query_voxel.data_ptr<int64_t>();
  int64_t* qp = t.query_pair.data_ptr<int64_t>();
  float* lab = t.labels.data_ptr<float>();
  for (int64_t i = 0; i < b; ++i) {
    const PreparedPair& p = *pairs[i];
    SCN_CHECK(p.object.g1.size() == static_cast<size_t>(s1) * k1 * 3);
    SCN_CHECK(p.object.g2.size() == static_cast<size_t>(s2) * k2 * 3);
    const int64_t n = p.scene.size();
    std::memcpy(rel, p.scene.rel.data(), n * 3 * sizeof(float));
    for (int64_t j = 0; j < n; ++j) sv[j] = i * vf + p.scene.voxel[j];
    rel += n * 3;
    sv += n;
    std::memcpy(g1 + i * s1 * k1 * 3, p.object.g1.data(), p.object.g1.size() * sizeof(float));
    std::memcpy(g2 + i * s2 * k2 * 3, p.object.g2.data(), p.object.g2.size() * sizeof(float));
    std::memcpy(c2 + i * s2 * 3, p.object.c2.data(), p.object.c2.size() * sizeof(float));
    for (int64_t j = 0; j < static_cast<int64_t>(s2) * k2; ++j) {
      idx2[i * s2 * k2 + j] = i * s1 + p.object.idx2[j];
    }
    const int64_t m = p.queries.size();
    std::memcpy(qf, p.queries.features.data(), m * 9 * sizeof(float));
    for (int64_t j = 0; j < m; ++j) {
      qv[j] = i * vc + p.queries.voxel[j];
      qp[j] = i;
      lab[j] = j < static_cast<int64_t>(p.labels.size()) ? p.labels[j] : 0.0f;
    }
    qf += m * 9;
    qv += m;
    qp += m;
    lab += m;
    t.query_offsets.push_back(t.query_offsets.back() + m);
  }
  return t;
}

Tensor VoxelMax(const Tensor& features, const Tensor& voxel, int64_t num_voxels) {
  if (features.is_cpu() && features.scalar_type() == torch::kFloat) {
    return VoxelMaxFunction::apply(features, voxel, num_voxels);
  }
  const int64_t c = features.size(1);
  Tensor out = torch::zeros({num_voxels, c}, features.options());
  return out.scatter_reduce(0, voxel.unsqueeze(1).expand({features.size(0), c}), features, "amax",
                            /*include_self=*/true);
}

Tensor ApplyMlp(const nn::ModuleList& layers, Tensor x) {
  for (const auto& m : *layers) x = torch::relu(m->as<nn::Linear>()->forward(x));
  return x;
}

// ---- scene encoder ----------------------------------------------------------

SceneEncoderImpl::SceneEncoderImpl(const ModelConfig& config) : dims_(config.GridDims()) {
  mlp = register_module("mlp", MakeMlp(3, config.scene_point_mlp));
  const int in = config.scene_point_mlp.back();
  conv1 =
      register_module("conv1", nn::Conv3d(nn::Conv3dOptions(in, config.scene_conv1, 3).padding(1)));
  conv2 = register_module(
      "conv2", nn::Conv3d(nn::Conv3dOptions(config.scene_conv1, config.scene_conv2, 3).padding(1)));
  deconv = register_module(
      "deconv",
      nn::ConvTranspose3d(
          nn::ConvTranspose3dOptions(config.scene_conv2, config.scene_conv1, 2).stride(2)));
}

Tensor SceneEncoderImpl::forward(const Tensor& scene_rel, const Tensor& scene_voxel,
                                 int64_t batch_size) {
  const int64_t v = int64_t{dims_[0]} * dims_[1] * dims_[2];
  Tensor h, grid;
  if (sparse_point_backward && torch::GradMode::is_enabled() && scene_rel.is_cpu()) {
    grid = PointMaxWithSparseBackward(scene_rel, scene_voxel, batch_size * v);  // [B * V, C]
  } else {
    h = ApplyMlp(mlp, scene_rel);                     // [Ns, C]
    grid = VoxelMax(h, scene_voxel, batch_size * v);  // [B * V, C]
  }
  const int64_t c = grid.size(1);
  grid = grid.view({batch_size, dims_[0], dims_[1], dims_[2], c})
             .permute({0, 4, 1, 2, 3})
             .contiguous();                                            // [B, C, D0, D1, D2]
  Tensor a = torch::max_pool3d(torch::relu(conv1->forward(grid)), 2);  // [B, c1, D/2]
  Tensor b2 = torch::max_pool3d(torch::relu(conv2->forward(a)), 2);    // [B, c2, D/4]
  Tensor b = deconv->forward(b2);                                      // [B, c1, D/2]
  Tensor f = torch::cat({a, b}, 1);                                    // [B, 2 c1, D/2]
  if (keep_stages) {
    stages = {{"point_mlp", h}, {"voxel_grid", grid}, {"A", a}, {"conv2_pool", b2},
              {"B", b},         {"concat", f}};
  }
  const int64_t vc = f.size(2) * f.size(3) * f.size(4);
  return f.permute({0, 2, 3, 4, 1}).reshape({batch_size * vc, f.size(1)});
}

// Only the points that win a (voxel, channel) max receive gradient, about
// 15% of a 32k-point scene. So the point MLP runs once without autograd to
// find the winners, then again with autograd on the winning rows only, and
// the grid gathers from those rows: the same values (up to the rounding of
// the recomputation) and the same gradients at a fraction of the cost.
Tensor SceneEncoderImpl::PointMaxWithSparseBackward(const Tensor& scene_rel,
                                                    const Tensor& scene_voxel, int64_t num_voxels) {
  Tensor arg;
  {
    torch::NoGradGuard no_grad;
    arg = VoxelMaxArgmax(ApplyMlp(mlp, scene_rel), scene_voxel, num_voxels).second;
  }
  const int64_t n = scene_rel.size(0), c = arg.size(1);
  std::vector<int64_t> pos(n, -1);
  const int32_t* ap = arg.data_ptr<int32_t>();
  for (int64_t i = 0; i < num_voxels * c; ++i) {
    if (ap[i] >= 0) pos[ap[i]] = 0;
  }
  std::vector<int64_t> rows;
  for (int64_t i = 0; i < n; ++i) {
    if (pos[i] == 0) {
      pos[i] = static_cast<int64_t>(rows.size());
      rows.push_back(i);
    }
  }
  const int64_t k = static_cast<int64_t>(rows.size());
  Tensor flat = torch::empty({num_voxels * c}, torch::kInt64);
  int64_t* fp = flat.data_ptr<int64_t>();
  for (int64_t i = 0; i < num_voxels * c; ++i) {
    // Row k of the table is all zeros: the value of empty voxels.
    fp[i] = (ap[i] >= 0 ? pos[ap[i]] : k) * c + i % c;
  }
  const Tensor picked = torch::from_blob(rows.data(), {k}, torch::kInt64).clone();
  const Tensor h = ApplyMlp(mlp, scene_rel.index_select(0, picked));  // [k, C]
  const Tensor table = torch::cat({h, torch::zeros({1, c}, h.options())}, 0);
  return table.view({-1}).index_select(0, flat).view({num_voxels, c});
}

// ---- object encoder ---------------------------------------------------------

SetAbstractionImpl::SetAbstractionImpl(int in, const std::vector<int>& widths) {
  mlp = register_module("mlp", MakeMlp(in, widths));
}

ObjectEncoderImpl::ObjectEncoderImpl(const ModelConfig& config) {
  sa1 = register_module("sa1", SetAbstraction(3, config.sa1.mlp));
  sa2 = register_module("sa2", SetAbstraction(config.sa1.mlp.back() + 3, config.sa2.mlp));
  sa3 = register_module("sa3", SetAbstraction(config.sa2.mlp.back() + 3, config.sa3_mlp));
  fc = register_module("fc", MakeMlp(config.sa3_mlp.back(), config.object_fc));
}

Tensor ObjectEncoderImpl::forward(const BatchTensors& batch) {
  const int64_t b = batch.batch_size;
  // SA1: grouped relative coordinates -> MLP -> max over neighbours.
  Tensor h1 = std::get<0>(ApplyMlp(sa1->mlp, batch.obj_g1).max(2));  // [B, S1, C1]
  const int64_t s1 = h1.size(1), c1 = h1.size(2);
  const int64_t s2 = batch.obj_g2.size(1), k2 = batch.obj_g2.size(2);
  // SA2: [relative xyz, SA1 features of the neighbours].
  Tensor nb = h1.reshape({b * s1, c1}).index_select(0, batch.obj_idx2).view({b, s2, k2, c1});
  Tensor h2 = std::get<0>(ApplyMlp(sa2->mlp, torch::cat({batch.obj_g2, nb}, 3)).max(2));
  // SA3 (group-all): [SA2 centroid xyz, features] -> MLP -> max over centroids.
  Tensor h3 = std::get<0>(ApplyMlp(sa3->mlp, torch::cat({batch.obj_c2, h2}, 2)).max(1));
  Tensor f = ApplyMlp(fc, h3);  // [B, F]
  if (keep_stages) stages = {{"sa1", h1}, {"sa2", h2}, {"sa3", h3}, {"fc", f}};
  return f;
}

// ---- classifier -------------------------------------------------------------

ClassifierImpl::ClassifierImpl(const ModelConfig& config)
    : object_width_(config.ObjectFeatureWidth()), voxel_width_(config.SceneFeatureWidth()) {
  std::vector<int> widths = config.classifier;
  widths.push_back(1);
  fc = register_module("fc", MakeMlp(config.ClassifierInputWidth(), widths));
}

Tensor ClassifierImpl::Tail(Tensor h) {
  h = torch::relu(h);
  const int64_t n = static_cast<int64_t>(fc->size());
  for (int64_t i = 1; i < n; ++i) {
    h = fc[i]->as<nn::Linear>()->forward(h);
    if (i + 1 < n) h = torch::relu(h);
  }
  return h.squeeze(-1);
}

Tensor ClassifierImpl::PairTerm(const Tensor& object_features) {
  auto* first = fc[0]->as<nn::Linear>();
  const Tensor w_obj = first->weight.narrow(1, 0, object_width_);  // weight [H, obj + vox + 9]
  return torch::addmm(first->bias, object_features, w_obj.t());
}

Tensor ClassifierImpl::VoxelTerm(const Tensor& voxel_features) {
  const Tensor w_vox = fc[0]->as<nn::Linear>()->weight.narrow(1, object_width_, voxel_width_);
  return torch::mm(voxel_features, w_vox.t());
}

Tensor ClassifierImpl::LogitsFromTerms(Tensor h, const Tensor& query_features) {
  const Tensor w_pose = fc[0]->as<nn::Linear>()->weight.narrow(
      1, object_width_ + voxel_width_, ModelConfig::kPoseFeatureWidth);
  return Tail(torch::addmm(h, query_features, w_pose.t()));  // [Nq, H] -> [Nq]
}

Tensor ClassifierImpl::forward(const Tensor& object_features, const Tensor& voxel_features,
                               const Tensor& query_features, const Tensor& query_voxel,
                               const Tensor& query_pair) {
  Tensor h = PairTerm(object_features).index_select(0, query_pair) +
             VoxelTerm(voxel_features).index_select(0, query_voxel);
  return LogitsFromTerms(std::move(h), query_features);
}

Tensor ClassifierImpl::ForwardConcat(const Tensor& object_features, const Tensor& voxel_features,
                                     const Tensor& query_features, const Tensor& query_voxel,
                                     const Tensor& query_pair) {
  const Tensor x = torch::cat({object_features.index_select(0, query_pair),
                               voxel_features.index_select(0, query_voxel), query_features},
                              1);
  return Tail(fc[0]->as<nn::Linear>()->forward(x));
}

// ---- whole network ----------------------------------------------------------

SceneCollisionNetImpl::SceneCollisionNetImpl(const ModelConfig& config) {
  scene = register_module("scene", SceneEncoder(config));
  object = register_module("object", ObjectEncoder(config));
  classifier = register_module("classifier", Classifier(config));
  InitWeights();
}

// He (Kaiming) normal initialisation, zero biases. libtorch's default
// (uniform, variance 1 / (3 fan_in)) shrinks the signal about 6x in variance
// per ReLU layer; over the 8 layers between a scene point and the logit the
// network starts out constant and SGD barely moves it. The deconvolution
// (stride = kernel) feeds each output from one tap per input channel, so
// its fan-in is its input width. The logit layer has no ReLU after it.
void SceneCollisionNetImpl::InitWeights() {
  torch::NoGradGuard no_grad;
  auto he = [](Tensor& w, int64_t fan_in, double gain2) {
    w.normal_(0.0, std::sqrt(gain2 / static_cast<double>(fan_in)));
  };
  for (auto& m : modules(/*include_self=*/false)) {
    if (auto* l = m->as<nn::Linear>()) {
      he(l->weight, l->weight.size(1), 2.0);
      l->bias.zero_();
    } else if (auto* c = m->as<nn::Conv3d>()) {
      he(c->weight, c->weight[0].numel(), 2.0);
      c->bias.zero_();
    }
  }
  he(scene->deconv->weight, scene->deconv->weight.size(0), 2.0);
  scene->deconv->bias.zero_();
  auto* last = classifier->fc[classifier->fc->size() - 1]->as<nn::Linear>();
  he(last->weight, last->weight.size(1), 1.0);
  // Coordinates enter in metres (a few centimetres of spread); the columns
  // that read them start scaled up so that the first activations are of
  // unit order, as if the inputs were normalised. Same function class and
  // file format, only a different starting point.
  auto scale_columns = [](nn::ModuleList& mlp, int64_t first, int64_t count) {
    mlp[0]->as<nn::Linear>()->weight.narrow(1, first, count).mul_(kCoordinateInitScale);
  };
  scale_columns(scene->mlp, 0, 3);
  scale_columns(object->sa1->mlp, 0, 3);
  scale_columns(object->sa2->mlp, 0, 3);
  scale_columns(object->sa3->mlp, 0, 3);
  const int64_t pose_col =
      classifier->fc[0]->as<nn::Linear>()->weight.size(1) - ModelConfig::kPoseFeatureWidth;
  scale_columns(classifier->fc, pose_col, 3);
}

Tensor SceneCollisionNetImpl::forward(const BatchTensors& batch) {
  const Tensor vox = scene->forward(batch.scene_rel, batch.scene_voxel, batch.batch_size);
  const Tensor obj = object->forward(batch);
  return classifier->forward(obj, vox, batch.query_features, batch.query_voxel, batch.query_pair);
}

std::vector<std::pair<std::string, Tensor>> OrderedParameters(const ModelConfig& config,
                                                              SceneCollisionNet& net) {
  const auto named = net->named_parameters(/*recurse=*/true);
  std::vector<std::pair<std::string, Tensor>> out;
  const auto specs = ExpectedTensors(config);
  SCN_CHECK(specs.size() == named.size());
  for (const auto& spec : specs) {
    const Tensor* t = named.find(spec.name);
    if (t == nullptr) {
      std::fprintf(stderr, "missing parameter %s\n", spec.name.c_str());
      SCN_CHECK(t != nullptr);
    }
    SCN_CHECK(t->sizes().vec() == spec.shape);
    out.emplace_back(spec.name, *t);
  }
  return out;
}

absl::Status ImportParameters(const ModelFile& file, const std::string& prefix,
                              const std::vector<std::pair<std::string, Tensor>>& params) {
  torch::NoGradGuard no_grad;
  for (const auto& [name, param] : params) {
    const NamedTensor* t = file.Find(prefix + name);
    if (t == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("missing tensor '", prefix + name, "'"));
    }
    if (t->shape != param.sizes().vec()) {
      return absl::InvalidArgumentError(
          absl::StrCat("tensor '", prefix + name, "' shape mismatch"));
    }
    Tensor src = torch::from_blob(const_cast<float*>(t->data.data()), t->shape, torch::kFloat);
    param.copy_(src);
  }
  return absl::OkStatus();
}

void ExportParameters(const std::vector<std::pair<std::string, Tensor>>& params,
                      const std::string& prefix, ModelFile* file) {
  for (const auto& [name, param] : params) {
    NamedTensor t;
    t.name = prefix + name;
    t.shape = param.sizes().vec();
    const Tensor cpu = param.detach().to(torch::kCPU, torch::kFloat).contiguous();
    t.data.resize(cpu.numel());
    std::memcpy(t.data.data(), cpu.data_ptr<float>(), t.data.size() * sizeof(float));
    file->tensors.push_back(std::move(t));
  }
}

absl::StatusOr<torch::Device> ParseDevice(const std::string& device) {
  try {
    torch::Device d(device);
    if (d.is_cuda() && !torch::cuda::is_available()) {
      return absl::FailedPreconditionError(
          "--device cuda requested but this libtorch has no usable CUDA device");
    }
    if (!d.is_cpu() && !d.is_cuda()) {
      return absl::InvalidArgumentError(absl::StrCat("unsupported device '", device, "'"));
    }
    return d;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("bad device '", device, "': ", e.what()));
  }
}

}  // namespace internal

// ---- CollisionNet -------------------------------------------------------------

void SetModelThreads(int threads) { at::set_num_threads(std::max(1, threads)); }

CollisionNet::CollisionNet(std::unique_ptr<internal::NetState> state) : state_(std::move(state)) {}
CollisionNet::~CollisionNet() = default;

absl::StatusOr<std::unique_ptr<CollisionNet>> CollisionNet::Create(const ModelConfig& config,
                                                                   uint64_t seed,
                                                                   const std::string& device) {
  SCN_RETURN_IF_ERROR(ValidateModelConfig(config));
  SCN_ASSIGN_OR_RETURN(const torch::Device dev, internal::ParseDevice(device));
  internal::InstallCachingCpuAllocator();
  auto state = std::make_unique<internal::NetState>();
  state->config = config;
  state->device = dev;
  try {
    torch::manual_seed(seed);
    state->net = internal::SceneCollisionNet(config);
    state->net->to(dev);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("building the network failed: ", e.what()));
  }
  return std::unique_ptr<CollisionNet>(new CollisionNet(std::move(state)));
}

absl::StatusOr<std::unique_ptr<CollisionNet>> CollisionNet::FromLoaded(const LoadedModel& model,
                                                                       const std::string& device) {
  SCN_ASSIGN_OR_RETURN(auto net, Create(model.config, 0, "cpu"));
  const auto params = internal::OrderedParameters(net->state_->config, net->state_->net);
  SCN_RETURN_IF_ERROR(internal::ImportParameters(model.file, "", params));
  SCN_ASSIGN_OR_RETURN(const torch::Device dev, internal::ParseDevice(device));
  net->state_->device = dev;
  net->state_->net->to(dev);
  net->state_->net->eval();
  return net;
}

absl::StatusOr<std::unique_ptr<CollisionNet>> CollisionNet::Load(const std::string& path,
                                                                 const std::string& device) {
  SCN_ASSIGN_OR_RETURN(const LoadedModel model, LoadModel(path));
  return FromLoaded(model, device);
}

absl::Status CollisionNet::Predict(const PointCloud& scene_M, const PointCloud& object_Q,
                                   const PoseArray& poses_MQ, float* probability,
                                   uint8_t* in_volume) const {
  const ModelConfig& config = state_->config;
  internal::NetState& st = *state_;
  PreparedPair p;
  p.scene = PrepareScene(config, scene_M);
  SCN_ASSIGN_OR_RETURN(p.object, PrepareObject(config, object_Q));
  p.queries = PrepareQueries(config, poses_MQ);
  const int64_t n = poses_MQ.rows();
  for (int64_t i = 0; i < n; ++i) {
    in_volume[i] = p.queries.in_volume[i];
    probability[i] = std::numeric_limits<float>::quiet_NaN();
  }
  if (p.queries.size() == 0) return absl::OkStatus();
  try {
    torch::NoGradGuard no_grad;
    const internal::BatchTensors batch = internal::Collate(config, {&p}).To(st.device);
    const torch::Tensor prob = torch::sigmoid(st.net->forward(batch)).to(torch::kCPU).contiguous();
    const float* pp = prob.data_ptr<float>();
    for (int64_t j = 0; j < p.queries.size(); ++j) probability[p.queries.index[j]] = pp[j];
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("network forward failed: ", e.what()));
  }
  return absl::OkStatus();
}

ModelFile CollisionNet::Export(const std::string& training_json) const {
  ModelFile file;
  file.metadata_json = BuildModelMetadata(state_->config, training_json);
  internal::ExportParameters(internal::OrderedParameters(state_->config, state_->net), "", &file);
  return file;
}

absl::Status CollisionNet::Save(const std::string& path, const std::string& training_json) const {
  return WriteModelFile(path, Export(training_json));
}

const ModelConfig& CollisionNet::config() const { return state_->config; }
std::string CollisionNet::device() const { return state_->device.str(); }
int64_t CollisionNet::num_parameters() const { return NumParameters(state_->config); }

}  // namespace scn
