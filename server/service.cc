// The collision service's wiring: the raw callback service that hands each
// RPC to its reactor, and CollisionServer::Start (checkers, batcher, upload
// pool, metrics, gRPC with its transport limits) and Shutdown (the drain).
#include "server/service.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/file_io.h"
#include "core/common/status.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "scn/collision/v1/collision_service.grpc.pb.h"
#include "server/checker_params.h"
#include "server/metrics_http.h"
#include "server/reactors.h"
#include "server/service_core.h"
#include "spdlog/spdlog.h"

#ifndef SCN_VERSION
#define SCN_VERSION "0.0.0"
#endif

namespace scn::service {
namespace {

constexpr char kServiceName[] = "scn.collision.v1.CollisionService";

using RawService = v1::CollisionService::WithRawCallbackMethod_UploadScene<
    v1::CollisionService::WithRawCallbackMethod_UploadSceneStream<
        v1::CollisionService::WithRawCallbackMethod_UploadObject<
            v1::CollisionService::WithRawCallbackMethod_UploadObjectStream<
                v1::CollisionService::WithRawCallbackMethod_StreamQuery<
                    v1::CollisionService::WithRawCallbackMethod_Query<
                        v1::CollisionService::WithRawCallbackMethod_Release<
                            v1::CollisionService::WithRawCallbackMethod_GetServerInfo<
                                v1::CollisionService::Service>>>>>>>>;

// Per-connection HTTP/2 limits and the keepalive policy: gRPC 1.51 predates
// the rapid-reset mitigations, so a connection may hold only so many open
// streams, and pings are bounded both ways.
void AddTransportLimits(const ServerConfig& config, grpc::ServerBuilder* builder) {
  builder->AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, config.max_concurrent_streams);
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS,
                              static_cast<int>(config.keepalive_time_ms));
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                              static_cast<int>(config.keepalive_timeout_ms));
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                              static_cast<int>(config.min_client_ping_ms));
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
}

// A query needs its scene and its object in the cache at once; a budget
// below the smallest such pair for some checker makes every query fail.
absl::Status CheckCacheHoldsAQuery(const Core& core) {
  for (const auto& [name, c] : core.store.checkers()) {
    const Vec3 centre = 0.5 * (c->caps.volume_M.min + c->caps.volume_M.max);
    const float scene_point[3] = {static_cast<float>(centre.x()), static_cast<float>(centre.y()),
                                  static_cast<float>(centre.z())};
    const float object_point[3] = {0, 0, 0};
    auto scene = c->checker->EncodeScene(scene_point, 1);
    auto object = c->checker->EncodeObject(object_point, 1);
    if (!scene.ok() || !object.ok()) continue;  // no smallest encoding to measure
    const int64_t need = static_cast<int64_t>((*scene)->bytes() + (*object)->bytes() +
                                              2 * sizeof(CacheEntry));
    if (core.config.cache_bytes < need)
      return absl::InvalidArgumentError(absl::StrFormat(
          "--cache-bytes %d cannot hold one scene and one object of checker '%s' (%d bytes at "
          "the least): no query could succeed",
          core.config.cache_bytes, name, need));
  }
  return absl::OkStatus();
}

}  // namespace

class CollisionServiceImpl final : public RawService {
 public:
  explicit CollisionServiceImpl(Core* core) : core_(core) {}

  grpc::ServerUnaryReactor* UploadScene(grpc::CallbackServerContext* ctx,
                                        const grpc::ByteBuffer* req,
                                        grpc::ByteBuffer* resp) override {
    return NewUploadReactor(core_, ctx, /*scene=*/true, req, resp);
  }
  grpc::ServerReadReactor<grpc::ByteBuffer>* UploadSceneStream(grpc::CallbackServerContext* ctx,
                                                               grpc::ByteBuffer* resp) override {
    return NewUploadStreamReactor(core_, ctx, /*scene=*/true, resp);
  }
  grpc::ServerUnaryReactor* UploadObject(grpc::CallbackServerContext* ctx,
                                         const grpc::ByteBuffer* req,
                                         grpc::ByteBuffer* resp) override {
    return NewUploadReactor(core_, ctx, /*scene=*/false, req, resp);
  }
  grpc::ServerReadReactor<grpc::ByteBuffer>* UploadObjectStream(grpc::CallbackServerContext* ctx,
                                                                grpc::ByteBuffer* resp) override {
    return NewUploadStreamReactor(core_, ctx, /*scene=*/false, resp);
  }
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* StreamQuery(
      grpc::CallbackServerContext* ctx) override {
    return NewStreamQueryReactor(core_, ctx);
  }
  grpc::ServerUnaryReactor* Query(grpc::CallbackServerContext* ctx, const grpc::ByteBuffer* req,
                                  grpc::ByteBuffer* resp) override {
    return NewQueryReactor(core_, ctx, req, resp);
  }
  grpc::ServerUnaryReactor* Release(grpc::CallbackServerContext* ctx, const grpc::ByteBuffer* req,
                                    grpc::ByteBuffer* resp) override {
    return NewReleaseReactor(core_, ctx, req, resp);
  }
  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* ctx,
                                          const grpc::ByteBuffer* req,
                                          grpc::ByteBuffer* resp) override {
    return NewServerInfoReactor(core_, ctx, req, resp);
  }

 private:
  Core* core_;
};

