#include "core/common/byte_order.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "scn_shipped_model.h"

namespace scn {
namespace {

// Bytes as they stand in files written before this codec existed: the
// encodings are fixed by the file formats, whatever the host.
TEST(ByteOrderTest, EncodesRecordedBytes) {
  std::string out;
  AppendLittleEndian<uint8_t>(&out, 0xAB);
  AppendLittleEndian<uint16_t>(&out, 0x1234);
  AppendLittleEndian<uint32_t>(&out, 0x52504353);  // dataset record magic, "SCPR"
  AppendLittleEndian<int32_t>(&out, -2);
  AppendLittleEndian<uint64_t>(&out, 0x0102030405060708ull);
  AppendLittleEndian<float>(&out, 1.5f);       // 0x3FC00000
  AppendLittleEndian<double>(&out, -0.15625);  // 0xBFC4000000000000
  const std::string expected(
      "\xAB"
      "\x34\x12"
      "SCPR"
      "\xFE\xFF\xFF\xFF"
      "\x08\x07\x06\x05\x04\x03\x02\x01"
      "\x00\x00\xC0\x3F"
      "\x00\x00\x00\x00\x00\x00\xC4\xBF",
      1 + 2 + 4 + 4 + 8 + 4 + 8);
  EXPECT_EQ(out, expected);

  const char* p = expected.data();
  EXPECT_EQ(LoadLittleEndian<uint8_t>(p), 0xAB);
  EXPECT_EQ(LoadLittleEndian<uint16_t>(p + 1), 0x1234);
  EXPECT_EQ(LoadLittleEndian<uint32_t>(p + 3), 0x52504353u);
  EXPECT_EQ(LoadLittleEndian<int32_t>(p + 7), -2);
  EXPECT_EQ(LoadLittleEndian<uint64_t>(p + 11), 0x0102030405060708ull);
  EXPECT_EQ(LoadLittleEndian<float>(p + 19), 1.5f);
  EXPECT_EQ(LoadLittleEndian<double>(p + 23), -0.15625);
}

TEST(ByteOrderTest, ReadsBigEndianToo) {
  const std::string be("\x3F\xC0\x00\x00\x12\x34", 6);
  EXPECT_EQ(LoadScalar<float>(be.data(), /*little_endian=*/false), 1.5f);
  EXPECT_EQ(LoadScalar<uint16_t>(be.data() + 4, /*little_endian=*/false), 0x1234);
}

TEST(ByteOrderTest, RoundTripsExtremesBitForBit) {
  std::string out;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  AppendLittleEndian(&out, std::numeric_limits<int64_t>::min());
  AppendLittleEndian(&out, nan);
  AppendLittleEndian(&out, -0.0);
  EXPECT_EQ(LoadLittleEndian<int64_t>(out.data()), std::numeric_limits<int64_t>::min());
  uint32_t a, b;
  const float back = LoadLittleEndian<float>(out.data() + 8);
  std::memcpy(&a, &nan, 4);
  std::memcpy(&b, &back, 4);
  EXPECT_EQ(a, b);
  EXPECT_TRUE(std::signbit(LoadLittleEndian<double>(out.data() + 12)));
}

// The header of the model shipped in the repository (compact-v1's was written
// by the model writer before this codec): it decodes to fields that agree with
// the file and encodes back to the same 40 bytes.
TEST(ByteOrderTest, ShippedModelHeaderDecodesAndReencodes) {
  const std::string path = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;
  std::ifstream in(path, std::ios::binary);
  if (!in) GTEST_SKIP() << SCN_SHIPPED_MODEL_PATH " is not in this checkout";
  std::string head(40, '\0');
  ASSERT_TRUE(in.read(head.data(), 40));
  if (head.compare(0, 8, "SCNMODEL") != 0) GTEST_SKIP() << "model file is a placeholder";
  const char* p = head.data() + 8;
  const uint32_t version = LoadLittleEndian<uint32_t>(p);
  const uint32_t num_tensors = LoadLittleEndian<uint32_t>(p + 4);
  const uint64_t total = LoadLittleEndian<uint64_t>(p + 8);
  const uint64_t meta = LoadLittleEndian<uint64_t>(p + 16);
  const uint32_t flags = LoadLittleEndian<uint32_t>(p + 24);
  const uint32_t crc = LoadLittleEndian<uint32_t>(p + 28);
  EXPECT_EQ(version, 1u);
  EXPECT_EQ(num_tensors, 32u);  // the compact configuration's parameter tensors
  EXPECT_EQ(total, std::filesystem::file_size(path));
  EXPECT_LT(meta, total);
  std::string again = "SCNMODEL";
  AppendLittleEndian(&again, version);
  AppendLittleEndian(&again, num_tensors);
  AppendLittleEndian(&again, total);
  AppendLittleEndian(&again, meta);
  AppendLittleEndian(&again, flags);
  AppendLittleEndian(&again, crc);
  EXPECT_EQ(again, head);
}

}  // namespace
}  // namespace scn
