#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/training/collision_net.h"
#include "core/training/net_torch.h"
#include "core/world/synthetic.h"
#include "tests/model/test_util.h"

namespace scn {
namespace {

using internal::BatchTensors;
using torch::Tensor;

std::vector<int64_t> Shape(const Tensor& t) { return t.sizes().vec(); }

const Tensor& Stage(const std::vector<std::pair<std::string, Tensor>>& stages,
                    const std::string& name) {
  for (const auto& [n, t] : stages) {
    if (n == name) return t;
  }
  ADD_FAILURE() << "no stage " << name;
  static Tensor none;
  return none;
}

TEST(NetTest, PaperShapesAtEveryStage) {
  SetModelThreads(2);
  const ModelConfig config = *ModelConfigPreset("paper");
  torch::manual_seed(0);
  internal::SceneCollisionNet net(config);
  net->scene->keep_stages = true;
  net->object->keep_stages = true;
  SyntheticPairOptions so;
  so.queries = 300;
  std::vector<PreparedPair> pairs;
  for (uint64_t s : {1, 2}) pairs.push_back(*PreparePair(config, MakeSyntheticPair(s, so)));
  const BatchTensors b = internal::Collate(config, {&pairs[0], &pairs[1]});
  const int64_t ns = pairs[0].scene.size() + pairs[1].scene.size();
  const int64_t nq = pairs[0].queries.size() + pairs[1].queries.size();
  EXPECT_EQ(Shape(b.scene_rel), (std::vector<int64_t>{ns, 3}));
  EXPECT_EQ(Shape(b.obj_g1), (std::vector<int64_t>{2, 256, 64, 3}));
  EXPECT_EQ(Shape(b.obj_g2), (std::vector<int64_t>{2, 64, 128, 3}));
  EXPECT_EQ(Shape(b.query_features), (std::vector<int64_t>{nq, 9}));
  EXPECT_EQ(b.query_offsets, (std::vector<int64_t>{0, pairs[0].queries.size(), nq}));

  torch::NoGradGuard no_grad;
  const Tensor vox = net->scene->forward(b.scene_rel, b.scene_voxel, 2);
  const auto& st = net->scene->stages;
  EXPECT_EQ(Shape(Stage(st, "point_mlp")), (std::vector<int64_t>{ns, 256}));
  EXPECT_EQ(Shape(Stage(st, "voxel_grid")), (std::vector<int64_t>{2, 256, 8, 16, 4}));
  EXPECT_EQ(Shape(Stage(st, "A")), (std::vector<int64_t>{2, 512, 4, 8, 2}));
  EXPECT_EQ(Shape(Stage(st, "conv2_pool")), (std::vector<int64_t>{2, 1024, 2, 4, 1}));
  EXPECT_EQ(Shape(Stage(st, "B")), (std::vector<int64_t>{2, 512, 4, 8, 2}));
  EXPECT_EQ(Shape(Stage(st, "concat")), (std::vector<int64_t>{2, 1024, 4, 8, 2}));
  EXPECT_EQ(Shape(vox), (std::vector<int64_t>{2 * 64, 1024}));
  // Coarse voxel j of pair 1 is row 64 + j, x-major: (j0, j1, j2) -> (j0 * 8 + j1) * 2 + j2.
  const Tensor concat = Stage(st, "concat");
  EXPECT_TRUE(torch::equal(vox[64 + (3 * 8 + 5) * 2 + 1],
                           concat.index({1, torch::indexing::Slice(), 3, 5, 1})));

  const Tensor obj = net->object->forward(b);
  const auto& os = net->object->stages;
  EXPECT_EQ(Shape(Stage(os, "sa1")), (std::vector<int64_t>{2, 256, 128}));
  EXPECT_EQ(Shape(Stage(os, "sa2")), (std::vector<int64_t>{2, 64, 256}));
  EXPECT_EQ(Shape(Stage(os, "sa3")), (std::vector<int64_t>{2, 512}));
  EXPECT_EQ(Shape(obj), (std::vector<int64_t>{2, 1024}));
  const Tensor logits = net->forward(b);
  EXPECT_EQ(Shape(logits), (std::vector<int64_t>{nq}));
  EXPECT_TRUE(torch::isfinite(logits).all().item<bool>());
  // Empty voxels of the grid are exactly zero, occupied ones not all zero.
  const Tensor grid = Stage(st, "voxel_grid");
  EXPECT_GT(grid.abs().sum().item<double>(), 0.0);
}

TEST(NetTest, FactorizedFirstLayerEqualsConcatenation) {
  // In double precision: both paths are the same algebra, but in float32 a
  // ReLU whose input lies within rounding of 0 can switch between them and
  // move a weight gradient by far more than the tolerance (CPU-dependent).
  const caffe2::TypeMeta previous = c10::get_default_dtype();
  c10::set_default_dtype(caffe2::TypeMeta::Make<double>());
  struct Restore {
    caffe2::TypeMeta dtype;
    ~Restore() { c10::set_default_dtype(dtype); }
  } restore{previous};
  const ModelConfig config = *ModelConfigPreset("paper");
  torch::manual_seed(3);
  internal::Classifier cls(config);
  const int64_t b = 3, nq = 700;
  const Tensor obj = torch::randn({b, 1024});
  const Tensor vox = torch::relu(torch::randn({b * 64, 1024}));
  const Tensor qf = torch::randn({nq, 9}) * 0.2;
  const Tensor qv = torch::randint(0, b * 64, {nq}, torch::kInt64);
  const Tensor qp = torch::randint(0, b, {nq}, torch::kInt64);
  // Through the module (factorised) and by hand with one Linear(2057 -> 1024).
  auto* first = cls->fc[0]->as<torch::nn::Linear>();
  ASSERT_EQ(Shape(first->weight), (std::vector<int64_t>{1024, 2057}));
  const Tensor x = torch::cat({obj.index_select(0, qp), vox.index_select(0, qv), qf}, 1);
  torch::nn::Linear plain(2057, 1024);
  {
    torch::NoGradGuard no_grad;
    plain->weight.copy_(first->weight);
    plain->bias.copy_(first->bias);
  }
  const Tensor h_plain = plain->forward(x);
  const Tensor w = first->weight;
  const Tensor h_fact =
      (torch::addmm(first->bias, obj, w.narrow(1, 0, 1024).t())).index_select(0, qp) +
      torch::mm(vox, w.narrow(1, 1024, 1024).t()).index_select(0, qv) +
      torch::mm(qf, w.narrow(1, 2048, 9).t());
  EXPECT_LT((h_fact - h_plain).abs().max().item<double>(), 1e-5);

  const Tensor a = cls->forward(obj, vox, qf, qv, qp);
  const Tensor c = cls->ForwardConcat(obj, vox, qf, qv, qp);
  EXPECT_EQ(Shape(a), (std::vector<int64_t>{nq}));
  EXPECT_LT((a - c).abs().max().item<double>(), 1e-5);
  // Same gradients for the first layer's weights.
  a.sum().backward();
  const Tensor g_fact = first->weight.grad().clone();
  first->weight.mutable_grad().zero_();
  cls->ForwardConcat(obj, vox, qf, qv, qp).sum().backward();
  const Tensor g_cat = first->weight.grad();
  EXPECT_LT((g_fact - g_cat).abs().max().item<double>(),
            1e-5 * std::max(1.0, g_cat.abs().max().item<double>()));
}

TEST(NetTest, VoxelMaxMatchesScatterReduce) {
  torch::manual_seed(5);
  const int64_t n = 2000, c = 37, v = 60;
  const Tensor x = (torch::rand({n, c}) + 0.01).requires_grad_(true);
  Tensor ids = torch::randint(0, v - 5, {n}, torch::kInt64);  // voxels 55..59 empty
  const Tensor mine = internal::VoxelMax(x, ids, v);
  const Tensor ref_in = x.detach().clone().requires_grad_(true);
  const Tensor ref =
      torch::zeros({v, c}).scatter_reduce(0, ids.unsqueeze(1).expand({n, c}), ref_in, "amax", true);
  EXPECT_TRUE(torch::equal(mine, ref));
  EXPECT_EQ(mine.slice(0, 55).abs().sum().item<double>(), 0.0);
  const Tensor g = torch::randn({v, c});
  (mine * g).sum().backward();
  (ref * g).sum().backward();
  EXPECT_LT((x.grad() - ref_in.grad()).abs().max().item<double>(), 1e-6);
}

TEST(NetTest, SparsePointBackwardMatchesFullGraph) {
  SetModelThreads(2);
  const ModelConfig config = testing::TinyConfig();
  SyntheticPairOptions so;
  so.scene_points = 5000;
  std::vector<PreparedPair> pairs;
  for (uint64_t s : {7, 8}) pairs.push_back(*PreparePair(config, MakeSyntheticPair(s, so)));
  const BatchTensors b = internal::Collate(config, {&pairs[0], &pairs[1]});
  torch::manual_seed(9);
  internal::SceneEncoder enc(config);
  const Tensor w = torch::randn({2 * config.NumCoarseVoxels(), config.SceneFeatureWidth()});
  std::vector<Tensor> grads[2];
  Tensor out[2];
  for (int sparse = 0; sparse < 2; ++sparse) {
    enc->sparse_point_backward = sparse == 1;
    enc->zero_grad();
    out[sparse] = enc->forward(b.scene_rel, b.scene_voxel, 2);
    (out[sparse] * w).sum().backward();
    for (const auto& p : enc->parameters()) grads[sparse].push_back(p.grad().clone());
  }
  EXPECT_LT((out[0] - out[1]).abs().max().item<double>(), 1e-5);
  ASSERT_EQ(grads[0].size(), grads[1].size());
  for (size_t i = 0; i < grads[0].size(); ++i) {
    const double scale = std::max(1.0, grads[0][i].abs().max().item<double>());
    EXPECT_LT((grads[0][i] - grads[1][i]).abs().max().item<double>(), 1e-4 * scale) << i;
  }
}

TEST(NetTest, SaveLoadRoundTripIsBitIdentical) {
  SetModelThreads(2);
  const ModelConfig config = testing::TinyConfig();
  auto net = CollisionNet::Create(config, 11);
  ASSERT_TRUE(net.ok()) << net.status();
  SyntheticPairOptions so;
  so.scene_points = 6000;
  so.queries = 500;
  const PairSample p = MakeSyntheticPair(21, so);
  const int64_t n = p.poses.rows();
  std::vector<float> prob(n), prob2(n);
  std::vector<uint8_t> in(n), in2(n);
  ASSERT_TRUE(
      (*net)->Predict(p.scene_cloud_M, p.object_cloud_Q, p.poses, prob.data(), in.data()).ok());
  const std::string path =
      (std::filesystem::temp_directory_path() / "scn_net_test_round_trip.scnmodel").string();
  ASSERT_TRUE((*net)->Save(path, "{\"note\": \"test\"}").ok());
  auto loaded = CollisionNet::Load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_TRUE((*loaded)
                  ->Predict(p.scene_cloud_M, p.object_cloud_Q, p.poses, prob2.data(), in2.data())
                  .ok());
  EXPECT_EQ(in, in2);
  EXPECT_EQ(0, std::memcmp(prob.data(), prob2.data(), n * sizeof(float)));
  int64_t inside = 0;
  for (int64_t i = 0; i < n; ++i) {
    if (in[i]) {
      ++inside;
      EXPECT_GE(prob[i], 0.0f);
      EXPECT_LE(prob[i], 1.0f);
    } else {
      EXPECT_TRUE(std::isnan(prob[i]));
    }
  }
  EXPECT_GT(inside, n / 2);
  EXPECT_LT(inside, n);
  // The export carries the provenance and the config.
  const ModelFile f = (*loaded)->Export("{\"x\": 1}");
  EXPECT_NE(f.metadata_json.find("\"training\""), std::string::npos);
  EXPECT_NE(f.metadata_json.find("\"default_threshold\""), std::string::npos);
  // Loading errors come through as they are.
  EXPECT_TRUE(absl::IsNotFound(CollisionNet::Load(path + ".missing").status()));
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
  EXPECT_TRUE(absl::IsInvalidArgument(CollisionNet::Load(path).status()));
}

TEST(NetTest, ParametersFollowTheSpecAndDevicesAreChecked) {
  for (const char* name : {"paper", "compact"}) {
    const ModelConfig config = *ModelConfigPreset(name);
    internal::SceneCollisionNet net(config);
    const auto params = internal::OrderedParameters(config, net);
    int64_t count = 0;
    for (const auto& [n, t] : params) count += t.numel();
    EXPECT_EQ(count, NumParameters(config)) << name;
  }
  EXPECT_GT(NumParameters(*ModelConfigPreset("paper")), 20'000'000);
  EXPECT_TRUE(internal::ParseDevice("cpu").ok());
  EXPECT_TRUE(absl::IsInvalidArgument(internal::ParseDevice("toaster").status()));
  if (!torch::cuda::is_available()) {
    EXPECT_TRUE(absl::IsFailedPrecondition(internal::ParseDevice("cuda").status()));
    EXPECT_TRUE(absl::IsFailedPrecondition(
        CollisionNet::Create(testing::TinyConfig(), 1, "cuda").status()));
  }
  auto bad = testing::TinyConfig();
  bad.voxel_size.x() = 0.3;
  EXPECT_TRUE(absl::IsInvalidArgument(CollisionNet::Create(bad, 1).status()));
}

}  // namespace
}  // namespace scn