class CollisionServer::Impl {
 public:
  std::unique_ptr<Core> core;
  std::unique_ptr<CollisionServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<MetricsHttpServer> http;
  int port = 0;

  std::mutex shutdown_mu;
  std::condition_variable shutdown_cv;
  bool shutdown_started = false;
  bool shutdown_done = false;
};

namespace {

// A TLS file named by a flag; a missing or unreadable one is a bad flag.
absl::StatusOr<std::string> ReadFlagFile(const std::string& path, const char* what) {
  auto bytes = ReadFile(path);
  if (!bytes.ok())
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read ", what, ": ", bytes.status().message()));
  return bytes;
}

// host:port, [v6]:port or :port.
absl::Status SplitHostPort(const std::string& addr, std::string* host, int* port) {
  const size_t colon = addr.rfind(':');
  if (colon == std::string::npos)
    return absl::InvalidArgumentError(absl::StrCat("address '", addr, "' has no :port"));
  *host = addr.substr(0, colon);
  if (host->size() >= 2 && host->front() == '[' && host->back() == ']')
    *host = host->substr(1, host->size() - 2);
  const std::string p = addr.substr(colon + 1);
  char* end = nullptr;
  const long v = std::strtol(p.c_str(), &end, 10);
  if (p.empty() || *end != '\0' || v < 0 || v > 65535)
    return absl::InvalidArgumentError(absl::StrCat("address '", addr, "' has a bad port"));
  *port = static_cast<int>(v);
  return absl::OkStatus();
}

}  // namespace

CollisionServer::CollisionServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

CollisionServer::~CollisionServer() {
  Shutdown(std::chrono::milliseconds(0), std::chrono::milliseconds(0));
}

