#include "core/model/model_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/model/test_util.h"

namespace scn {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("scn_model_file_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), bytes.size());
}

TEST(Crc32Test, KnownValues) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  // Chaining equals one pass.
  const std::string s = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32(s.data(), s.size()), 0x414FA339u);
  EXPECT_EQ(Crc32(s.data() + 10, s.size() - 10, Crc32(s.data(), 10)), 0x414FA339u);
}

TEST(ModelConfigTest, PresetsValidateAndRoundTripThroughJson) {
  for (const auto& name : ModelConfigPresetNames()) {
    auto c = ModelConfigPreset(name);
    ASSERT_TRUE(c.ok()) << name;
    EXPECT_TRUE(ValidateModelConfig(*c).ok());
    auto back = ModelConfigFromJson(ModelConfigToJson(*c));
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(ModelConfigToJson(*back), ModelConfigToJson(*c));
  }
  EXPECT_TRUE(absl::IsNotFound(ModelConfigPreset("huge").status()));
  const ModelConfig paper = *ModelConfigPreset("paper");
  EXPECT_EQ(paper.GridDims(), (std::array<int, 3>{8, 16, 4}));
  EXPECT_EQ(paper.NumCoarseVoxels(), 64);
  EXPECT_EQ(paper.ClassifierInputWidth(), 2057);
}

// A config without a planner threshold writes none (older files keep their
// bytes) and reads back 0; one with it round-trips; outside [0, 1) fails.
TEST(ModelConfigTest, PlannerThresholdIsOptional) {
  ModelConfig c = *ModelConfigPreset("compact");
  EXPECT_EQ(ModelConfigToJson(c).find("planner_threshold"), std::string::npos);
  EXPECT_DOUBLE_EQ(ModelConfigFromJson(ModelConfigToJson(c))->planner_threshold, 0);
  c.planner_threshold = 0.45;
  auto back = ModelConfigFromJson(ModelConfigToJson(c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_DOUBLE_EQ(back->planner_threshold, 0.45);
  for (double bad : {-0.2, 1.0, std::nan("")}) {
    c.planner_threshold = bad;
    EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c))) << bad;
  }
}

// Per-question planner points: written only when set, read back, an
// unknown question or a value outside [0, 1) refused.
TEST(ModelConfigTest, PlannerQuestionThresholdsAreOptional) {
  ModelConfig c = *ModelConfigPreset("compact");
  EXPECT_EQ(ModelConfigToJson(c).find("planner_thresholds"), std::string::npos);
  c.planner_gripper_threshold = 0.6;
  c.planner_mppi_threshold = 0.35;
  auto back = ModelConfigFromJson(ModelConfigToJson(c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_DOUBLE_EQ(back->planner_gripper_threshold, 0.6);
  EXPECT_DOUBLE_EQ(back->planner_configuration_threshold, 0);
  EXPECT_DOUBLE_EQ(back->planner_mppi_threshold, 0.35);
  std::string json = ModelConfigToJson(c);
  const size_t at = json.find("\"gripper_pose\"");
  ASSERT_NE(at, std::string::npos);
  json.replace(at, 14, "\"gripper_posе\"");  // a Cyrillic e: an unknown key
  EXPECT_TRUE(absl::IsInvalidArgument(ModelConfigFromJson(json).status()));
  c.planner_configuration_threshold = 1.0;
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c)));
}

TEST(ModelConfigTest, RejectsInconsistentConfigs) {
  ModelConfig c;
  c.voxel_size.x() = 0.3;  // 1.0 m is not a whole number of 0.3 m voxels
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c)));
  c = ModelConfig();
  c.voxel_size.z() = 0.18;  // 2 cells: not divisible by 4
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c)));
  c = ModelConfig();
  c.sa2.centroids = 512;  // more than SA1
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c)));
  c = ModelConfig();
  c.classifier = {};
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelConfig(c)));
  EXPECT_TRUE(absl::IsInvalidArgument(ModelConfigFromJson("{\"name\": 3}").status()));
  EXPECT_TRUE(absl::IsInvalidArgument(ModelConfigFromJson("not json").status()));
}

