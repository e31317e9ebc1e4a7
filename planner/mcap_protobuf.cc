#include "planner/mcap_protobuf.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/message.h>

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

absl::Status ProtobufChannels::Write(const std::string& topic,
                                     const google::protobuf::Message& message,
                                     uint64_t log_time_ns, uint64_t publish_time_ns) {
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
  // Serialized straight into the writer's chunk.
  const size_t size = message.ByteSizeLong();
  return writer_->WriteWith(t->second.first, log_time_ns, publish_time_ns, size, [&](char* out) {
    message.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(out));
  });
}

}  // namespace scn::planner
