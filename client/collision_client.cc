#include "client/collision_client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstring>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "core/common/file_io.h"
#include "core/common/status.h"
#include "core/geometry/pose_rows.h"
#include "scn/collision/v1/collision_service.grpc.pb.h"
#include "scn/health/v1/health.grpc.pb.h"

namespace scn::client {
namespace {

namespace v1 = ::scn::collision::v1;
namespace health = ::grpc::health::v1;

absl::Status FromGrpc(const grpc::Status& s) {
  if (s.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

void AddPose(const Pose& X, google::protobuf::RepeatedField<float>* out) {
  float row[12];
  PoseToRow12(X, row);
  out->Add(row, row + 12);
}

int64_t MicrosBetween(std::chrono::steady_clock::time_point a,
                      std::chrono::steady_clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::microseconds>(b - a).count();
}

void FillTiming(const v1::Timing& t, QueryTiming* out) {
  out->queue_us = t.queue_us();
  out->compute_us = t.compute_us();
  out->batch_rows = t.batch_rows();
  out->batch_requests = t.batch_requests();
  out->kinematics_us = t.kinematics_us();
  out->scoring_us = t.scoring_us();
}

void FillQuery(const v1::QueryResponse& r, QueryResult* out) {
  *out = QueryResult();
  out->request_id = r.request_id();
  if (r.status_code() != 0)
    out->status = absl::Status(static_cast<absl::StatusCode>(r.status_code()), r.status_message());
  out->probabilities.assign(r.probabilities().begin(), r.probabilities().end());
  out->collision.assign(r.collision().begin(), r.collision().end());
  out->out_of_volume.assign(r.out_of_volume().begin(), r.out_of_volume().end());
  out->self_collision.assign(r.self_collision().begin(), r.self_collision().end());
  out->within_limits.assign(r.within_limits().begin(), r.within_limits().end());
  out->num_links = r.num_links();
  out->link_probabilities.assign(r.link_probabilities().begin(), r.link_probabilities().end());
  out->link_out_of_volume.assign(r.link_out_of_volume().begin(), r.link_out_of_volume().end());
  out->threshold = r.threshold();
  FillTiming(r.timing(), &out->timing);
}

void BuildPoseRequest(uint64_t id, const std::string& scene, const std::string& object,
                      const float* poses, int64_t n, std::optional<float> threshold,
                      v1::QueryRequest* req) {
  req->set_request_id(id);
  req->set_scene_id(scene);
  if (threshold) req->set_threshold(*threshold);
  v1::PoseQuery* q = req->mutable_poses();
  q->set_object_id(object);
  if (n > 0) q->mutable_poses()->Add(poses, poses + 12 * n);
}

void BuildRobotRequest(uint64_t id, const std::string& scene, const RobotQuery& rq,
                       std::optional<float> threshold, v1::QueryRequest* req) {
  req->set_request_id(id);
  req->set_scene_id(scene);
  if (threshold) req->set_threshold(*threshold);
  v1::RobotQuery* q = req->mutable_robot();
  q->mutable_joints()->Add(rq.joints.begin(), rq.joints.end());
  q->mutable_openings()->Add(rq.openings.begin(), rq.openings.end());
  if (rq.X_WB) AddPose(*rq.X_WB, q->mutable_x_wb());
  if (!rq.attached_object_id.empty()) {
    q->set_attached_object_id(rq.attached_object_id);
    AddPose(rq.X_HO, q->mutable_x_ho());
  }
  q->set_skip_self_collision(!rq.self_collision);
  q->set_return_links(rq.return_links);
}

// The request straight from the caller's arrays: one block copy per packed
// field, no per-element work.
void BuildTrajectoryRequest(uint64_t id, const std::string& scene, const TrajectoryRequest& tq,
                            std::optional<float> threshold, v1::QueryRequest* req) {
  req->set_request_id(id);
  req->set_scene_id(scene);
  if (threshold) req->set_threshold(*threshold);
  const RobotTrajectories& t = tq.rollouts;
  v1::TrajectoryQuery* q = req->mutable_trajectory();
  int64_t rows = 0;
  for (int64_t r = 0; r < t.num_rollouts; ++r) rows += 1 + t.waypoint_counts[r];
  if (t.num_rollouts > 0) {
    q->mutable_waypoint_counts()->Add(t.waypoint_counts, t.waypoint_counts + t.num_rollouts);
    q->mutable_joints()->Add(t.joints, t.joints + 7 * rows);
  }
  q->set_checks_per_segment(t.checks_per_segment);
  q->set_opening(static_cast<float>(t.opening));
  if (tq.X_WB) AddPose(*tq.X_WB, q->mutable_x_wb());
  if (!tq.attached_object_id.empty()) {
    q->set_attached_object_id(tq.attached_object_id);
    AddPose(t.X_HO, q->mutable_x_ho());
  }
  q->set_skip_self_collision(!t.self_collision);
  q->set_return_step_probabilities(t.return_step_probabilities);
}

void FillTrajectories(const v1::QueryResponse& r, TrajectoryQueryResult* out) {
  *out = TrajectoryQueryResult();
  out->request_id = r.request_id();
  out->threshold = r.threshold();
  const v1::TrajectoryAnswer& a = r.trajectory();
  out->first_collision.assign(a.first_collision().begin(), a.first_collision().end());
  out->cause.assign(a.cause().begin(), a.cause().end());
  out->max_probability.assign(a.max_probability().begin(), a.max_probability().end());
  out->step_probabilities.assign(a.step_probabilities().begin(), a.step_probabilities().end());
  out->checks_scored = a.checks_scored();
  FillTiming(r.timing(), &out->timing);
  out->kinematics_seconds = 1e-6 * static_cast<double>(r.timing().kinematics_us());
  out->scoring_seconds = 1e-6 * static_cast<double>(r.timing().scoring_us());
}

void FillUpload(const v1::UploadResponse& r, UploadResult* out) {
  out->id = r.id();
  out->cache_hit = r.cache_hit();
  out->checker = r.info().checker();
  out->points_in = r.info().points_in();
  out->points_kept = r.info().points_kept();
  out->points_outside = r.info().points_outside();
  out->encode_seconds = r.info().encode_seconds();
  out->bytes = r.info().bytes();
  if (r.info().centroid_o_size() == 3)
    out->centroid_O = Vec3(r.info().centroid_o(0), r.info().centroid_o(1), r.info().centroid_o(2));
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ClientOptions& options,
                                                           int channel_index) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  // Distinct arguments give each channel its own connection.
  args.SetInt("scn.channel_index", channel_index);
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  // Reconnect on the same schedule as the call retries, so a restarted
  // server is found again within the retry budget (gRPC's default first
  // reconnect waits a second).
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS,
              static_cast<int>(std::max<int64_t>(options.initial_backoff.count(), 10)));
  // Despite its name, gRPC reads this as the time one connection attempt
  // (TCP connect and HTTP/2 handshake) may take. Set equal to the 50 ms
  // backoff, it abandoned handshakes after 100 ms on a loaded machine
  // ("tcp handshaker shutdown"), so it has its own, generous option.
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS,
              static_cast<int>(std::clamp<int64_t>(options.connect_timeout.count(), 100, INT_MAX)));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS,
              static_cast<int>(std::max<int64_t>(options.max_backoff.count(), 10)));
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca_file.empty()) {
      auto ca = ReadFile(options.tls_ca_file);
      if (!ca.ok()) return ca.status();
      ssl.pem_root_certs = *ca;
    }
    if (!options.tls_cert_file.empty()) {
      auto cert = ReadFile(options.tls_cert_file);
      if (!cert.ok()) return cert.status();
      auto key = ReadFile(options.tls_key_file);
      if (!key.ok()) return key.status();
      ssl.pem_cert_chain = *cert;
      ssl.pem_private_key = *key;
    }
    if (!options.tls_server_name.empty()) args.SetSslTargetNameOverride(options.tls_server_name);
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  return grpc::CreateCustomChannel(options.target, creds, args);
}

