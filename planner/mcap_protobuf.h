// Protobuf messages on an MCAP file (core/record/mcap_writer.h) as Foxglove
// reads them: message encoding "protobuf", and per message type one schema
// named by its full name (e.g. "foxglove.PointCloud") whose data is a
// serialized google.protobuf.FileDescriptorSet holding the type's file and
// every file it imports, transitively, imports first.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/record/mcap_writer.h"

namespace google::protobuf {
class Descriptor;
class Message;
}  // namespace google::protobuf

namespace scn::planner {

// The FileDescriptorSet of `type`'s file with its imports (dependencies
// before the files that import them), serialized.
std::string FileDescriptorSetOf(const google::protobuf::Descriptor* type);

// Channels made on first use: one per topic, one schema per message type.
// Not thread-safe (one writer thread, as McapWriter).
class ProtobufChannels {
 public:
  explicit ProtobufChannels(record::McapWriter* writer) : writer_(writer) {}

  // Writes `message` on `topic` (the channel is made on the first call; a
  // later message of another type on the same topic is InvalidArgument).
  // Times: ns since the Unix epoch.
  absl::Status Write(const std::string& topic, const google::protobuf::Message& message,
                     uint64_t log_time_ns, uint64_t publish_time_ns);

  // Large bytes without a copy of their own: writes `head` with its bytes
  // field `field_number` (which head must leave empty) set to the
  // concatenation of `pieces`, encoded as that field after head's others
  // (a protobuf parser takes fields in any order). The pieces go straight
  // into the file's chunk, once. InvalidArgument when the field is not a
  // bytes field of head's type or head sets it.
  struct Piece {
    const void* data;
    size_t size;
  };
  absl::Status WriteWithBytes(const std::string& topic, const google::protobuf::Message& head,
                              int field_number, const std::vector<Piece>& pieces,
                              uint64_t log_time_ns, uint64_t publish_time_ns);

 private:
  record::McapWriter* writer_;
  std::map<std::string, uint16_t> schemas_;                         // full name -> id
  // The topic's channel, made on first use; InvalidArgument for another type.
  absl::StatusOr<uint16_t> Channel(const std::string& topic, const google::protobuf::Message& message);

  std::map<std::string, std::pair<uint16_t, std::string>> topics_;  // topic -> channel, type
};

}  // namespace scn::planner
