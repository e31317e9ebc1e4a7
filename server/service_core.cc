#include "server/service_core.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "spdlog/spdlog.h"

namespace scn::service {
namespace {

std::string CodeName(const absl::Status& s) { return absl::StatusCodeToString(s.code()); }

bool ConstantTimeEquals(absl::string_view a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < b.size(); ++i)
    diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]);
  return diff == 0;
}

}  // namespace

Clock::time_point SteadyDeadline(std::chrono::system_clock::time_point deadline) {
  const auto now_sys = std::chrono::system_clock::now();
  if (deadline - now_sys > std::chrono::hours(24 * 365)) return Clock::time_point::max();
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(deadline - now_sys);
}

Core::Core(ServerConfig cfg)
    : config(std::move(cfg)),
      batch_rows(metrics.Histogram("scn_batch_rows", "pose rows per engine call",
                                   ExponentialBuckets(1, 4, 10))),
      batch_requests(metrics.Histogram("scn_batch_requests",
                                       "requests merged into one engine call",
                                       ExponentialBuckets(1, 2, 9))),
      engine_seconds(
          metrics.Histogram("scn_engine_seconds", "time per engine call", LatencyBuckets())),
      queue_seconds(metrics.Histogram("scn_query_queue_seconds",
                                      "time a query waited in the batcher", LatencyBuckets())),
      compute_seconds(metrics.Histogram("scn_query_compute_seconds",
                                        "engine time of the call a query was part of",
                                        LatencyBuckets())),
      streams_active(metrics.Gauge("scn_streams_active", "StreamQuery streams open now")),
      upload_buffer_bytes(metrics.Gauge("scn_upload_buffer_bytes",
                                        "bytes buffered by open streamed uploads")),
      store(config,
            [this](const char* kind, double seconds) {
              metrics
                  .Histogram("scn_encode_seconds", "encode time per upload", LatencyBuckets(),
                             {{"kind", kind}})
                  .Observe(seconds);
            }),
      executor([this](int64_t rows, int jobs, double seconds) {
        batch_rows.Observe(static_cast<double>(rows));
        batch_requests.Observe(jobs);
        engine_seconds.Observe(seconds);
      }),
      started(Clock::now()) {}

absl::Status Core::CheckAuth(const std::vector<absl::string_view>& authorization) const {
  if (config.auth_token.empty()) return absl::OkStatus();
  const std::string expected = "Bearer " + config.auth_token;
  for (absl::string_view v : authorization)
    if (ConstantTimeEquals(v, expected)) return absl::OkStatus();
  return absl::UnauthenticatedError(
      "missing or wrong bearer token: send metadata 'authorization: Bearer <token>'");
}

absl::StatusOr<QueryJob> Core::PrepareQuery(const v1::QueryRequest& req, RequestInfo* info) {
  SCN_ASSIGN_OR_RETURN(QuerySpec spec, DecodeQuery(req, config, info));
  return store.Resolve(spec, &info->threshold);
}

absl::Status Core::ReserveUploadBytes(int64_t bytes) {
  const int64_t before = upload_bytes_.fetch_add(bytes);
  if (before + bytes > config.max_upload_buffer_bytes) {
    upload_bytes_.fetch_sub(bytes);
    return absl::ResourceExhaustedError(absl::StrFormat(
        "streamed uploads already buffer %d bytes; this server holds at most %d "
        "(--max-upload-buffer-bytes): retry later",
        before, config.max_upload_buffer_bytes));
  }
  upload_buffer_bytes.Increment(static_cast<double>(bytes));
  return absl::OkStatus();
}

void Core::ReleaseUploadBytes(int64_t bytes) {
  if (bytes == 0) return;
  upload_bytes_.fetch_sub(bytes);
  upload_buffer_bytes.Decrement(static_cast<double>(bytes));
}

void Core::RecordRpc(const char* rpc, const std::string& peer, const absl::Status& st,
                     double seconds, const std::string& fields) {
  metrics
      .Counter("scn_rpc_requests_total", "RPCs finished, by method and status code",
               {{"rpc", rpc}, {"code", CodeName(st)}})
      .Increment();
  metrics
      .Histogram("scn_rpc_latency_seconds", "RPC latency by method", LatencyBuckets(),
                 {{"rpc", rpc}})
      .Observe(seconds);
  Log(rpc, peer, st, seconds, fields);
}

void Core::RecordQuery(const RequestInfo& info, const absl::Status& st, const QueryOutput* out,
                       double total_seconds) {
  const char* kind = info.Kind();
  metrics
      .Counter("scn_query_requests_total", "query requests (unary and streamed), by status",
               {{"kind", kind}, {"code", CodeName(st)}})
      .Increment();
  metrics
      .Histogram("scn_query_latency_seconds", "query latency, receipt to response",
                 LatencyBuckets(), {{"kind", kind}})
      .Observe(total_seconds);
  if (st.ok() && out != nullptr) {
    metrics.Counter("scn_query_rows_total", "poses or configurations answered", {{"kind", kind}})
        .Increment(static_cast<double>(info.n));
    queue_seconds.Observe(out->queue_seconds);
    compute_seconds.Observe(out->compute_seconds);
  }
}

void Core::Log(const char* rpc, const std::string& peer, const absl::Status& st, double seconds,
               const std::string& fields) const {
  if (st.ok()) {
    if (config.log_requests)
      spdlog::info("rpc={} code=OK us={} peer={} {}", rpc, Micros(seconds), peer, fields);
  } else if (st.code() == absl::StatusCode::kInternal) {
    spdlog::error("rpc={} code={} us={} peer={} {} msg=\"{}\"", rpc, CodeName(st),
                  Micros(seconds), peer, fields, std::string(st.message()));
  } else {
    spdlog::info("rpc={} code={} us={} peer={} {} msg=\"{}\"", rpc, CodeName(st), Micros(seconds),
                 peer, fields, std::string(st.message()));
  }
}

ServerFacts Core::Facts() const {
  ServerFacts f;
  f.config = &config;
  f.checkers = &store.checkers();
  f.cache = store.cache_stats();
  f.grpc_version = grpc_version;
  f.tls = tls;
  f.uptime_seconds = SecondsSince(started);
  return f;
}

void Core::RegisterStream(DrainableStream* s) {
  std::lock_guard<std::mutex> lock(streams_mu_);
  streams_.insert(s);
  streams_active.Set(static_cast<double>(streams_.size()));
}

void Core::UnregisterStream(DrainableStream* s) {
  std::lock_guard<std::mutex> lock(streams_mu_);
  streams_.erase(s);
  streams_active.Set(static_cast<double>(streams_.size()));
  streams_cv_.notify_all();
}

void Core::DrainStreams() {
  // Under the lock: a stream cannot be deleted while it is in the set (its
  // OnDone unregisters first), and BeginDrain never finishes inline.
  std::lock_guard<std::mutex> lock(streams_mu_);
  for (DrainableStream* s : streams_) s->BeginDrain();
}

void Core::RpcStarted() {
  std::lock_guard<std::mutex> lock(streams_mu_);
  ++active_rpcs_;
}

void Core::RpcDone() {
  std::lock_guard<std::mutex> lock(streams_mu_);
  --active_rpcs_;
  streams_cv_.notify_all();
}

bool Core::WaitRpcsDone(Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(streams_mu_);
  return streams_cv_.wait_until(lock, deadline, [this] { return active_rpcs_ == 0; });
}

bool Core::WaitStreamsGone(Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(streams_mu_);
  return streams_cv_.wait_until(lock, deadline, [this] { return streams_.empty(); });
}

}  // namespace scn::service
