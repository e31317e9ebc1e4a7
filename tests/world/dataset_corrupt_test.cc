// Corrupt dataset records and shards that the fuzz targets (fuzz/) turned
// up: each must be refused with InvalidArgument, quickly and without large
// allocations. The same inputs are in fuzz/corpus/ for the fuzz regression.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/world/dataset.h"

namespace scn {
namespace {

PairSample SmallPair() {
  PairSample p;
  p.object_name = "box";
  p.scene_cloud_M = PointCloud::Constant(4, 3, 0.5f);
  p.object_cloud_Q = PointCloud::Constant(2, 3, 0.1f);
  p.object_mesh_Q.vertices.setZero(3, 3);
  p.object_mesh_Q.faces.resize(1, 3);
  p.object_mesh_Q.faces << 0, 1, 2;
  p.poses.setZero(1, 7);
  p.poses(0, 3) = 1;
  p.labels = {1};
  return p;
}

// Byte offset of the scene cloud's point count in EncodePair's record:
// magic, pair index, seed, category, name (u32 length + bytes), scene
// object count, 3 x 4 doubles of X_MC.
size_t SceneCloudCountOffset(const PairSample& p) {
  return 4 + 8 + 8 + 1 + 4 + p.object_name.size() + 4 + 12 * 8;
}

TEST(DatasetCorruptTest, HugeCloudCountIsRefusedBeforeAllocating) {
  const PairSample p = SmallPair();
  std::string record = EncodePair(p);
  ASSERT_TRUE(DecodePair(record, "ok").ok());
  const uint32_t huge = 0xFFFFFFFFu;  // 48 GB of float points if trusted
  std::memcpy(record.data() + SceneCloudCountOffset(p), &huge, 4);
  auto back = DecodePair(record, "rec");
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(back.status().message().find("truncated record"), std::string::npos)
      << back.status();
}

TEST(DatasetCorruptTest, FaceIndexOutsideTheMeshIsRefused) {
  const PairSample p = SmallPair();
  std::string record = EncodePair(p);
  // The object mesh follows the two clouds: count (4) + 6 floats + codes.
  size_t at = SceneCloudCountOffset(p);
  at += 4 + 24 + 4 * 3 * 2;  // scene cloud
  at += 4 + 24 + 2 * 3 * 2;  // object cloud
  at += 8 + 3 * 3 * 4;       // mesh counts and vertices
  const int32_t bad = 7;     // of 3 vertices
  std::memcpy(record.data() + at + 4, &bad, 4);
  auto back = DecodePair(record, "rec");
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(back.status().message().find("face 0 names vertex 7 of 3"), std::string::npos)
      << back.status();
  const int32_t negative = -1;
  std::memcpy(record.data() + at + 4, &negative, 4);
  EXPECT_FALSE(DecodePair(record, "rec").ok());
}

// Zero-length reads into empty buffers (null data()) passed null to memcpy,
// which UBSan reports; this test catches it under scripts/sanitize.sh.
TEST(DatasetCorruptTest, EmptyMeshesAndCloudsDecode) {
  PairSample p;
  p.scene_meshes_M.resize(2);
  auto back = DecodePair(EncodePair(p), "empty");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->scene_cloud_M.rows(), 0);
  EXPECT_EQ(back->object_mesh_Q.num_vertices(), 0);
  EXPECT_EQ(back->poses.rows(), 0);
  EXPECT_EQ(back->scene_meshes_M.size(), 2u);
}

TEST(DatasetCorruptTest, FrameClaimingGigabytesIsRefused) {
  // A shard with one 12-byte zstd frame that declares 4 GiB - 1 of content
  // (single-segment header, 4-byte content size) and holds one empty raw
  // block. Trusting the declared size allocated and zeroed 4 GiB.
  const unsigned char frame[12] = {0x28, 0xB5, 0x2F, 0xFD, 0xA0, 0xFF,
                                   0xFF, 0xFF, 0xFF, 0x01, 0x00, 0x00};
  std::string shard("SCNSHRD1", 8);
  const uint32_t version = kShardFormatVersion, reserved = 0;
  shard.append(reinterpret_cast<const char*>(&version), 4);
  shard.append(reinterpret_cast<const char*>(&reserved), 4);
  const uint64_t record_offset = shard.size(), len = sizeof(frame);
  shard.append(reinterpret_cast<const char*>(&len), 8);
  shard.append(reinterpret_cast<const char*>(frame), sizeof(frame));
  const uint64_t index_offset = shard.size(), count = 1;
  shard.append(reinterpret_cast<const char*>(&record_offset), 8);
  shard.append(reinterpret_cast<const char*>(&index_offset), 8);
  shard.append(reinterpret_cast<const char*>(&count), 8);
  shard.append("SCNSEND1", 8);

  const std::string path =
      (std::filesystem::temp_directory_path() / "scn_dataset_corrupt_test.scnd").string();
  std::ofstream(path, std::ios::binary) << shard;
  auto reader = ShardReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status();
  ASSERT_EQ((*reader)->num_pairs(), 1u);
  auto pair = (*reader)->Read(0);
  ASSERT_FALSE(pair.ok());
  EXPECT_EQ(pair.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(pair.status().message().find("corrupt compressed record"), std::string::npos)
      << pair.status();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace scn