struct CollisionClient::Impl {
  ClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::CollisionService::Stub> stub;
  std::unique_ptr<health::Health::Stub> health;

  void Prepare(grpc::ClientContext* ctx) const {
    if (!options.auth_token.empty())
      ctx->AddMetadata("authorization", "Bearer " + options.auth_token);
    if (!options.route_key.empty()) ctx->AddMetadata("x-scn-route-key", options.route_key);
  }

  // Runs call(ctx) until it returns anything but UNAVAILABLE, the attempts
  // run out or the overall deadline would pass during the backoff.
  template <typename Call>
  absl::Status WithRetries(Call&& call) const {
    const auto deadline = std::chrono::system_clock::now() + options.deadline;
    double backoff_ms = static_cast<double>(options.initial_backoff.count());
    thread_local std::mt19937_64 rng(std::random_device{}());
    for (int attempt = 1;; ++attempt) {
      grpc::ClientContext ctx;
      ctx.set_deadline(deadline);
      Prepare(&ctx);
      const grpc::Status st = call(&ctx);
      if (st.error_code() != grpc::StatusCode::UNAVAILABLE || attempt >= options.max_attempts)
        return FromGrpc(st);
      const double sleep_ms = backoff_ms * std::uniform_real_distribution<double>(0.5, 1.0)(rng);
      const auto wake = std::chrono::system_clock::now() +
                        std::chrono::microseconds(static_cast<int64_t>(sleep_ms * 1000));
      if (wake >= deadline) return FromGrpc(st);
      std::this_thread::sleep_until(wake);
      backoff_ms = std::min(backoff_ms * options.backoff_multiplier,
                            static_cast<double>(options.max_backoff.count()));
    }
  }

