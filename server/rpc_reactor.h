// The one base of every reactor of the collision service: it counts the RPC
// in and out for the drain, checks the bearer token (the only place that
// does), refuses new calls once the server drains, turns exceptions into a
// status, and records the RPC (metrics and one log line) once, in OnDone.
//
// Use: a subclass implements OnStart(); the service creates it with
// Launch<R>(...), which runs Begin() once the object is whole.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/support/proto_buffer_reader.h>
#include <grpcpp/support/proto_buffer_writer.h>

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "server/service_core.h"

namespace scn::service {

inline grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

// Parses wire bytes the service received as raw bytes, so a message that
// does not parse gets INVALID_ARGUMENT naming it instead of gRPC's empty
// UNIMPLEMENTED. `what` says which message it was.
template <typename Message>
absl::Status ParseMessage(const grpc::ByteBuffer& bytes, Message* out, absl::string_view what) {
  grpc::ByteBuffer copy(bytes);  // shares the slices; the reader needs a mutable buffer
  grpc::ProtoBufferReader reader(&copy);
  if (!out->ParseFromZeroCopyStream(&reader)) return ParseError(*out, what);
  return absl::OkStatus();
}

template <typename Message>
absl::Status SerializeMessage(const Message& message, grpc::ByteBuffer* out) {
  bool own = false;
  grpc::Status st = grpc::SerializationTraits<Message>::Serialize(message, out, &own);
  if (!st.ok()) return absl::InternalError("cannot serialize the response: " + st.error_message());
  return absl::OkStatus();
}

template <typename GrpcReactor>
class RpcReactor : public GrpcReactor {
 public:
  RpcReactor(Core* core, grpc::CallbackServerContext* ctx, const char* rpc)
      : core_(core), ctx_(ctx), rpc_(rpc), peer_(ctx->peer()), start_(Clock::now()) {
    core_->RpcStarted();
  }

  // Auth, drain, then the subclass's OnStart; a failure finishes the RPC.
  void Begin() {
    std::vector<absl::string_view> auth;
    auto range = ctx_->client_metadata().equal_range("authorization");
    for (auto it = range.first; it != range.second; ++it)
      auth.emplace_back(it->second.data(), it->second.size());
    absl::Status st = core_->CheckAuth(auth);
    if (st.ok() && refuse_when_draining_ && core_->draining.load())
      st = absl::UnavailableError(
          "the server is shutting down and takes no new calls: retry (another replica)");
    if (st.ok()) st = Guarded([this] { return OnStart(); });
    if (!st.ok()) FinishWith(st);
  }

  void OnDone() override {
    Record(SecondsSince(start_));
    core_->RpcDone();
    delete this;
  }

 protected:
  // Starts the work; non-OK finishes the RPC with that status.
  virtual absl::Status OnStart() = 0;
  // Metrics and the log line; runs once, in OnDone.
  virtual void Record(double seconds) {
    core_->RecordRpc(rpc_, peer_, status_, seconds, fields_);
  }
  // Finishes the RPC with `st` (call once).
  virtual void FinishWith(const absl::Status& st) {
    status_ = st;
    this->Finish(ToGrpc(st));
  }

  Core* core_;
  grpc::CallbackServerContext* ctx_;
  const char* rpc_;
  const std::string peer_;
  const Clock::time_point start_;
  bool refuse_when_draining_ = true;  // streams drain themselves instead
  absl::Status status_;
  std::string fields_;
};

template <typename R, typename... Args>
R* Launch(Args&&... args) {
  R* r = new R(std::forward<Args>(args)...);
  r->Begin();
  return r;
}

}  // namespace scn::service
