// StreamQuery: reads requests as long as fewer than max_inflight_per_stream
// are in progress, hands each to the batcher, and writes responses in
// completion order. A message that does not parse is answered like any
// failed request (status in the response) and the stream goes on. All gRPC
// operations are issued from Pump(), outside the lock, from whatever thread
// changed the state. The stream finishes only when nothing is in progress,
// so worker completions never outlive it: a worker decides under the lock
// in the same section that drops its request, and an operation decided but
// not yet issued (starting_) holds the finish back, because once Finish has
// run gRPC may delete the reactor (OnDone) and a late StartRead/StartWrite
// would reach freed memory.
#include <deque>
#include <memory>
#include <mutex>

#include "absl/strings/str_format.h"
#include "scn/collision/v1/collision_service.pb.h"
#include "server/reactors.h"
#include "server/rpc_reactor.h"

namespace scn::service {
namespace {

using BidiReactor = grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>;

class StreamQueryReactor : public RpcReactor<BidiReactor>, public DrainableStream {
 public:
  StreamQueryReactor(Core* core, grpc::CallbackServerContext* ctx)
      : RpcReactor(core, ctx, "StreamQuery"),
        id_(core->next_stream_id.fetch_add(1)),
        cancelled_(std::make_shared<std::atomic<bool>>(false)),
        deadline_(SteadyDeadline(ctx->deadline())) {
    refuse_when_draining_ = false;  // a stream opened while draining closes itself
  }

  void BeginDrain() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      draining_ = true;
    }
    Pump();
  }

