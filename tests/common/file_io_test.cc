#include "core/common/file_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace scn {
namespace {

namespace fs = std::filesystem;

// A fresh, empty directory per test.
std::string FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("file_io_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

int CountEntries(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.exists() ? 1 : 0;
  return n;
}

TEST(FileIoTest, MissingFileIsNotFoundAndNamesThePath) {
  const std::string path = FreshDir("missing") + "/nope.bin";
  const auto r = ReadFile(path);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kNotFound) << r.status();
  EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("no such file"), std::string::npos) << r.status();
  // A missing directory on the way is NotFound too.
  EXPECT_EQ(ReadFile(path + "/below").status().code(), absl::StatusCode::kNotFound);
}

TEST(FileIoTest, DirectoryIsNotAFile) {
  const std::string dir = FreshDir("dir");
  const auto r = ReadFile(dir);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  EXPECT_NE(r.status().message().find("not a regular file"), std::string::npos) << r.status();
}

TEST(FileIoTest, AtomicWriteRoundTripsBinaryAndReplaces) {
  const std::string dir = FreshDir("atomic");
  const std::string path = dir + "/data.bin";
  std::string bytes(200000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 131 % 256);
  ASSERT_TRUE(WriteFileAtomic(path, bytes).ok());
  auto r = ReadFile(path);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(*r, bytes);
  // Replacing a file leaves only the new bytes and no temporary file.
  ASSERT_TRUE(WriteFileAtomic(path, "short").ok());
  r = ReadFile(path);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(*r, "short");
  ASSERT_TRUE(WriteFileAtomic(path, "").ok());
  EXPECT_EQ(*ReadFile(path), "");
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(FileIoTest, AtomicWriteToAMissingDirectoryFailsAndLeavesNothing) {
  const std::string dir = FreshDir("nodir");
  const absl::Status s = WriteFileAtomic(dir + "/absent/data.bin", "x");
  EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied) << s;
  EXPECT_NE(s.message().find(dir + "/absent/data.bin.tmp"), std::string::npos) << s;
  EXPECT_EQ(CountEntries(dir), 0);
}

TEST(FileIoTest, FailedRenameKeepsTheTargetAndRemovesTheTemporary) {
  // A non-empty directory cannot be replaced by a file: the rename fails.
  const std::string dir = FreshDir("rename");
  const std::string target = dir + "/target";
  fs::create_directories(target + "/inside");
  const absl::Status s = WriteFileAtomic(target, "new bytes");
  EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied) << s;
  EXPECT_NE(s.message().find("renaming"), std::string::npos) << s;
  EXPECT_TRUE(fs::is_directory(target + "/inside"));
  EXPECT_EQ(CountEntries(dir), 1);  // the target only, no temporary left behind
}

TEST(FileIoTest, PlainWriteRoundTripsAndReportsAnUnwritablePath) {
  const std::string dir = FreshDir("plain");
  ASSERT_TRUE(WriteFile(dir + "/a.txt", "hello\n").ok());
  EXPECT_EQ(*ReadFile(dir + "/a.txt"), "hello\n");
  const absl::Status s = WriteFile(dir + "/absent/a.txt", "x");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_NE(s.message().find(dir + "/absent/a.txt"), std::string::npos) << s;
}

}  // namespace
}  // namespace scn