  template <typename Request>
  absl::StatusOr<UploadResult> Upload(bool scene, const float* cloud, int64_t n, const Pose* X_WM,
                                      const std::string& checker) {
    v1::UploadResponse resp;
    absl::Status st;
    const int64_t chunk = std::max<int64_t>(1, options.stream_chunk_points);
    auto header = [&](Request* req) {
      req->set_checker(checker);
      if constexpr (std::is_same_v<Request, v1::UploadSceneRequest>) {
        if (X_WM != nullptr) AddPose(*X_WM, req->mutable_x_wm());
      }
    };
    if (n <= chunk) {
      Request req;
      header(&req);
      if (n > 0) req.mutable_points()->Add(cloud, cloud + 3 * n);
      st = WithRetries([&](grpc::ClientContext* ctx) {
        if constexpr (std::is_same_v<Request, v1::UploadSceneRequest>)
          return stub->UploadScene(ctx, req, &resp);
        else
          return stub->UploadObject(ctx, req, &resp);
      });
    } else {
      st = WithRetries([&](grpc::ClientContext* ctx) {
        std::unique_ptr<grpc::ClientWriter<Request>> writer;
        if constexpr (std::is_same_v<Request, v1::UploadSceneRequest>)
          writer = stub->UploadSceneStream(ctx, &resp);
        else
          writer = stub->UploadObjectStream(ctx, &resp);
        for (int64_t start = 0; start < n; start += chunk) {
          Request req;
          if (start == 0) {
            header(&req);
            req.set_total_points(n);
          }
          const int64_t m = std::min(chunk, n - start);
          req.mutable_points()->Add(cloud + 3 * start, cloud + 3 * (start + m));
          if (!writer->Write(req)) break;  // the server ended it; Finish says why
        }
        writer->WritesDone();
        return writer->Finish();
      });
    }
    (void)scene;
    if (!st.ok()) return st;
    UploadResult out;
    FillUpload(resp, &out);
    return out;
  }
};

absl::StatusOr<std::unique_ptr<CollisionClient>> CollisionClient::Connect(
    const ClientOptions& options) {
  auto channel = MakeChannel(options);
  if (!channel.ok()) return channel.status();
  return std::make_unique<CollisionClient>(*channel, options);
}

CollisionClient::CollisionClient(std::shared_ptr<grpc::Channel> channel,
                                 const ClientOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->channel = channel;
  impl_->stub = v1::CollisionService::NewStub(channel);
  impl_->health = health::Health::NewStub(channel);
}

CollisionClient::~CollisionClient() = default;

const ClientOptions& CollisionClient::options() const { return impl_->options; }
std::shared_ptr<grpc::Channel> CollisionClient::channel() const { return impl_->channel; }

absl::StatusOr<UploadResult> CollisionClient::DoUploadScene(const float* cloud_W, int64_t n,
                                                            const Pose* X_WM,
                                                            const std::string& checker) {
  return impl_->Upload<v1::UploadSceneRequest>(true, cloud_W, n, X_WM, checker);
}

absl::StatusOr<UploadResult> CollisionClient::DoUploadObject(const float* cloud_O, int64_t n,
                                                             const std::string& checker) {
  return impl_->Upload<v1::UploadObjectRequest>(false, cloud_O, n, nullptr, checker);
}

absl::StatusOr<QueryResult> CollisionClient::QueryPoses(const std::string& scene_id,
                                                        const std::string& object_id,
                                                        const float* poses_W, int64_t n,
                                                        std::optional<float> threshold,
                                                        uint64_t request_id) {
  if (absl::Status s = CheckArray("QueryPoses", "poses", poses_W, n); !s.ok()) return s;
  v1::QueryRequest req;
  BuildPoseRequest(request_id, scene_id, object_id, poses_W, n, threshold, &req);
  v1::QueryResponse resp;
  absl::Status st = impl_->WithRetries(
      [&](grpc::ClientContext* ctx) { return impl_->stub->Query(ctx, req, &resp); });
  if (!st.ok()) return st;
  QueryResult out;
  FillQuery(resp, &out);
  return out;
}

