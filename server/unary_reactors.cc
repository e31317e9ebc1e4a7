// The unary RPCs: uploads (work on the upload pool), Query (work on the
// batcher), Release and GetServerInfo (inline).
#include <atomic>
#include <functional>
#include <memory>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "scn/collision/v1/collision_service.pb.h"
#include "server/reactors.h"
#include "server/rpc_reactor.h"

namespace scn::service {
namespace {

class UploadReactor : public RpcReactor<grpc::ServerUnaryReactor> {
 public:
  UploadReactor(Core* core, grpc::CallbackServerContext* ctx, bool scene,
                const grpc::ByteBuffer* req, grpc::ByteBuffer* resp)
      : RpcReactor(core, ctx, scene ? "UploadScene" : "UploadObject"),
        scene_(scene),
        req_(req),
        resp_(resp) {}

  void OnCancel() override { cancelled_.store(true); }

 private:
  absl::Status OnStart() override {
    // Parsed on the pool, too: a 64 MB cloud is not copied on the reactor.
    const bool queued = core_->uploads->TrySubmit([this] {
      if (cancelled_.load()) return FinishWith(absl::CancelledError("cancelled before it ran"));
      FinishWith(Guarded([this] { return Run(); }));
    });
    if (!queued)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the upload queue is full (%d waiting); retry later", core_->config.max_queued_uploads));
    return absl::OkStatus();
  }

  absl::Status Run() {
    v1::UploadSceneRequest scene;
    v1::UploadObjectRequest object;
    absl::StatusOr<UploadInput> in = absl::InternalError("unset");
    if (scene_) {
      SCN_RETURN_IF_ERROR(ParseMessage(*req_, &scene, "the request"));
      in = DecodeUpload(scene);
    } else {
      SCN_RETURN_IF_ERROR(ParseMessage(*req_, &object, "the request"));
      in = DecodeUpload(object);
    }
    SCN_RETURN_IF_ERROR(in.status());
    SCN_ASSIGN_OR_RETURN(UploadResult result, core_->store.Upload(*in, &fields_));
    v1::UploadResponse out;
    EncodeUploadResponse(result, &out);
    return SerializeMessage(out, resp_);
  }

  const bool scene_;
  const grpc::ByteBuffer* req_;
  grpc::ByteBuffer* resp_;
  std::atomic<bool> cancelled_{false};
};

class QueryReactor : public RpcReactor<grpc::ServerUnaryReactor> {
 public:
  QueryReactor(Core* core, grpc::CallbackServerContext* ctx, const grpc::ByteBuffer* req,
               grpc::ByteBuffer* resp)
      : RpcReactor(core, ctx, "Query"),
        req_bytes_(req),
        resp_(resp),
        cancelled_(std::make_shared<std::atomic<bool>>(false)),
        deadline_(SteadyDeadline(ctx->deadline())) {}

  void OnCancel() override { cancelled_->store(true); }

 private:
  absl::Status OnStart() override {
    SCN_RETURN_IF_ERROR(ParseMessage(*req_bytes_, &req_, "the request"));
    SCN_ASSIGN_OR_RETURN(QueryJob job, core_->PrepareQuery(req_, &info_));
    job.deadline = deadline_;
    job.cancelled = cancelled_;
    job.done = [this](const absl::Status& st, QueryOutput&& out) {
      absl::Status s = st;
      if (s.ok()) {
        s = Guarded([&] {
          v1::QueryResponse resp;
          EncodeQueryResponse(info_, out, &resp);
          return SerializeMessage(resp, resp_);
        });
        timing_.queue_seconds = out.queue_seconds;
        timing_.compute_seconds = out.compute_seconds;
        timing_fields_ = absl::StrFormat(" queue_us=%d compute_us=%d batch_rows=%d batch_reqs=%d",
                                         Micros(out.queue_seconds), Micros(out.compute_seconds),
                                         out.batch_rows, out.batch_requests);
      }
      FinishWith(s);  // the last thing: `this` may be gone afterwards
    };
    return core_->batcher->Submit(std::move(job));
  }