TEST(ModelFileTest, RoundTripIsExact) {
  const ModelConfig config = testing::TinyConfig();
  const ModelFile file = RandomModelFile(config, 7);
  const std::string path = TempPath("round_trip.scnmodel");
  ASSERT_TRUE(WriteModelFile(path, file).ok());
  auto back = ReadModelFile(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->metadata_json, file.metadata_json);
  ASSERT_EQ(back->tensors.size(), file.tensors.size());
  for (size_t i = 0; i < file.tensors.size(); ++i) {
    EXPECT_EQ(back->tensors[i].name, file.tensors[i].name);
    EXPECT_EQ(back->tensors[i].shape, file.tensors[i].shape);
    EXPECT_EQ(0, std::memcmp(back->tensors[i].data.data(), file.tensors[i].data.data(),
                             file.tensors[i].data.size() * sizeof(float)));
  }
  auto loaded = LoadModel(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(ModelConfigToJson(loaded->config), ModelConfigToJson(config));
  // Data blobs are 64-byte aligned in the file.
  const std::string bytes = SerializeModelFile(file);
  EXPECT_EQ(bytes.size() % 64, 8u);  // aligned data end + 8-byte end marker
  EXPECT_EQ(bytes.substr(0, 8), "SCNMODEL");
  EXPECT_EQ(bytes.substr(bytes.size() - 8), "SCNMEND1");
}

TEST(Float16Test, ConversionRoundsToNearestEven) {
  EXPECT_EQ(FloatToHalf(1.0f), 0x3C00);
  EXPECT_EQ(FloatToHalf(-2.0f), 0xC000);
  EXPECT_EQ(FloatToHalf(0.0f), 0x0000);
  EXPECT_EQ(FloatToHalf(-0.0f), 0x8000);
  EXPECT_EQ(FloatToHalf(0.1f), 0x2E66);
  EXPECT_EQ(FloatToHalf(65504.0f), 0x7BFF);
  EXPECT_EQ(FloatToHalf(65519.0f), 0x7BFF);
  EXPECT_EQ(FloatToHalf(65520.0f), 0x7C00);  // halfway to 65536: rounds to infinity
  EXPECT_EQ(FloatToHalf(std::ldexp(1.0f, -24)), 0x0001);  // least subnormal
  EXPECT_EQ(FloatToHalf(std::ldexp(1.0f, -25)), 0x0000);  // halfway to 0: even
  EXPECT_EQ(FloatToHalf(std::ldexp(3.0f, -25)), 0x0002);  // 1.5 ulp: even (2)
  EXPECT_EQ(FloatToHalf(1.0f + std::ldexp(1.0f, -11)), 0x3C00);      // tie: even
  EXPECT_EQ(FloatToHalf(1.0f + std::ldexp(3.0f, -11)), 0x3C02);      // tie: even
  EXPECT_EQ(FloatToHalf(std::ldexp(1023.0f, -24) + std::ldexp(1.0f, -25)), 0x0400);  // to normal
  // Every finite half survives float and back.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7C00u) == 0x7C00u) continue;
    ASSERT_EQ(FloatToHalf(HalfToFloat(static_cast<uint16_t>(h))), h) << h;
  }
  EXPECT_TRUE(std::isinf(HalfToFloat(0x7C00)));
  EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(std::nanf("")))));
}

TEST(ModelFileTest, Float16StorageHalvesTheWeightsAndReadsBackRounded) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 8);
  const std::string f32 = TempPath("f32.scnmodel"), f16 = TempPath("f16.scnmodel");
  ASSERT_TRUE(WriteModelFile(f32, file).ok());
  file.storage = TensorStorage::kFloat16;
  ASSERT_TRUE(WriteModelFile(f16, file).ok());
  auto a = ReadModelFile(f32);
  auto b = ReadModelFile(f16);
  ASSERT_TRUE(a.ok() && b.ok()) << b.status();
  EXPECT_EQ(a->storage, TensorStorage::kFloat32);
  EXPECT_EQ(b->storage, TensorStorage::kFloat16);
  size_t values = 0;
  for (size_t i = 0; i < file.tensors.size(); ++i) {
    const auto& src = file.tensors[i].data;
    values += src.size();
    ASSERT_EQ(b->tensors[i].data.size(), src.size());
    for (size_t k = 0; k < src.size(); ++k) {
      EXPECT_EQ(b->tensors[i].data[k], HalfToFloat(FloatToHalf(src[k])));
      EXPECT_NEAR(b->tensors[i].data[k], src[k], std::abs(src[k]) * 0x1p-11 + 0x1p-25);
    }
  }
  // Weights take two bytes each instead of four (directory and padding aside).
  const double saved = double(fs::file_size(f32)) - double(fs::file_size(f16));
  EXPECT_GT(saved, 1.9 * values);
  EXPECT_TRUE(LoadModel(f16).ok());
  // A rewrite of a float16 file stays float16 and is byte-identical.
  EXPECT_EQ(SerializeModelFile(*b), SerializeModelFile(file));
  // Values beyond the float16 range are refused, not turned into infinity.
  file.tensors[0].data[0] = 1e5f;
  EXPECT_TRUE(absl::IsInvalidArgument(WriteModelFile(TempPath("big.scnmodel"), file)));
  EXPECT_TRUE(absl::IsInvalidArgument(TensorStorageFromName("bf16").status()));
}

