#include "core/record/mcap_writer.h"

#include <gtest/gtest.h>

#include <string>

#include "core/common/file_io.h"
#include "tests/common/test_files.h"
#include "tests/record/mcap_test_reader.h"

namespace scn::record {
namespace {

std::string Payload(int i, size_t n) {
  std::string s(n, '\0');
  for (size_t k = 0; k < n; ++k) s[k] = static_cast<char>((i * 131 + k * 7) % 251);
  return s;
}

TEST(McapWriter, WritesEveryMessageAndAnIndexedSummary) {
  const std::string path = testing::MakeTempDir("mcap") + "/a.mcap";
  McapWriterOptions options;
  options.profile = "test";
  options.chunk_size = 64 << 10;  // several chunks
  auto w = McapWriter::Create(path, options);
  ASSERT_TRUE(w.ok()) << w.status();
  auto schema = (*w)->AddSchema("foo.Bar", "protobuf", std::string("\x0a\x01x\0y", 5));
  ASSERT_TRUE(schema.ok());
  auto a = (*w)->AddChannel(*schema, "/a", "protobuf", {{"k", "v"}, {"a", "b"}});
  auto b = (*w)->AddChannel(0, "/b", "json");
  ASSERT_TRUE(a.ok() && b.ok());
  const uint64_t t0 = 1'700'000'000'000'000'000ull;
  for (int i = 0; i < 300; ++i) {
    ASSERT_TRUE((*w)->Write(i % 3 ? *a : *b, t0 + i * 1000, t0 + i * 1000 - 5, Payload(i, 997)).ok());
  }
  ASSERT_TRUE((*w)->Close().ok());
  EXPECT_GE((*w)->stats().chunks, 3u);
  EXPECT_EQ((*w)->stats().messages, 300u);

  const std::string bytes = ReadFile(path).value();
  EXPECT_EQ((*w)->stats().file_bytes, bytes.size());
  const testing::McapTestFile f = testing::ReadMcapForTest(bytes);
  for (const std::string& p : f.problems) ADD_FAILURE() << p;
  EXPECT_EQ(f.profile, "test");
  EXPECT_EQ(f.library, "scn-record");
  ASSERT_EQ(f.schemas.size(), 1u);
  EXPECT_EQ(f.schemas.at(1).name, "foo.Bar");
  EXPECT_EQ(f.schemas.at(1).data, std::string("\x0a\x01x\0y", 5));
  ASSERT_EQ(f.channels.size(), 2u);
  EXPECT_EQ(f.channels.at(*a).topic, "/a");
  EXPECT_EQ(f.channels.at(*a).metadata.at("k"), "v");
  EXPECT_EQ(f.channels.at(*b).schema, 0);
  ASSERT_EQ(f.messages.size(), 300u);
  uint32_t seq_a = 0, seq_b = 0;
  for (int i = 0; i < 300; ++i) {
    const testing::McapTestMessage& m = f.messages[i];
    EXPECT_EQ(m.channel, i % 3 ? *a : *b);
    EXPECT_EQ(m.sequence, i % 3 ? seq_a++ : seq_b++);
    EXPECT_EQ(m.log_time, t0 + i * 1000);
    EXPECT_EQ(m.publish_time, t0 + i * 1000 - 5);
    EXPECT_EQ(m.data, Payload(i, 997));
  }
  EXPECT_EQ(f.stats_schemas, 1);
  EXPECT_EQ(f.stats_channels, 2u);
  EXPECT_EQ(f.summary_ops.at(0x03), 1);
  EXPECT_EQ(f.summary_ops.at(0x04), 2);
  EXPECT_EQ(f.summary_ops.at(0x08), f.chunks);
}

// The writer's thread changes when bytes are written, never which.
TEST(McapWriter, BackgroundThreadWritesTheSameBytes) {
  const std::string dir = testing::MakeTempDir("mcap");
  std::string files[2];
  for (int background = 0; background < 2; ++background) {
    McapWriterOptions options;
    options.chunk_size = 16 << 10;
    options.background = background == 1;
    const std::string path = dir + "/b" + std::to_string(background) + ".mcap";
    auto w = McapWriter::Create(path, options);
    ASSERT_TRUE(w.ok());
    auto ch = (*w)->AddChannel(0, "/x", "json");
    for (int i = 0; i < 200; ++i) ASSERT_TRUE((*w)->Write(*ch, 100 + i, 100 + i, Payload(i, 1500)).ok());
    ASSERT_TRUE((*w)->Close().ok());
    EXPECT_GE((*w)->stats().chunks, 10u);
    files[background] = ReadFile(path).value();
    EXPECT_TRUE(testing::ReadMcapForTest(files[background]).problems.empty());
  }
  EXPECT_EQ(files[0], files[1]);
}

TEST(McapWriter, EmptyFileIsValid) {
  const std::string path = testing::MakeTempDir("mcap") + "/empty.mcap";
  auto w = McapWriter::Create(path);
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE((*w)->Close().ok());
  const testing::McapTestFile f = testing::ReadMcapForTest(ReadFile(path).value());
  for (const std::string& p : f.problems) ADD_FAILURE() << p;
  EXPECT_EQ(f.messages.size(), 0u);
  EXPECT_EQ(f.chunks, 0);
}

TEST(McapWriter, ReaderCatchesACorruptedChunk) {
  // The reader must fail on damage, or the test above proves nothing.
  const std::string path = testing::MakeTempDir("mcap") + "/c.mcap";
  auto w = McapWriter::Create(path);
  ASSERT_TRUE(w.ok());
  auto ch = (*w)->AddChannel(0, "/x", "json");
  ASSERT_TRUE((*w)->Write(*ch, 10, 10, "{\"a\":1}").ok());
  ASSERT_TRUE((*w)->Close().ok());
  std::string bytes = ReadFile(path).value();
  ASSERT_TRUE(testing::ReadMcapForTest(bytes).problems.empty());
  std::string summary = bytes;
  summary[summary.size() - 8 - 10] ^= 1;  // inside the footer's offsets
  EXPECT_FALSE(testing::ReadMcapForTest(summary).problems.empty());
  std::string data = bytes;
  data[8 + 9 + 4 + 4 + 10 + 5] ^= 1;  // a byte of the first data section record
  EXPECT_FALSE(testing::ReadMcapForTest(data).problems.empty());
}

TEST(McapWriter, RefusesBadCallsAndWritesNothingForThem) {
  const std::string path = testing::MakeTempDir("mcap") + "/r.mcap";
  auto w = McapWriter::Create(path);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ((*w)->AddChannel(7, "/x", "json").status().code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE((*w)->AddChannel(0, "/x", "json").ok());
  EXPECT_EQ((*w)->AddChannel(0, "/x", "json").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*w)->AddSchema("", "protobuf", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*w)->Write(9, 1, 1, "x").code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE((*w)->Close().ok());
  EXPECT_EQ((*w)->Write(1, 1, 1, "x").code(), absl::StatusCode::kFailedPrecondition);
  const testing::McapTestFile f = testing::ReadMcapForTest(ReadFile(path).value());
  EXPECT_TRUE(f.problems.empty());
  EXPECT_EQ(f.channels.size(), 1u);
  EXPECT_TRUE(f.messages.empty());
  EXPECT_EQ(McapWriter::Create("/nonexistent-dir/x.mcap").status().code(),
            absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace scn::record
