#include "client/cloud_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "client/latency_stats.h"
#include "core/engine/collision_checker.h"

namespace scn::client {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + std::to_string(::getpid()) + "_" + name;
}

void Write(const std::string& path, const std::string& data) {
  std::ofstream out(path, std::ios::binary);
  out << data;
}

TEST(CloudIo, AsciiPcdWithExtraFieldsAndNaN) {
  const std::string path = TempPath("a.pcd");
  Write(path,
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
        "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
        "0.1 0.2 0.3 0\nnan nan nan 0\n-1 2.5 3 7\n");
  int64_t dropped = -1;
  auto cloud = LoadPointCloudPcd(path, &dropped);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  ASSERT_EQ(cloud->rows(), 2);
  EXPECT_EQ(dropped, 1);
  EXPECT_FLOAT_EQ((*cloud)(0, 1), 0.2f);
  EXPECT_FLOAT_EQ((*cloud)(1, 0), -1.f);
}

TEST(CloudIo, BinaryPcdWithDoubleFields) {
  const std::string path = TempPath("b.pcd");
  std::string data =
      "VERSION 0.7\nFIELDS intensity x y z\nSIZE 2 8 8 8\nTYPE U F F F\nCOUNT 1 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    uint16_t intensity = 5;
    double xyz[3] = {i + 0.5, -i - 0.25, 2.0 * i};
    data.append(reinterpret_cast<const char*>(&intensity), 2);
    data.append(reinterpret_cast<const char*>(xyz), 24);
  }
  Write(path, data);
  auto cloud = LoadCloudFile(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  ASSERT_EQ(cloud->rows(), 2);
  EXPECT_FLOAT_EQ((*cloud)(1, 0), 1.5f);
  EXPECT_FLOAT_EQ((*cloud)(1, 1), -1.25f);
  EXPECT_FLOAT_EQ((*cloud)(1, 2), 2.f);
}

TEST(CloudIo, PcdErrorsSayWhatIsWrong) {
  const std::string path = TempPath("c.pcd");
  Write(path,
        "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA binary_compressed\n");
  auto r = LoadPointCloudPcd(path);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("binary_compressed"), std::string::npos);
  Write(path, "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 1\nDATA ascii\n1 2\n");
  EXPECT_NE(LoadPointCloudPcd(path).status().message().find("lacks x, y or z"), std::string::npos);
  Write(path, "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 3\nDATA ascii\n1 2 3\n");
  EXPECT_NE(LoadPointCloudPcd(path).status().message().find("ends after 1 of 3"),
            std::string::npos);
  EXPECT_EQ(LoadCloudFile(TempPath("missing.pcd")).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(LoadCloudFile(TempPath("x.xyz")).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CloudIo, PosesFromCsvAndJsonInThreeLayouts) {
  const std::string csv = TempPath("p.csv");
  Write(csv,
        "r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n"
        "1,0,0,0,1,0,0,0,1,0.1,0.2,0.3\n"
        "# a comment\n"
        "0.1 0.2 0.3 1 0 0 0\n");  // x y z qw qx qy qz
  auto p = LoadPosesFile(csv);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->size(), 24u);
  for (int k = 0; k < 12; ++k) EXPECT_NEAR((*p)[k], (*p)[12 + k], 1e-6) << k;
  const std::string json = TempPath("p.json");
  Write(json, "{\"poses\": [[0,-1,0,0, 1,0,0,0, 0,0,1,0.5, 0,0,0,1]]}");  // 4x4, 90 deg about z
  p = LoadPosesFile(json);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->size(), 12u);
  EXPECT_FLOAT_EQ((*p)[1], -1.f);
  EXPECT_FLOAT_EQ((*p)[3], 1.f);
  EXPECT_FLOAT_EQ((*p)[11], 0.5f);
  EXPECT_TRUE(ValidatePoses(p->data(), 1, 1).ok());
  Write(csv, "1,2,3\n");
  EXPECT_NE(LoadPosesFile(csv).status().message().find("has 3 numbers"), std::string::npos);
}

TEST(CloudIo, ConfigsWithAndWithoutOpenings) {
  const std::string path = TempPath("q.csv");
  Write(path, "0,0,0,-1.5,0,1.5,0.7,0.04\n0.1,0,0,-1.5,0,1.5,0.7,0.02\n");
  std::vector<double> openings;
  auto q = LoadConfigsFile(path, &openings);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->size(), 14u);
  EXPECT_EQ(openings, (std::vector<double>{0.04, 0.02}));
  Write(path, "0,0,0,-1.5,0,1.5,0.7,0.04\n0.1,0,0,-1.5,0,1.5,0.7\n");
  EXPECT_FALSE(LoadConfigsFile(path, &openings).ok());
}

TEST(LatencyStats, NearestRankPercentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 1000; ++i) v.push_back(i);
  const LatencySummary s = Summarize(v);
  EXPECT_EQ(s.count, 1000);
  EXPECT_EQ(s.p50, 500);
  EXPECT_EQ(s.p90, 900);
  EXPECT_EQ(s.p99, 990);
  EXPECT_EQ(s.p999, 999);
  EXPECT_EQ(s.max, 1000);
  EXPECT_DOUBLE_EQ(s.mean, 500.5);
  EXPECT_EQ(Summarize({}).count, 0);
}

}  // namespace
}  // namespace scn::client