  void Record(double seconds) override {
    core_->RecordQuery(info_, status_, status_.ok() ? &timing_ : nullptr, seconds);
    core_->RecordRpc(rpc_, peer_, status_, seconds, info_.Fields() + timing_fields_);
  }

  const grpc::ByteBuffer* req_bytes_;
  grpc::ByteBuffer* resp_;
  v1::QueryRequest req_;  // what the job points into; lives until OnDone
  std::shared_ptr<std::atomic<bool>> cancelled_;
  Clock::time_point deadline_;
  RequestInfo info_;
  QueryOutput timing_;  // only the timing fields are used
  std::string timing_fields_;
};

class ReleaseReactor : public RpcReactor<grpc::ServerUnaryReactor> {
 public:
  ReleaseReactor(Core* core, grpc::CallbackServerContext* ctx, const grpc::ByteBuffer* req,
                 grpc::ByteBuffer* resp)
      : RpcReactor(core, ctx, "Release"), req_(req), resp_(resp) {}

 private:
  absl::Status OnStart() override {
    v1::ReleaseRequest req;
    SCN_RETURN_IF_ERROR(ParseMessage(*req_, &req, "the request"));
    for (const std::string& id : req.ids()) SCN_RETURN_IF_ERROR(ValidateId(id, "ids"));
    v1::ReleaseResponse resp;
    int released = 0;
    for (const std::string& id : req.ids()) {
      if (core_->store.Release(id))
        ++released;
      else
        resp.add_not_found(id);
    }
    resp.set_released(released);
    fields_ = absl::StrFormat("ids=%d released=%d", req.ids_size(), released);
    SCN_RETURN_IF_ERROR(SerializeMessage(resp, resp_));
    FinishWith(absl::OkStatus());
    return absl::OkStatus();
  }

  const grpc::ByteBuffer* req_;
  grpc::ByteBuffer* resp_;
};

class ServerInfoReactor : public RpcReactor<grpc::ServerUnaryReactor> {
 public:
  ServerInfoReactor(Core* core, grpc::CallbackServerContext* ctx, const grpc::ByteBuffer* req,
                    grpc::ByteBuffer* resp)
      : RpcReactor(core, ctx, "GetServerInfo"), req_(req), resp_(resp) {}

 private:
  absl::Status OnStart() override {
    v1::GetServerInfoRequest req;
    SCN_RETURN_IF_ERROR(ParseMessage(*req_, &req, "the request"));
    v1::ServerInfo info;
    EncodeServerInfo(core_->Facts(), &info);
    SCN_RETURN_IF_ERROR(SerializeMessage(info, resp_));
    FinishWith(absl::OkStatus());
    return absl::OkStatus();
  }

  const grpc::ByteBuffer* req_;
  grpc::ByteBuffer* resp_;
};

}  // namespace

grpc::ServerUnaryReactor* NewUploadReactor(Core* core, grpc::CallbackServerContext* ctx,
                                           bool scene, const grpc::ByteBuffer* req,
                                           grpc::ByteBuffer* resp) {
  return Launch<UploadReactor>(core, ctx, scene, req, resp);
}

grpc::ServerUnaryReactor* NewQueryReactor(Core* core, grpc::CallbackServerContext* ctx,
                                          const grpc::ByteBuffer* req, grpc::ByteBuffer* resp) {
  return Launch<QueryReactor>(core, ctx, req, resp);
}

grpc::ServerUnaryReactor* NewReleaseReactor(Core* core, grpc::CallbackServerContext* ctx,
                                            const grpc::ByteBuffer* req, grpc::ByteBuffer* resp) {
  return Launch<ReleaseReactor>(core, ctx, req, resp);
}

grpc::ServerUnaryReactor* NewServerInfoReactor(Core* core, grpc::CallbackServerContext* ctx,
                                               const grpc::ByteBuffer* req,
                                               grpc::ByteBuffer* resp) {
  return Launch<ServerInfoReactor>(core, ctx, req, resp);
}

}  // namespace scn::service
