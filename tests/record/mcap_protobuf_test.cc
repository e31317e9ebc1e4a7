#include "planner/mcap_protobuf.h"

#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "core/common/file_io.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "tests/common/test_files.h"
#include "tests/record/mcap_test_reader.h"

namespace scn::planner {
namespace {

TEST(FileDescriptorSetOf, HoldsEveryImportBeforeItsImporter) {
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(FileDescriptorSetOf(foxglove::SceneUpdate::descriptor())));
  std::set<std::string> seen;
  for (const auto& f : set.file()) {
    for (const std::string& dep : f.dependency()) EXPECT_TRUE(seen.count(dep)) << f.name() << " " << dep;
    seen.insert(f.name());
  }
  for (const char* f : {"foxglove/SceneUpdate.proto", "foxglove/SceneEntity.proto",
                        "foxglove/LinePrimitive.proto", "foxglove/Pose.proto",
                        "google/protobuf/timestamp.proto", "google/protobuf/duration.proto"})
    EXPECT_TRUE(seen.count(f)) << f;
  EXPECT_EQ(set.file(set.file_size() - 1).name(), "foxglove/SceneUpdate.proto");
}

TEST(ProtobufChannels, BytesFromPiecesDecodeAsTheFieldSetWhole) {
  const std::string path = testing::MakeTempDir("mcap_pb") + "/p.mcap";
  auto w = record::McapWriter::Create(path);
  ASSERT_TRUE(w.ok());
  ProtobufChannels channels(w->get());
  foxglove::PointCloud head;
  head.set_frame_id("base");
  head.set_point_stride(12);
  const std::vector<float> a = {1, 2, 3, 4, 5, 6}, b = {7, 8, 9};
  ASSERT_TRUE(channels
                  .WriteWithBytes("/c", head, foxglove::PointCloud::kDataFieldNumber,
                                  {{a.data(), a.size() * 4}, {b.data(), b.size() * 4}}, 5, 5)
                  .ok());
  ASSERT_TRUE(channels.Write("/c", head, 6, 6).ok());  // no data at all
  // Refused, and nothing written: not a bytes field, a field set in the
  // head, another type on the topic.
  EXPECT_EQ(channels.WriteWithBytes("/c", head, 2, {}, 7, 7).code(),
            absl::StatusCode::kInvalidArgument);
  foxglove::PointCloud with_data = head;
  with_data.set_data("x");
  EXPECT_EQ(channels.WriteWithBytes("/c", with_data, foxglove::PointCloud::kDataFieldNumber, {}, 7, 7)
                .code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(channels.Write("/c", foxglove::SceneUpdate(), 7, 7).code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE((*w)->Close().ok());

  const testing::McapTestFile f = testing::ReadMcapForTest(ReadFile(path).value());
  for (const std::string& p : f.problems) ADD_FAILURE() << p;
  ASSERT_EQ(f.messages.size(), 2u);
  foxglove::PointCloud got;
  ASSERT_TRUE(got.ParseFromString(f.messages[0].data));
  EXPECT_EQ(got.frame_id(), "base");
  EXPECT_EQ(got.point_stride(), 12u);
  std::string expected(reinterpret_cast<const char*>(a.data()), a.size() * 4);
  expected.append(reinterpret_cast<const char*>(b.data()), b.size() * 4);
  EXPECT_EQ(got.data(), expected);
  ASSERT_TRUE(got.ParseFromString(f.messages[1].data));
  EXPECT_TRUE(got.data().empty());
  ASSERT_EQ(f.schemas.size(), 1u);
  EXPECT_EQ(f.schemas.begin()->second.name, "foxglove.PointCloud");
}

}  // namespace
}  // namespace scn::planner