  void OnReadDone(bool ok) override {
    std::shared_ptr<grpc::ByteBuffer> bytes;
    int64_t index = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      read_pending_ = false;
      if (!ok) {
        reads_done_ = true;
      } else if (!finish_called_) {
        bytes = std::make_shared<grpc::ByteBuffer>(std::move(next_));
        next_.Clear();
        ++outstanding_;
        index = ++received_;
      }
    }
    if (bytes) Handle(*bytes, index);
    Pump();
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      writing_ = false;
      current_.Clear();
      if (!ok)
        write_failed_ = true;
      else
        ++answered_;
    }
    Pump();
  }

  void OnCancel() override {
    cancelled_->store(true);
    {
      std::lock_guard<std::mutex> lock(mu_);
      cancelled_seen_ = true;
    }
    Pump();
  }

 private:
  absl::Status OnStart() override {
    core_->RegisterStream(this);
    registered_ = true;
    if (core_->draining.load()) {
      std::lock_guard<std::mutex> lock(mu_);
      draining_ = true;
    }
    Pump();
    return absl::OkStatus();
  }

  void FinishWith(const absl::Status& st) override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      finish_called_ = true;
    }
    RpcReactor::FinishWith(st);
  }

  void Record(double seconds) override {
    if (registered_) core_->UnregisterStream(this);
    core_->RecordRpc(
        rpc_, peer_, status_, seconds,
        absl::StrFormat("stream=%d requests=%d answered=%d", id_, received_, answered_));
  }

  // `index`: 1-based position of the message in the stream.
  void Handle(const grpc::ByteBuffer& bytes, int64_t index) {
    auto req = std::make_shared<v1::QueryRequest>();
    auto info = std::make_shared<RequestInfo>();
    const Clock::time_point received = Clock::now();
    absl::StatusOr<QueryJob> job = absl::InternalError("unset");
    absl::Status st = Guarded([&] {
      absl::Status parsed =
          ParseMessage(bytes, req.get(), absl::StrFormat("request %d of the stream", index));
      if (!parsed.ok()) return parsed;
      job = core_->PrepareQuery(*req, info.get());
      return job.status();
    });
    if (st.ok()) {
      job->keepalive = req;
      job->deadline = deadline_;
      job->cancelled = cancelled_;
      job->done = [this, info, received](const absl::Status& s, QueryOutput&& out) {
        Complete(*info, s, &out, received);
      };
      st = core_->batcher->Submit(std::move(*job));
    }
    if (!st.ok()) Complete(*info, st, nullptr, received);
  }

  // Builds the response for one request and queues it: the last use of
  // `this` on a worker thread.
  void Complete(const RequestInfo& info, const absl::Status& st, QueryOutput* out,
                Clock::time_point received) {
    grpc::ByteBuffer bytes;
    absl::Status s = st;
    if (s.ok())
      s = Guarded([&] {
        v1::QueryResponse resp;
        EncodeQueryResponse(info, *out, &resp);
        return SerializeMessage(resp, &bytes);
      });
    if (!s.ok()) {
      v1::QueryResponse resp;
      EncodeQueryError(info.request_id, s, &resp);
      bytes.Clear();
      (void)SerializeMessage(resp, &bytes);
    }
    const double seconds = SecondsSince(received);
    core_->RecordQuery(info, s, s.ok() ? out : nullptr, seconds);
    if (core_->config.log_requests || !s.ok()) {
      std::string fields = absl::StrFormat("stream=%d %s", id_, info.Fields());
      if (s.ok())
        absl::StrAppendFormat(&fields, " queue_us=%d compute_us=%d batch_rows=%d batch_reqs=%d",
                              Micros(out->queue_seconds), Micros(out->compute_seconds),
                              out->batch_rows, out->batch_requests);
      core_->Log("StreamQuery.request", peer_, s, seconds, fields);
    }
    // No unlock between dropping the request and deciding what follows: once
    // outstanding_ is 0 another thread may finish, and `this` may be gone.
    std::unique_lock<std::mutex> lock(mu_);
    --outstanding_;
    if (!finish_called_ && !write_failed_) queue_.push_back(std::move(bytes));
    Pump(std::move(lock));
  }

  void Pump() { Pump(std::unique_lock<std::mutex>(mu_)); }

  // Enters holding mu_. After it returns the caller must not touch `this`
  // unless gRPC holds the reactor for it (a reaction such as OnReadDone).
  void Pump(std::unique_lock<std::mutex> lock) {
    for (;;) {
      const grpc::ByteBuffer* write = nullptr;
      grpc::ByteBuffer* read = nullptr;
      bool finish = false;
      absl::Status final_status;
      if (finish_called_) return;
      if (write_failed_) queue_.clear();
      if (!writing_ && !queue_.empty()) {
        current_ = std::move(queue_.front());
        queue_.pop_front();
        writing_ = true;
        write = &current_;
      }
      const bool stop_reading = reads_done_ || cancelled_seen_ || write_failed_ || draining_;
      if (!read_pending_ && !stop_reading && outstanding_ < core_->config.max_inflight_per_stream) {
        read_pending_ = true;
        read = &next_;
      }
      if (!writing_ && queue_.empty() && outstanding_ == 0 && stop_reading && starting_ == 0) {
        finish_called_ = true;
        finish = true;
        if (cancelled_seen_ || write_failed_) {
          final_status = absl::CancelledError("the stream was cancelled");
        } else if (draining_ && !reads_done_) {
          final_status = absl::UnavailableError(absl::StrFormat(
              "the server is shutting down; %d requests read on this stream were all answered: "
              "reconnect and resend any that got no response",
              received_));
        }
      }
      if (finish) {
        lock.unlock();
        RpcReactor::FinishWith(final_status);
        return;
      }
      if (write == nullptr && read == nullptr) return;
      ++starting_;
      lock.unlock();
      if (write != nullptr) StartWrite(write);
      if (read != nullptr) StartRead(read);
      lock.lock();
      --starting_;  // then look again: the finish may have waited for this thread
    }
  }

  const uint64_t id_;
  std::shared_ptr<std::atomic<bool>> cancelled_;
  const Clock::time_point deadline_;
  bool registered_ = false;

  std::mutex mu_;
  grpc::ByteBuffer next_;  // the read target
  std::deque<grpc::ByteBuffer> queue_;
  grpc::ByteBuffer current_;  // being written
  int outstanding_ = 0;
  int starting_ = 0;  // threads between deciding on a read/write and issuing it
  int64_t received_ = 0;
  int64_t answered_ = 0;
  bool read_pending_ = false;
  bool writing_ = false;
  bool reads_done_ = false;
  bool write_failed_ = false;
  bool cancelled_seen_ = false;
  bool draining_ = false;
  bool finish_called_ = false;
};

}  // namespace

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* NewStreamQueryReactor(
    Core* core, grpc::CallbackServerContext* ctx) {
  return Launch<StreamQueryReactor>(core, ctx);
}

}  // namespace scn::service