// One unary Query: the request built, sent with retries, the answer read,
// with the client's own encode and decode times in the answer's timing.
template <typename Result, typename Build, typename Fill>
absl::StatusOr<Result> TimedQuery(CollisionClient::Impl& impl, Build&& build, Fill&& fill) {
  const auto t0 = std::chrono::steady_clock::now();
  v1::QueryRequest req;
  build(&req);
  const auto t1 = std::chrono::steady_clock::now();
  v1::QueryResponse resp;
  absl::Status st = impl.WithRetries(
      [&](grpc::ClientContext* ctx) { return impl.stub->Query(ctx, req, &resp); });
  if (!st.ok()) return st;
  const auto t2 = std::chrono::steady_clock::now();
  Result out;
  SCN_RETURN_IF_ERROR(fill(resp, &out));
  out.timing.client_encode_us = MicrosBetween(t0, t1);
  out.timing.client_decode_us = MicrosBetween(t2, std::chrono::steady_clock::now());
  return out;
}

absl::StatusOr<QueryResult> CollisionClient::QueryRobot(const std::string& scene_id,
                                                        const RobotQuery& query,
                                                        std::optional<float> threshold,
                                                        uint64_t request_id) {
  return TimedQuery<QueryResult>(
      *impl_,
      [&](v1::QueryRequest* req) {
        BuildRobotRequest(request_id, scene_id, query, threshold, req);
      },
      [](const v1::QueryResponse& resp, QueryResult* out) {
        FillQuery(resp, out);
        return absl::OkStatus();
      });
}

absl::StatusOr<TrajectoryQueryResult> CollisionClient::QueryTrajectories(
    const std::string& scene_id, const TrajectoryRequest& query, std::optional<float> threshold,
    uint64_t request_id) {
  return TimedQuery<TrajectoryQueryResult>(
      *impl_,
      [&](v1::QueryRequest* req) {
        BuildTrajectoryRequest(request_id, scene_id, query, threshold, req);
      },
      [&](const v1::QueryResponse& resp, TrajectoryQueryResult* out) {
        if (static_cast<int64_t>(resp.trajectory().first_collision_size()) !=
            query.rollouts.num_rollouts)
          return absl::InternalError(absl::StrCat("QueryTrajectories: the server answered ",
                                                  resp.trajectory().first_collision_size(),
                                                  " rollouts for ", query.rollouts.num_rollouts));
        FillTrajectories(resp, out);
        return absl::OkStatus();
      });
}

absl::StatusOr<TrajectoryQueryResult> CollisionClient::DoQueryTrajectories(
    const std::string& scene_id, const TrajectoryRequest& query, std::optional<float> threshold) {
  return QueryTrajectories(scene_id, query, threshold, 0);
}

absl::StatusOr<QueryResult> CollisionClient::DoQueryPoses(const std::string& scene_id,
                                                          const std::string& object_id,
                                                          const float* poses_W, int64_t n,
                                                          std::optional<float> threshold) {
  return QueryPoses(scene_id, object_id, poses_W, n, threshold, 0);
}

absl::StatusOr<QueryResult> CollisionClient::DoQueryRobot(const std::string& scene_id,
                                                          const RobotQuery& query,
                                                          std::optional<float> threshold) {
  return QueryRobot(scene_id, query, threshold, 0);
}

absl::StatusOr<int> CollisionClient::DoRelease(const std::vector<std::string>& ids,
                                               std::vector<std::string>* not_found) {
  v1::ReleaseRequest req;
  for (const auto& id : ids) req.add_ids(id);
  v1::ReleaseResponse resp;
  absl::Status st = impl_->WithRetries(
      [&](grpc::ClientContext* ctx) { return impl_->stub->Release(ctx, req, &resp); });
  if (!st.ok()) return st;
  if (not_found) not_found->assign(resp.not_found().begin(), resp.not_found().end());
  return resp.released();
}

