#include "core/world/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace scn {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::shared_ptr<PairGenerator> SmallGenerator(uint64_t seed, bool meshes = false) {
  auto source = ObjectSource::Create(ObjectSourceOptions());
  EXPECT_TRUE(source.ok());
  PairOptions opt;
  opt.queries.num_trajectories = 4;
  opt.scene.min_objects = 3;
  opt.scene.max_objects = 5;
  opt.scene_points = 2048;
  opt.keep_scene_meshes = meshes;
  return std::make_shared<PairGenerator>(*source, opt, seed);
}

TEST(DatasetTest, PairRoundTrip) {
  auto gen = SmallGenerator(9, /*meshes=*/true);
  auto g = gen->Generate(0);
  ASSERT_TRUE(g.ok());
  const PairSample& p = g->sample;
  auto back = DecodePair(EncodePair(p), "test");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->pair_index, p.pair_index);
  EXPECT_EQ(back->seed, p.seed);
  EXPECT_EQ(back->object_name, p.object_name);
  EXPECT_EQ(back->object_category, p.object_category);
  EXPECT_EQ(back->labels, p.labels);
  EXPECT_TRUE(back->poses == p.poses);
  EXPECT_EQ(back->scene_meshes_M.size(), p.scene_meshes_M.size());
  EXPECT_TRUE(back->X_MC.isApprox(p.X_MC));
  // Clouds are quantised: within half a step of a 1.6 m range over 16 bits.
  EXPECT_LT((back->scene_cloud_M - p.scene_cloud_M).cwiseAbs().maxCoeff(), 2e-5f);
  EXPECT_LT((back->object_cloud_Q - p.object_cloud_Q).cwiseAbs().maxCoeff(), 2e-5f);
  EXPECT_LT((back->object_mesh_Q.vertices - p.object_mesh_Q.vertices).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(back->object_mesh_Q.faces == p.object_mesh_Q.faces);
}

TEST(DatasetTest, TruncatedRecordIsRejected) {
  auto gen = SmallGenerator(9);
  const std::string rec = EncodePair(gen->Generate(1)->sample);
  for (size_t cut : {size_t(0), size_t(3), rec.size() / 2, rec.size() - 1}) {
    auto r = DecodePair(rec.substr(0, cut), "cut");
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << cut;
  }
}

TEST(DatasetTest, SameSeedGivesByteIdenticalShardsAndResume) {
  const fs::path root = fs::path(::testing::TempDir()) / "scn_dataset_test";
  fs::remove_all(root);
  auto gen = SmallGenerator(77);
  GenerateOptions o;
  o.num_pairs = 6;
  o.pairs_per_shard = 4;
  o.progress = false;
  o.out_dir = (root / "a").string();
  o.threads = 1;
  ASSERT_TRUE(GenerateDataset(*gen, o, "{}").ok());
  o.out_dir = (root / "b").string();
  o.threads = 3;  // thread count must not change the bytes
  ASSERT_TRUE(GenerateDataset(*gen, o, "{}").ok());
  for (const char* f : {"shard-00000.scnd", "shard-00001.scnd", "dataset.json"}) {
    const std::string a = Slurp((root / "a" / f).string()), b = Slurp((root / "b" / f).string());
    ASSERT_FALSE(a.empty()) << f;
    EXPECT_EQ(a, b) << f;
  }
  // Resume: delete one shard, regenerate, same bytes again.
  const std::string before = Slurp((root / "a" / "shard-00001.scnd").string());
  fs::remove(root / "a" / "shard-00001.scnd");
  o.out_dir = (root / "a").string();
  ASSERT_TRUE(GenerateDataset(*gen, o, "{}").ok());
  EXPECT_EQ(Slurp((root / "a" / "shard-00001.scnd").string()), before);
  // Other parameters in the same directory are refused.
  o.seed = 78;
  EXPECT_EQ(GenerateDataset(*gen, o, "{}").code(), absl::StatusCode::kFailedPrecondition);

  // Reading back in order.
  auto src = OpenDataset((root / "a").string());
  ASSERT_TRUE(src.ok()) << src.status();
  EXPECT_EQ((*src)->size(), 6);
  for (uint64_t i = 0; i < 6; ++i) {
    auto p = (*src)->Next();
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->pair_index, i);
    EXPECT_EQ(p->labels, gen->Generate(i)->sample.labels);
  }
  EXPECT_EQ((*src)->Next().status().code(), absl::StatusCode::kOutOfRange);
  ASSERT_TRUE((*src)->Rewind().ok());
  EXPECT_EQ((*src)->Next()->pair_index, 0u);
}

TEST(DatasetTest, CorruptShardsGiveClearErrors) {
  const fs::path root = fs::path(::testing::TempDir()) / "scn_dataset_corrupt";
  fs::remove_all(root);
  fs::create_directories(root);
  auto gen = SmallGenerator(5);
  ShardWriter w((root / "s.scnd").string());
  w.Add(gen->Generate(0)->sample);
  ASSERT_TRUE(w.Close().ok());
  const std::string good = Slurp((root / "s.scnd").string());
  auto write = [&](const std::string& name, const std::string& data) {
    std::ofstream((root / name).string(), std::ios::binary) << data;
    return (root / name).string();
  };
  auto truncated = ShardReader::Open(write("t.scnd", good.substr(0, good.size() - 5)));
  EXPECT_EQ(truncated.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(truncated.status().message().find("t.scnd"), std::string::npos);
  // A scan counts pairs from headers and footers: it finds the good shard's
  // pair and names the truncated one.
  auto one = ScanDataset((root / "s.scnd").string());
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_EQ(one->num_pairs, 1);
  auto scan = ScanDataset(root.string());
  EXPECT_EQ(scan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(scan.status().message().find("t.scnd"), std::string::npos) << scan.status();
  fs::remove(root / "t.scnd");
  auto good_dir = ScanDataset(root.string());
  ASSERT_TRUE(good_dir.ok()) << good_dir.status();
  EXPECT_EQ(good_dir->num_pairs, 1);
  EXPECT_EQ(good_dir->shard_sizes, std::vector<size_t>{1});
  EXPECT_EQ(ShardReader::Open(write("g.scnd", "garbage")).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ShardReader::Open((root / "missing.scnd").string()).status().code(),
            absl::StatusCode::kNotFound);
  std::string flipped = good;
  flipped[40] ^= 0x5a;  // inside the compressed record: checksum catches it
  auto r = ShardReader::Open(write("f.scnd", flipped));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->Read(0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*r)->Read(5).status().code(), absl::StatusCode::kOutOfRange);
}

}  // namespace
}  // namespace scn