absl::StatusOr<std::unique_ptr<CollisionServer>> CollisionServer::Start(
    ServerConfig config, const checkers::CheckerCatalogue& registry) {
  SCN_RETURN_IF_ERROR(FinalizeConfig(&config));
  auto impl = std::make_unique<Impl>();
  impl->core = std::make_unique<Core>(config);
  Core& core = *impl->core;

  // Checkers.
  SCN_ASSIGN_OR_RETURN(const CheckerRequests requests, ResolveCheckerParams(config, registry));
  // The Panda's link shapes, shared by every checker's robot adapter.
  auto robot_links = panda::LinkCollisionModel::BuiltIn();
  if (config.robot && !config.robot_meshes.empty()) {
    auto loaded_links = panda::LinkCollisionModel::LoadMeshDirectory(config.robot_meshes);
    if (!loaded_links.ok())
      return absl::Status(loaded_links.status().code(),
                          absl::StrCat("--robot-meshes: ", loaded_links.status().message()));
    robot_links = *std::move(loaded_links);
  }
  for (const std::string& name : config.checkers) {
    if (core.store.HasChecker(name)) continue;
    auto created = registry.Create(name, requests.params.at(name), requests.env);
    if (!created.ok())
      return absl::Status(created.status().code(), absl::StrCat("loading checker '", name,
                                                                "': ", created.status().message()));
    auto loaded = std::make_shared<LoadedChecker>();
    loaded->name = name;
    loaded->description = registry.Description(name);
    loaded->metadata = created->metadata;
    CheckerLimits limits;
    limits.max_cloud_points = std::max<int64_t>(config.max_cloud_points, 1 << 16);
    limits.max_poses_per_call =
        std::max({config.max_poses_per_request, config.max_batch_poses,
                  config.max_configs_per_request * (panda::kNumLearnedLinks + 1)});
    created->checker->set_limits(limits);
    loaded->caps = created->checker->capabilities();
    loaded->checker = std::move(created->checker);
    if (config.robot) {
      auto robot = RobotCollisionChecker::Create(loaded->checker, robot_links,
                                                 config.robot_points_per_link);
      if (robot.ok())
        loaded->robot = *std::move(robot);
      else
        spdlog::warn("checker {}: robot queries disabled: {}", name,
                     std::string(robot.status().message()));
    }
    spdlog::info("checker {} loaded: exact={} probabilistic={} threshold={} robot={}", name,
                 loaded->caps.exact, loaded->caps.probabilistic, loaded->caps.default_threshold,
                 loaded->robot != nullptr);
    core.store.AddChecker(std::move(loaded));
  }

  SCN_RETURN_IF_ERROR(CheckCacheHoldsAQuery(core));

  BatcherOptions bo;
  bo.workers = config.workers;
  bo.max_batch_rows = config.max_batch_poses;
  bo.max_delay_us = config.max_batch_delay_us;
  bo.max_queued_jobs = config.max_queued_requests;
  bo.max_queued_rows = config.max_queued_poses;
  bo.wait_when_idle = config.batch_wait_when_idle;
  Core* core_ptr = &core;
  core.batcher = std::make_unique<Batcher>(
      bo, [core_ptr](std::vector<QueryJob>* jobs) { core_ptr->executor.Run(jobs); });
  core.uploads = std::make_unique<TaskPool>(config.upload_workers, config.max_queued_uploads);

  // Metrics read at scrape time.
  ServiceMetrics& m = core.metrics;
  constexpr auto kCounter = prometheus::MetricType::Counter;
  constexpr auto kGauge = prometheus::MetricType::Gauge;
  auto cache_stat = [core_ptr](int64_t CacheStats::*field) {
    return [core_ptr, field] { return static_cast<double>(core_ptr->store.cache_stats().*field); };
  };
  m.AddCallback("scn_cache_hits_total", "encoding cache lookups that found the id", kCounter,
                cache_stat(&CacheStats::hits));
  m.AddCallback("scn_cache_misses_total", "encoding cache lookups that did not", kCounter,
                cache_stat(&CacheStats::misses));
  m.AddCallback("scn_cache_evictions_total", "entries evicted for the byte budget", kCounter,
                cache_stat(&CacheStats::evictions));
  m.AddCallback("scn_cache_evicted_bytes_total", "bytes evicted", kCounter,
                cache_stat(&CacheStats::evicted_bytes));
  m.AddCallback("scn_cache_releases_total", "entries dropped by Release", kCounter,
                cache_stat(&CacheStats::releases));
  m.AddCallback("scn_cache_bytes", "bytes held by the encoding cache", kGauge,
                cache_stat(&CacheStats::bytes));
  m.AddCallback("scn_cache_entries", "entries in the encoding cache", kGauge,
                cache_stat(&CacheStats::entries));
  m.AddCallback("scn_cache_budget_bytes", "encoding cache budget", kGauge,
                cache_stat(&CacheStats::budget_bytes));
  m.AddCallback("scn_queue_requests", "query requests waiting in the batcher", kGauge,
                [core_ptr] { return static_cast<double>(core_ptr->batcher->queued_jobs()); });
  m.AddCallback("scn_queue_rows", "pose rows waiting in the batcher", kGauge,
                [core_ptr] { return static_cast<double>(core_ptr->batcher->queued_rows()); });
  m.AddCallback("scn_serving", "1 while serving, 0 once draining", kGauge,
                [core_ptr] { return core_ptr->serving.load() ? 1.0 : 0.0; });
  m.AddCallback("process_resident_memory_bytes", "resident memory", kGauge, [] {
    std::ifstream statm("/proc/self/statm");
    double pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * static_cast<double>(::sysconf(_SC_PAGESIZE));
  });
  m.Gauge("scn_build_info", "build facts", {{"version", SCN_VERSION}, {"grpc", grpc::Version()}})
      .Set(1);

  // gRPC.
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!config.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl(
        config.tls_client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                     : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    SCN_ASSIGN_OR_RETURN(std::string cert, ReadFlagFile(config.tls_cert, "--tls-cert"));
    SCN_ASSIGN_OR_RETURN(std::string key, ReadFlagFile(config.tls_key, "--tls-key"));
    ssl.pem_key_cert_pairs.push_back({key, cert});
    if (!config.tls_client_ca.empty()) {
      SCN_ASSIGN_OR_RETURN(ssl.pem_root_certs,
                           ReadFlagFile(config.tls_client_ca, "--tls-client-ca"));
    }
    creds = grpc::SslServerCredentials(ssl);
    core.tls = true;
  } else {
    creds = grpc::InsecureServerCredentials();
  }
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  impl->service = std::make_unique<CollisionServiceImpl>(&core);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, creds, &impl->port);
  builder.RegisterService(impl->service.get());
  builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(config.max_message_bytes));
  AddTransportLimits(config, &builder);
  impl->server = builder.BuildAndStart();
  if (impl->server == nullptr || impl->port == 0)
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", config.listen, " (address in use or invalid?)"));
  if (auto* health = impl->server->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus(kServiceName, true);
  }

  int metrics_port = -1;
  if (!config.metrics_listen.empty()) {
    std::string host;
    int port = 0;
    SCN_RETURN_IF_ERROR(SplitHostPort(config.metrics_listen, &host, &port));
    MetricsHttpOptions http_options;
    http_options.max_connections = config.metrics_max_connections;
    http_options.request_timeout_ms = config.metrics_request_timeout_ms;
    auto http = MetricsHttpServer::Start(
        host, port, http_options, [core_ptr] { return core_ptr->metrics.Render(); },
        [core_ptr] { return core_ptr->serving.load(); });
    if (!http.ok()) {
      impl->server->Shutdown();
      return http.status();
    }
    impl->http = std::move(*http);
    metrics_port = impl->http->port();
  }

  core.grpc_version = grpc::Version();
  if (!config.port_file.empty()) {
    // Launchers poll for this file: written atomically, so they never read half of it.
    const absl::Status written = WriteFileAtomic(
        config.port_file, absl::StrCat("grpc=", impl->port, "\nmetrics=", metrics_port, "\n"));
    if (!written.ok()) {
      impl->server->Shutdown();
      return written;
    }
  }
  spdlog::info("listening: grpc={} port={} metrics_port={} tls={} auth={} checkers={} default={}",
               config.listen, impl->port, metrics_port, core.tls, !config.auth_token.empty(),
               absl::StrJoin(config.checkers, ","), config.default_checker);
  return std::unique_ptr<CollisionServer>(new CollisionServer(std::move(impl)));
}

