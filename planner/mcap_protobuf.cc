#include "planner/mcap_protobuf.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/message.h>

#include <cstring>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::planner {
namespace {

void AddWithImports(const google::protobuf::FileDescriptor* file, std::set<std::string>* seen,
                    google::protobuf::FileDescriptorSet* set) {
  if (!seen->insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) AddWithImports(file->dependency(i), seen, set);
  file->CopyTo(set->add_file());
}

}  // namespace

std::string FileDescriptorSetOf(const google::protobuf::Descriptor* type) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  AddWithImports(type->file(), &seen, &set);
  return set.SerializeAsString();
}

absl::StatusOr<uint16_t> ProtobufChannels::Channel(const std::string& topic,
                                                   const google::protobuf::Message& message) {
  const std::string& type = message.GetDescriptor()->full_name();
  auto t = topics_.find(topic);
  if (t == topics_.end()) {
    auto s = schemas_.find(type);
    if (s == schemas_.end()) {
      SCN_ASSIGN_OR_RETURN(const uint16_t id,
                           writer_->AddSchema(type, "protobuf",
                                              FileDescriptorSetOf(message.GetDescriptor())));
      s = schemas_.emplace(type, id).first;
    }
    SCN_ASSIGN_OR_RETURN(const uint16_t channel, writer_->AddChannel(s->second, topic, "protobuf"));
    t = topics_.emplace(topic, std::make_pair(channel, type)).first;
  }
  if (t->second.second != type)
    return absl::InvalidArgumentError(
        absl::StrCat("recording: ", topic, " carries ", t->second.second, ", not ", type));
  return t->second.first;
}

absl::Status ProtobufChannels::Write(const std::string& topic,
                                     const google::protobuf::Message& message,
                                     uint64_t log_time_ns, uint64_t publish_time_ns) {
  SCN_ASSIGN_OR_RETURN(const uint16_t channel, Channel(topic, message));
  // Serialized straight into the writer's chunk.
  const size_t size = message.ByteSizeLong();
  return writer_->WriteWith(channel, log_time_ns, publish_time_ns, size, [&](char* out) {
    message.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(out));
  });
}

absl::Status ProtobufChannels::WriteWithBytes(const std::string& topic,
                                              const google::protobuf::Message& head,
                                              int field_number, const std::vector<Piece>& pieces,
                                              uint64_t log_time_ns, uint64_t publish_time_ns) {
  const google::protobuf::FieldDescriptor* field =
      head.GetDescriptor()->FindFieldByNumber(field_number);
  if (field == nullptr || field->type() != google::protobuf::FieldDescriptor::TYPE_BYTES ||
      field->is_repeated())
    return absl::InvalidArgumentError(absl::StrCat("recording: field ", field_number, " of ",
                                                   head.GetDescriptor()->full_name(),
                                                   " is not a bytes field"));
  if (!head.GetReflection()->GetString(head, field).empty())
    return absl::InvalidArgumentError(
        absl::StrCat("recording: ", field->full_name(), " is set in the head"));
  SCN_ASSIGN_OR_RETURN(const uint16_t channel, Channel(topic, head));
  size_t bytes = 0;
  for (const Piece& p : pieces) bytes += p.size;
  // The field's key (number, wire type 2: length-delimited) and length as
  // varints, then the bytes.
  uint8_t prefix[20];
  uint8_t* end = google::protobuf::io::CodedOutputStream::WriteVarint32ToArray(
      static_cast<uint32_t>(field_number) << 3 | 2, prefix);
  end = google::protobuf::io::CodedOutputStream::WriteVarint64ToArray(bytes, end);
  const size_t prefix_size = static_cast<size_t>(end - prefix);
  const size_t head_size = head.ByteSizeLong();
  return writer_->WriteWith(
      channel, log_time_ns, publish_time_ns, head_size + prefix_size + bytes, [&](char* out) {
        head.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(out));
        out += head_size;
        std::memcpy(out, prefix, prefix_size);
        out += prefix_size;
        for (const Piece& p : pieces) {
          if (p.size > 0) std::memcpy(out, p.data, p.size);
          out += p.size;
        }
      });
}

}  // namespace scn::planner
