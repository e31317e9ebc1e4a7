// State shared by every RPC of the collision service: configuration, the
// encoding store, the batcher and upload pool, metrics, and the bookkeeping
// that a drain needs (RPCs in flight, open query streams). Also the one
// place that checks the bearer token and the one that writes the per-RPC
// log line and metrics. No gRPC headers here: reactors hand in what they
// read from their context.
#pragma once

#include <atomic>
#include <chrono>
#include <exception>
#include <new>
#include <vector>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/common/stopwatch.h"
#include "server/batcher.h"
#include "server/config.h"
#include "server/encoding_store.h"
#include "server/metrics.h"
#include "server/proto_codec.h"
#include "server/query_executor.h"
#include "server/task_pool.h"

namespace scn::service {

// Runs `f`, turning any exception into a status: nothing a request does may
// take the server down.
template <typename F>
absl::Status Guarded(F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("the server ran out of memory for this request");
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("internal error: ", e.what()));
  } catch (...) {
    return absl::InternalError("internal error (unknown exception)");
  }
}

// A gRPC deadline on the steady clock (max() for none or one years away).
Clock::time_point SteadyDeadline(std::chrono::system_clock::time_point deadline);

// A query stream, as a drain sees it.
class DrainableStream {
 public:
  virtual ~DrainableStream() = default;
  // Stop reading, answer what was accepted, close with UNAVAILABLE. Must
  // not finish the stream inline (it runs under the registry's lock).
  virtual void BeginDrain() = 0;
};

class Core {
 public:
  explicit Core(ServerConfig cfg);

  ServerConfig config;
  ServiceMetrics metrics;
  prometheus::Histogram& batch_rows;
  prometheus::Histogram& batch_requests;
  prometheus::Histogram& engine_seconds;
  prometheus::Histogram& queue_seconds;
  prometheus::Histogram& compute_seconds;
  prometheus::Gauge& streams_active;
  prometheus::Gauge& upload_buffer_bytes;
  EncodingStore store;
  QueryExecutor executor;
  std::unique_ptr<Batcher> batcher;
  std::unique_ptr<TaskPool> uploads;
  std::atomic<bool> serving{true};
  std::atomic<bool> draining{false};
  std::atomic<uint64_t> next_stream_id{1};
  Clock::time_point started;
  bool tls = false;
  std::string grpc_version;

  // ---- auth: OK when no token is configured or `authorization` (all the
  // values the client sent) holds "Bearer <token>".
  absl::Status CheckAuth(const std::vector<absl::string_view>& authorization) const;

  // ---- one query: decode, resolve against the cache, check the answer
  // fits a message.
  absl::StatusOr<QueryJob> PrepareQuery(const v1::QueryRequest& req, RequestInfo* info);

  // ---- streamed-upload buffer budget (--max-upload-buffer-bytes).
  // ResourceExhausted when `bytes` more would pass it.
  absl::Status ReserveUploadBytes(int64_t bytes);
  void ReleaseUploadBytes(int64_t bytes);

  // ---- bookkeeping
  void RecordRpc(const char* rpc, const std::string& peer, const absl::Status& st, double seconds,
                 const std::string& fields);
  void RecordQuery(const RequestInfo& info, const absl::Status& st, const QueryOutput* out,
                   double total_seconds);
  void Log(const char* rpc, const std::string& peer, const absl::Status& st, double seconds,
           const std::string& fields) const;
  ServerFacts Facts() const;

  // ---- live streams, so a drain can reach them
  void RegisterStream(DrainableStream* s);
  void UnregisterStream(DrainableStream* s);
  void DrainStreams();
  // Every RPC reactor counts itself in and out, so a drain can wait for the
  // work in flight before gRPC's own shutdown (which cancels streams on some
  // transports).
  void RpcStarted();
  void RpcDone();
  bool WaitRpcsDone(Clock::time_point deadline);
  // True when every stream has finished before `deadline`.
  bool WaitStreamsGone(Clock::time_point deadline);

 private:
  std::atomic<int64_t> upload_bytes_{0};
  std::mutex streams_mu_;
  std::condition_variable streams_cv_;
  std::set<DrainableStream*> streams_;
  int64_t active_rpcs_ = 0;
};

}  // namespace scn::service