int CollisionServer::port() const { return impl_->port; }
int CollisionServer::metrics_port() const { return impl_->http ? impl_->http->port() : -1; }

std::shared_ptr<grpc::Channel> CollisionServer::InProcessChannel() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  return impl_->server->InProcessChannel(args);
}

std::string CollisionServer::RenderMetrics() const { return impl_->core->metrics.Render(); }
CacheStats CollisionServer::cache_stats() const { return impl_->core->store.cache_stats(); }
bool CollisionServer::serving() const { return impl_->core->serving.load(); }

void CollisionServer::Shutdown() {
  Shutdown(std::chrono::milliseconds(impl_->core->config.drain_grace_ms),
           std::chrono::milliseconds(impl_->core->config.shutdown_timeout_ms));
}

void CollisionServer::Shutdown(std::chrono::milliseconds grace, std::chrono::milliseconds timeout) {
  {
    std::unique_lock<std::mutex> lock(impl_->shutdown_mu);
    if (impl_->shutdown_started) {
      impl_->shutdown_cv.wait(lock, [this] { return impl_->shutdown_done; });
      return;
    }
    impl_->shutdown_started = true;
  }
  Core& core = *impl_->core;
  const Clock::time_point t0 = Clock::now();
  core.serving.store(false);
  if (auto* health = impl_->server->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  spdlog::info(
      "shutdown: health NOT_SERVING; answering for {} ms more, then draining "
      "(timeout {} ms)",
      grace.count(), timeout.count());
  if (grace.count() > 0) std::this_thread::sleep_for(grace);
  core.draining.store(true);
  core.DrainStreams();
  // Let what is in flight finish (drained streams close themselves), then
  // gRPC's shutdown refuses new RPCs and cancels anything left at the
  // deadline.
  const Clock::time_point deadline = Clock::now() + timeout;
  Clock::time_point grpc_deadline = deadline;
  if (core.WaitRpcsDone(deadline)) {
    // Every RPC has been answered; what gRPC may still hold are finished
    // calls whose clients keep the stream open, so do not wait for them.
    grpc_deadline = std::min(deadline, Clock::now() + std::chrono::milliseconds(250));
  } else {
    spdlog::warn("shutdown: RPCs still running after {} ms; cancelling them", timeout.count());
  }
  impl_->server->Shutdown(std::chrono::system_clock::now() +
                          std::max(Clock::duration::zero(), grpc_deadline - Clock::now()));
  if (!core.WaitStreamsGone(Clock::now() + std::chrono::seconds(2)))
    spdlog::warn("shutdown: some streams did not finish");
  core.batcher->Stop();
  core.uploads->Stop();
  if (impl_->http) impl_->http->Stop();
  impl_->server->Wait();
  spdlog::info("shutdown: done in {} ms", Micros(SecondsSince(t0)) / 1000);
  {
    std::lock_guard<std::mutex> lock(impl_->shutdown_mu);
    impl_->shutdown_done = true;
  }
  impl_->shutdown_cv.notify_all();
}

void CollisionServer::Wait() {
  std::unique_lock<std::mutex> lock(impl_->shutdown_mu);
  impl_->shutdown_cv.wait(lock, [this] { return impl_->shutdown_done; });
}

}  // namespace scn::service
