// Client-streamed uploads: chunks are parsed and appended on the reactor (a
// copy, no engine work) under the server-wide upload buffer budget; the
// cloud is hashed and encoded on the upload pool.
#include <algorithm>
#include <atomic>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "scn/collision/v1/collision_service.pb.h"
#include "server/reactors.h"
#include "server/rpc_reactor.h"

namespace scn::service {
namespace {

// A first chunk's total_points reserves at most this many values up front:
// a promise is not a reason to allocate.
constexpr int64_t kMaxReserveValues = int64_t{3} << 16;

template <typename Request>
class UploadStreamReactor : public RpcReactor<grpc::ServerReadReactor<grpc::ByteBuffer>> {
 public:
  static constexpr bool kScene = std::is_same_v<Request, v1::UploadSceneRequest>;

  UploadStreamReactor(Core* core, grpc::CallbackServerContext* ctx, grpc::ByteBuffer* resp)
      : RpcReactor(core, ctx, kScene ? "UploadSceneStream" : "UploadObjectStream"),
        resp_(resp) {}

  ~UploadStreamReactor() override { core_->ReleaseUploadBytes(reserved_bytes_); }

  void OnReadDone(bool ok) override {
    absl::Status st = Guarded([&] { return ok ? Append() : Encode(); });
    if (!st.ok()) {
      FinishWith(st);
      return;
    }
    if (ok) StartRead(&bytes_);
  }

  void OnCancel() override { cancelled_.store(true); }

 private:
  absl::Status OnStart() override {
    StartRead(&bytes_);
    return absl::OkStatus();
  }

  void Record(double seconds) override {
    core_->RecordRpc(rpc_, peer_, status_, seconds,
                     fields_ + absl::StrFormat(" chunks=%d", chunks_));
  }

  absl::Status Append() {
    const int64_t max_points = core_->config.max_cloud_points;
    SCN_RETURN_IF_ERROR(ParseMessage(bytes_, &chunk_, absl::StrFormat("chunk %d", chunks_)));
    bytes_.Clear();
    if (chunks_ == 0) {
      checker_ = chunk_.checker();
      if constexpr (kScene) x_wm_.assign(chunk_.x_wm().begin(), chunk_.x_wm().end());
      if (chunk_.total_points() > max_points)
        return absl::ResourceExhaustedError(absl::StrFormat(
            "total_points %d is over this server's limit of %d points (--max-cloud-points)",
            chunk_.total_points(), max_points));
      if (chunk_.total_points() > 0)
        SCN_RETURN_IF_ERROR(Grow(std::min(3 * chunk_.total_points(), kMaxReserveValues)));
    } else {
      bool header = !chunk_.checker().empty();
      if constexpr (kScene) header = header || chunk_.x_wm_size() != 0;
      if (header)
        return absl::InvalidArgumentError(
            absl::StrFormat("chunk %d sets checker or x_wm; only the first chunk may", chunks_));
    }
    ++chunks_;
    if (static_cast<int64_t>(values_.size()) + chunk_.points_size() > 3 * max_points)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the streamed cloud passed %d points, this server's limit (--max-cloud-points)",
          max_points));
    const int64_t size = static_cast<int64_t>(values_.size()) + chunk_.points_size();
    if (size > static_cast<int64_t>(values_.capacity())) {
      const int64_t cap = static_cast<int64_t>(values_.capacity());
      SCN_RETURN_IF_ERROR(Grow(std::min(std::max(size, cap + cap / 2), 3 * max_points)));
    }
    values_.insert(values_.end(), chunk_.points().begin(), chunk_.points().end());
    chunk_.Clear();
    return absl::OkStatus();
  }

  // Reserves room for `values` floats, charged to the server-wide budget
  // first: what is charged is the buffer's capacity, what it really holds.
  absl::Status Grow(int64_t values) {
    const int64_t bytes = static_cast<int64_t>(sizeof(float)) * values;
    if (bytes > reserved_bytes_) {
      SCN_RETURN_IF_ERROR(core_->ReserveUploadBytes(bytes - reserved_bytes_));
      reserved_bytes_ = bytes;
    }
    values_.reserve(static_cast<size_t>(values));
    return absl::OkStatus();
  }

  absl::Status Encode() {
    const bool queued = core_->uploads->TrySubmit([this] {
      if (cancelled_.load()) return FinishWith(absl::CancelledError("cancelled before it ran"));
      FinishWith(Guarded([this]() -> absl::Status {
        UploadInput in;
        in.is_scene = kScene;
        in.checker = checker_;
        in.points = values_.data();
        in.num_values = static_cast<int64_t>(values_.size());
        in.x_wm = x_wm_.data();
        in.x_wm_size = static_cast<int>(x_wm_.size());
        if (!checker_.empty()) SCN_RETURN_IF_ERROR(ValidateId(checker_, "checker"));
        SCN_ASSIGN_OR_RETURN(UploadResult result, core_->store.Upload(in, &fields_));
        v1::UploadResponse out;
        EncodeUploadResponse(result, &out);
        return SerializeMessage(out, resp_);
      }));
    });
    if (!queued)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the upload queue is full (%d waiting); retry later", core_->config.max_queued_uploads));
    return absl::OkStatus();
  }

  grpc::ByteBuffer* resp_;
  grpc::ByteBuffer bytes_;  // the read target
  Request chunk_;
  std::vector<float> values_;
  std::vector<float> x_wm_;
  std::string checker_;
  int chunks_ = 0;
  int64_t reserved_bytes_ = 0;  // charged to Core's upload budget, returned at destruction
  std::atomic<bool> cancelled_{false};
};

}  // namespace

grpc::ServerReadReactor<grpc::ByteBuffer>* NewUploadStreamReactor(Core* core,
                                                                  grpc::CallbackServerContext* ctx,
                                                                  bool scene,
                                                                  grpc::ByteBuffer* resp) {
  if (scene) return Launch<UploadStreamReactor<v1::UploadSceneRequest>>(core, ctx, resp);
  return Launch<UploadStreamReactor<v1::UploadObjectRequest>>(core, ctx, resp);
}

}  // namespace scn::service