TEST(ModelFileTest, ShippedModelsRead) {
  // Shipped models (compact-v1 was written with float32 storage and the
  // table CRC-32 that zlib's crc32() replaced: same polynomial) must read.
  int read = 0;
  for (const auto& entry : fs::directory_iterator(SCN_SOURCE_DIR "/models")) {
    const fs::path path = entry.path() / "model.scnmodel";
    if (!fs::exists(path)) continue;
    auto m = LoadModel(path.string());
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_GT(m->file.tensors.size(), 10u);
    ++read;
  }
  if (read == 0) GTEST_SKIP() << "no models/*/model.scnmodel in this checkout";
}

// compact-v1 left models/ when compact-v2 shipped; git history keeps it, and
// the reader keeps reading it (float32 storage, the table CRC-32). Skipped
// where the checkout has no history (an exported tree, a shallow clone).
TEST(ModelFileTest, CompactV1FromHistoryReads) {
  const std::string path = TempPath("compact-v1.scnmodel");
  const std::string cmd = "git -C '" SCN_SOURCE_DIR
                          "' show 01aa0d3fc99a53a31f1664b16b39572bed25e845:"
                          "models/compact-v1/model.scnmodel > '" +
                          path + "' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0 || fs::file_size(path) == 0) {
    GTEST_SKIP() << "compact-v1 is not in this checkout's history";
  }
  auto m = LoadModel(path);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(fs::file_size(path), 26150920u);
  EXPECT_EQ(m->file.storage, TensorStorage::kFloat32);
  EXPECT_EQ(m->config.name, "compact");
  EXPECT_DOUBLE_EQ(m->config.default_threshold, 0.45);
}

TEST(ModelFileTest, MissingFileIsNotFound) {
  auto r = ReadModelFile(TempPath("does_not_exist.scnmodel"));
  EXPECT_TRUE(absl::IsNotFound(r.status())) << r.status();
  EXPECT_TRUE(absl::IsNotFound(LoadModel(TempPath("nope")).status()));
}

TEST(ModelFileTest, TruncatedFilesAreRejectedAtEveryLength) {
  const std::string bytes = SerializeModelFile(RandomModelFile(testing::TinyConfig(), 1));
  for (size_t len : {size_t{0}, size_t{4}, size_t{20}, size_t{39}, size_t{41}, size_t{300},
                     bytes.size() / 2, bytes.size() - 9, bytes.size() - 1}) {
    auto r = ParseModelFile(bytes.substr(0, len), "t.scnmodel");
    ASSERT_FALSE(r.ok()) << len;
    EXPECT_TRUE(absl::IsInvalidArgument(r.status())) << r.status();
    if (len >= 8) {
      EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status();
    }
  }
  const std::string path = TempPath("truncated.scnmodel");
  WriteBytes(path, bytes.substr(0, bytes.size() - 100));
  auto r = LoadModel(path);
  EXPECT_TRUE(absl::IsInvalidArgument(r.status()));
  EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status();
}

TEST(ModelFileTest, CorruptionIsDetectedAndLocated) {
  const ModelFile file = RandomModelFile(testing::TinyConfig(), 2);
  const std::string bytes = SerializeModelFile(file);
  // A flipped bit in the middle (inside the big convolution weights).
  std::string bad = bytes;
  bad[bytes.size() / 2] ^= 0x10;
  auto r = ParseModelFile(bad);
  EXPECT_TRUE(absl::IsInvalidArgument(r.status()));
  EXPECT_NE(r.status().message().find("CRC mismatch in tensor"), std::string::npos) << r.status();
  // In the metadata.
  bad = bytes;
  bad[45] ^= 0x01;
  r = ParseModelFile(bad);
  EXPECT_NE(r.status().message().find("metadata CRC"), std::string::npos) << r.status();
  // In the header (the tensor count).
  bad = bytes;
  bad[12] ^= 0x01;
  r = ParseModelFile(bad);
  EXPECT_NE(r.status().message().find("header CRC"), std::string::npos) << r.status();
  // Not a model file at all.
  r = ParseModelFile("PK\x03\x04 something else entirely, long enough for a header....");
  EXPECT_NE(r.status().message().find("bad magic"), std::string::npos) << r.status();
  // Trailing garbage.
  r = ParseModelFile(bytes + "xx");
  EXPECT_TRUE(absl::IsInvalidArgument(r.status()));
}