absl::StatusOr<ServerInfo> CollisionClient::DoGetServerInfo() {
  v1::GetServerInfoRequest req;
  v1::ServerInfo r;
  absl::Status st = impl_->WithRetries(
      [&](grpc::ClientContext* ctx) { return impl_->stub->GetServerInfo(ctx, req, &r); });
  if (!st.ok()) return st;
  ServerInfo out;
  out.server_version = r.server_version();
  out.api_version = r.api_version();
  out.grpc_version = r.grpc_version();
  out.protobuf_version = r.protobuf_version();
  out.default_checker = r.default_checker();
  for (const auto& c : r.checkers()) {
    CheckerSummary s;
    s.name = c.name();
    s.description = c.description();
    s.exact = c.exact();
    s.probabilistic = c.probabilistic();
    s.default_threshold = c.default_threshold();
    s.robot_queries = c.robot_queries();
    s.metadata.insert(c.metadata().begin(), c.metadata().end());
    out.checkers.push_back(std::move(s));
  }
  out.max_cloud_points = r.limits().max_cloud_points();
  out.max_poses_per_request = r.limits().max_poses_per_request();
  out.max_configs_per_request = r.limits().max_configs_per_request();
  out.max_checks_per_request = r.limits().max_checks_per_request();
  out.max_message_bytes = r.limits().max_message_bytes();
  out.max_batch_poses = r.limits().max_batch_poses();
  out.max_batch_delay_us = r.limits().max_batch_delay_us();
  out.cache_entries = r.cache().entries();
  out.cache_bytes = r.cache().bytes();
  out.cache_budget_bytes = r.cache().budget_bytes();
  out.cache_hits = r.cache().hits();
  out.cache_misses = r.cache().misses();
  out.cache_evictions = r.cache().evictions();
  out.auth_required = r.auth_required();
  out.tls = r.tls();
  out.uptime_seconds = r.uptime_seconds();
  out.replica_name = r.replica_name();
  return out;
}

absl::StatusOr<std::string> CollisionClient::Health(const std::string& service) {
  health::HealthCheckRequest req;
  req.set_service(service);
  health::HealthCheckResponse resp;
  absl::Status st = impl_->WithRetries(
      [&](grpc::ClientContext* ctx) { return impl_->health->Check(ctx, req, &resp); });
  if (!st.ok()) return st;
  return health::HealthCheckResponse::ServingStatus_Name(resp.status());
}

// ---------------------------------------------------------------------------

struct QueryStream::Impl {
  grpc::ClientContext ctx;
  std::unique_ptr<grpc::ClientReaderWriter<v1::QueryRequest, v1::QueryResponse>> rw;
  v1::QueryRequest req;    // reused by the writer
  v1::QueryResponse resp;  // reused by the reader
  bool finished = false;
};

QueryStream::QueryStream(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

QueryStream::~QueryStream() {
  if (impl_ && !impl_->finished) {
    impl_->ctx.TryCancel();
    // Drain so Finish can complete.
    while (impl_->rw->Read(&impl_->resp)) {
    }
    impl_->rw->Finish();
  }
}

absl::StatusOr<std::unique_ptr<QueryStream>> CollisionClient::OpenStream(
    std::optional<std::chrono::milliseconds> deadline) {
  auto impl = std::make_unique<QueryStream::Impl>();
  impl_->Prepare(&impl->ctx);
  if (deadline) impl->ctx.set_deadline(std::chrono::system_clock::now() + *deadline);
  impl->rw = impl_->stub->StreamQuery(&impl->ctx);
  if (impl->rw == nullptr) return absl::UnavailableError("could not open the stream");
  return std::make_unique<QueryStream>(std::move(impl));
}

bool QueryStream::SendPoses(uint64_t request_id, const std::string& scene_id,
                            const std::string& object_id, const float* poses_W, int64_t n,
                            std::optional<float> threshold) {
  impl_->req.Clear();
  BuildPoseRequest(request_id, scene_id, object_id, poses_W, n, threshold, &impl_->req);
  return impl_->rw->Write(impl_->req);
}

bool QueryStream::SendRobot(uint64_t request_id, const std::string& scene_id,
                            const RobotQuery& query, std::optional<float> threshold) {
  impl_->req.Clear();
  BuildRobotRequest(request_id, scene_id, query, threshold, &impl_->req);
  return impl_->rw->Write(impl_->req);
}

bool QueryStream::Read(QueryResult* result) {
  if (!impl_->rw->Read(&impl_->resp)) return false;
  FillQuery(impl_->resp, result);
  return true;
}

bool QueryStream::WritesDone() { return impl_->rw->WritesDone(); }

absl::Status QueryStream::Finish() {
  impl_->finished = true;
  return FromGrpc(impl_->rw->Finish());
}

void QueryStream::Cancel() { impl_->ctx.TryCancel(); }

}  // namespace scn::client