TEST(ModelFileTest, MismatchedTensorsAreRejected) {
  const ModelConfig config = testing::TinyConfig();
  ModelFile file = RandomModelFile(config, 3);
  EXPECT_TRUE(ValidateModelTensors(file, config).ok());

  ModelFile wrong_shape = file;
  wrong_shape.tensors[0].shape = {wrong_shape.tensors[0].shape[1], wrong_shape.tensors[0].shape[0]};
  auto st = ValidateModelTensors(wrong_shape, config);
  EXPECT_TRUE(absl::IsInvalidArgument(st));
  EXPECT_NE(st.message().find("shape"), std::string::npos) << st;

  ModelFile missing = file;
  missing.tensors.pop_back();
  st = ValidateModelTensors(missing, config);
  EXPECT_NE(st.message().find("lacks tensor"), std::string::npos) << st;

  ModelFile extra = file;
  extra.tensors.push_back({"scene.mystery.weight", {2}, {1.0f, 2.0f}});
  st = ValidateModelTensors(extra, config);
  EXPECT_NE(st.message().find("does not define"), std::string::npos) << st;

  ModelFile nan = file;
  nan.tensors[3].data[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(absl::IsInvalidArgument(ValidateModelTensors(nan, config)));

  // A file whose metadata says "paper" but whose weights are tiny.
  ModelFile relabelled = file;
  auto meta = nlohmann::json::parse(relabelled.metadata_json);
  meta["config"] = nlohmann::json::parse(ModelConfigToJson(*ModelConfigPreset("paper")));
  relabelled.metadata_json = meta.dump();
  const std::string path = TempPath("relabelled.scnmodel");
  ASSERT_TRUE(WriteModelFile(path, relabelled).ok());
  auto loaded = LoadModel(path);
  EXPECT_TRUE(absl::IsInvalidArgument(loaded.status()));
  EXPECT_NE(loaded.status().message().find("shape"), std::string::npos) << loaded.status();

  // Metadata without a config.
  ModelFile no_config = file;
  no_config.metadata_json = "{\"format\": \"scenecollisionnet-model\"}";
  auto r = LoadModelFromFile(no_config, "x");
  EXPECT_NE(r.status().message().find("config"), std::string::npos) << r.status();
}

TEST(ModelFileTest, ExpectedTensorsMatchPaperSizes) {
  const ModelConfig paper = *ModelConfigPreset("paper");
  const auto specs = ExpectedTensors(paper);
  auto find = [&](const std::string& name) {
    for (const auto& s : specs) {
      if (s.name == name) return s.shape;
    }
    return std::vector<int64_t>{};
  };
  EXPECT_EQ(find("scene.mlp.0.weight"), (std::vector<int64_t>{128, 3}));
  EXPECT_EQ(find("scene.conv1.weight"), (std::vector<int64_t>{512, 256, 3, 3, 3}));
  EXPECT_EQ(find("scene.conv2.weight"), (std::vector<int64_t>{1024, 512, 3, 3, 3}));
  EXPECT_EQ(find("scene.deconv.weight"), (std::vector<int64_t>{1024, 512, 2, 2, 2}));
  EXPECT_EQ(find("object.sa2.mlp.0.weight"), (std::vector<int64_t>{128, 131}));
  EXPECT_EQ(find("object.sa3.mlp.0.weight"), (std::vector<int64_t>{256, 259}));
  EXPECT_EQ(find("object.fc.1.weight"), (std::vector<int64_t>{1024, 1024}));
  EXPECT_EQ(find("classifier.fc.0.weight"), (std::vector<int64_t>{1024, 2057}));
  EXPECT_EQ(find("classifier.fc.2.weight"), (std::vector<int64_t>{1, 256}));
}

}  // namespace
}  // namespace scn
