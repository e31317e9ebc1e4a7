#include "server/service.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <new>
#include <set>
#include <sstream>
#include <thread>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/status.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "google/protobuf/stubs/common.h"
#include "scn/collision/v1/collision_service.grpc.pb.h"
#include "server/batcher.h"
#include "server/checker_params.h"
#include "server/content_hash.h"
#include "server/http_server.h"
#include "server/metrics.h"
#include "server/query_executor.h"
#include "server/task_pool.h"
#include "spdlog/spdlog.h"

#ifndef SCN_VERSION
#define SCN_VERSION "0.0.0"
#endif

namespace scn::service {
namespace {

namespace v1 = ::scn::collision::v1;
constexpr char kServiceName[] = "scn.collision.v1.CollisionService";

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

std::string CodeName(const absl::Status& s) { return absl::StatusCodeToString(s.code()); }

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

Clock::time_point SteadyDeadline(std::chrono::system_clock::time_point deadline) {
  const auto now_sys = std::chrono::system_clock::now();
  if (deadline - now_sys > std::chrono::hours(24 * 365)) return Clock::time_point::max();
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(deadline - now_sys);
}

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int64_t Micros(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e6)); }

bool ConstantTimeEquals(const grpc::string_ref& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < b.size(); ++i)
    diff |= static_cast<unsigned char>(a.data()[i]) ^ static_cast<unsigned char>(b[i]);
  return diff == 0;
}

absl::Status ValidateFrame(const float* values, int size, const char* name) {
  if (size != 12)
    return absl::InvalidArgumentError(
        absl::StrFormat("%s has %d values; a pose is 12 (R row-major, then t)", name, size));
  absl::Status st = ValidatePoses(values, 1, 1);
  if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat(name, ": ", st.message()));
  return absl::OkStatus();
}

// Per-request facts for the log line and the response.
struct RequestInfo {
  uint64_t request_id = 0;
  bool robot = false;
  std::string scene_id;
  std::string object_id;
  int64_t n = 0;  // poses or configurations
  float threshold = 0.5f;

  std::string Fields() const {
    return absl::StrFormat("req=%d kind=%s scene=%s object=%s n=%d", request_id,
                           robot ? "robot" : "poses", scene_id.empty() ? "-" : scene_id,
                           object_id.empty() ? "-" : object_id, n);
  }
};

}  // namespace

// ---------------------------------------------------------------------------
// Shared server state.

class StreamQueryReactor;

class Core {
 public:
  explicit Core(ServerConfig cfg)
      : config(std::move(cfg)),
        cache(config.cache_bytes),
        executor([this](int64_t rows, int jobs, double seconds) {
          batch_rows->Observe(static_cast<double>(rows));
          batch_requests->Observe(jobs);
          engine_seconds->Observe(seconds);
        }),
        started(Clock::now()) {}

  ServerConfig config;
  std::map<std::string, std::shared_ptr<const LoadedChecker>> checkers;
  EncodingCache cache;
  MetricsRegistry metrics;
  Histogram* batch_rows = metrics.GetHistogram("scn_batch_rows", "pose rows per engine call",
                                               ExponentialBuckets(1, 4, 10));
  Histogram* batch_requests = metrics.GetHistogram(
      "scn_batch_requests", "requests merged into one engine call", ExponentialBuckets(1, 2, 9));
  Histogram* engine_seconds =
      metrics.GetHistogram("scn_engine_seconds", "time per engine call", LatencyBuckets());
  Histogram* queue_seconds = metrics.GetHistogram(
      "scn_query_queue_seconds", "time a query waited in the batcher", LatencyBuckets());
  Histogram* compute_seconds = metrics.GetHistogram(
      "scn_query_compute_seconds", "engine time of the call a query was part of", LatencyBuckets());
  Gauge* streams_active = metrics.GetGauge("scn_streams_active", "StreamQuery streams open now");
  QueryExecutor executor;
  std::unique_ptr<Batcher> batcher;
  std::unique_ptr<TaskPool> uploads;
  std::atomic<bool> serving{true};
  std::atomic<bool> draining{false};
  std::atomic<uint64_t> next_stream_id{1};
  Clock::time_point started;
  bool tls = false;

  // ---- bookkeeping
  void RecordRpc(const char* rpc, const std::string& peer, const absl::Status& st, double seconds,
                 const std::string& fields) {
    metrics
        .GetCounter("scn_rpc_requests_total", "RPCs finished, by method and status code",
                    {{"rpc", rpc}, {"code", CodeName(st)}})
        ->Inc();
    metrics
        .GetHistogram("scn_rpc_latency_seconds", "RPC latency by method", LatencyBuckets(),
                      {{"rpc", rpc}})
        ->Observe(seconds);
    Log(rpc, peer, st, seconds, fields);
  }

  void RecordQuery(const RequestInfo& info, const absl::Status& st, const QueryOutput* out,
                   double total_seconds) {
    const char* kind = info.robot ? "robot" : "poses";
    metrics
        .GetCounter("scn_query_requests_total", "query requests (unary and streamed), by status",
                    {{"kind", kind}, {"code", CodeName(st)}})
        ->Inc();
    metrics
        .GetHistogram("scn_query_latency_seconds", "query latency, receipt to response",
                      LatencyBuckets(), {{"kind", kind}})
        ->Observe(total_seconds);
    if (st.ok() && out != nullptr) {
      metrics
          .GetCounter("scn_query_rows_total", "poses or configurations answered", {{"kind", kind}})
          ->Inc(static_cast<double>(info.n));
      queue_seconds->Observe(out->queue_seconds);
      compute_seconds->Observe(out->compute_seconds);
    }
  }

  void Log(const char* rpc, const std::string& peer, const absl::Status& st, double seconds,
           const std::string& fields) {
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

  absl::Status CheckAuth(const grpc::CallbackServerContext* ctx) const {
    if (config.auth_token.empty()) return absl::OkStatus();
    const std::string expected = "Bearer " + config.auth_token;
    auto range = ctx->client_metadata().equal_range("authorization");
    for (auto it = range.first; it != range.second; ++it)
      if (ConstantTimeEquals(it->second, expected)) return absl::OkStatus();
    return absl::UnauthenticatedError(
        "missing or wrong bearer token: send metadata 'authorization: Bearer <token>'");
  }

  absl::StatusOr<std::shared_ptr<const LoadedChecker>> FindChecker(const std::string& name) const {
    const std::string& n = name.empty() ? config.default_checker : name;
    auto it = checkers.find(n);
    if (it == checkers.end()) {
      std::vector<std::string> names;
      for (const auto& [k, v] : checkers) names.push_back(k);
      return absl::NotFoundError(
          absl::StrCat("checker '", n, "' is not loaded; loaded: ", absl::StrJoin(names, ", ")));
    }
    return it->second;
  }

  // ---- uploads (run on the upload pool)
  absl::Status Upload(bool is_scene, const float* values, int64_t num_values, const float* x_wm,
                      int x_wm_size, const std::string& checker_name, v1::UploadResponse* out,
                      std::string* fields) {
    const char* what = is_scene ? "scene" : "object";
    SCN_ASSIGN_OR_RETURN(std::shared_ptr<const LoadedChecker> loaded, FindChecker(checker_name));
    *fields = absl::StrFormat("kind=%s checker=%s values=%d", what, loaded->name, num_values);
    if (num_values == 0)
      return absl::InvalidArgumentError(absl::StrCat("the ", what, " cloud is empty"));
    if (num_values % 3 != 0)
      return absl::InvalidArgumentError(absl::StrFormat(
          "points has %d values, not a multiple of 3 (x y z per point)", num_values));
    const int64_t n = num_values / 3;
    if (n > config.max_cloud_points)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the %s cloud has %d points; this server takes at most %d (--max-cloud-points)", what, n,
          config.max_cloud_points));
    if (x_wm_size != 0) SCN_RETURN_IF_ERROR(ValidateFrame(x_wm, x_wm_size, "x_wm"));

    Hasher128 h;
    h.Update(is_scene ? "scene" : "object");
    h.Update("\0", 1);
    h.Update(loaded->name);
    h.Update("\0", 1);
    if (x_wm_size != 0) h.Update(x_wm, sizeof(float) * 12);
    h.Update(values, sizeof(float) * num_values);
    const std::string id = absl::StrCat(what, "-", h.Finish().Hex());
    *fields = absl::StrFormat("kind=%s checker=%s id=%s points=%d", what, loaded->name, id, n);

    std::shared_ptr<const CacheEntry> entry = cache.Lookup(id);
    const bool hit = entry != nullptr;
    if (!hit) {
      SCN_RETURN_IF_ERROR(ValidateCloud(values, n, config.max_cloud_points, what));
      auto e = std::make_shared<CacheEntry>();
      e->id = id;
      e->checker = loaded->name;
      if (is_scene) {
        e->kind = CacheEntry::Kind::kScene;
        std::vector<float> cloud_M;
        const float* cloud = values;
        if (x_wm_size != 0) {
          e->has_frame = true;
          e->X_WM = PoseFromRow12(x_wm);
          e->X_MW = e->X_WM.inverse();
          cloud_M.resize(num_values);
          const Mat3 R = e->X_MW.linear();
          const Vec3 t = e->X_MW.translation();
          for (int64_t i = 0; i < n; ++i) {
            const Vec3 p(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
            const Vec3 q = R * p + t;
            for (int k = 0; k < 3; ++k) cloud_M[3 * i + k] = static_cast<float>(q[k]);
          }
          cloud = cloud_M.data();
        }
        SCN_ASSIGN_OR_RETURN(e->scene, loaded->checker->EncodeScene(cloud, n));
        e->bytes = e->scene->bytes() + sizeof(CacheEntry);
        metrics
            .GetHistogram("scn_encode_seconds", "encode time per upload", LatencyBuckets(),
                          {{"kind", "scene"}})
            ->Observe(e->scene->encode_seconds);
      } else {
        e->kind = CacheEntry::Kind::kObject;
        SCN_ASSIGN_OR_RETURN(e->object, loaded->checker->EncodeObject(values, n));
        e->bytes = e->object->bytes() + sizeof(CacheEntry);
        metrics
            .GetHistogram("scn_encode_seconds", "encode time per upload", LatencyBuckets(),
                          {{"kind", "object"}})
            ->Observe(e->object->encode_seconds);
      }
      cache.Insert(e);
      entry = std::move(e);
    }
    out->set_id(id);
    out->set_cache_hit(hit);
    v1::EncodingInfo* info = out->mutable_info();
    info->set_checker(entry->checker);
    info->set_bytes(static_cast<int64_t>(entry->bytes));
    if (is_scene) {
      info->set_points_in(entry->scene->points_in);
      info->set_points_kept(entry->scene->points_kept);
      info->set_points_outside(entry->scene->points_outside);
      info->set_encode_seconds(entry->scene->encode_seconds);
    } else {
      info->set_points_in(entry->object->points_in);
      info->set_points_kept(entry->object->points_in);
      info->set_encode_seconds(entry->object->encode_seconds);
      for (int k = 0; k < 3; ++k)
        info->add_centroid_o(static_cast<float>(entry->object->centroid_O[k]));
    }
    absl::StrAppend(fields, hit ? " cache=hit" : " cache=miss");
    return absl::OkStatus();
  }

  // ---- queries
  // Everything that can be checked without touching the poses; the
  // executor validates poses and joints on a worker.
  absl::StatusOr<QueryJob> BuildJob(const v1::QueryRequest& req, RequestInfo* info) {
    info->request_id = req.request_id();
    info->scene_id = req.scene_id();
    info->robot = req.query_case() == v1::QueryRequest::kRobot;
    if (req.scene_id().empty()) return absl::InvalidArgumentError("scene_id is empty");
    QueryJob job;
    job.scene = cache.Lookup(req.scene_id());
    if (job.scene == nullptr)
      return absl::NotFoundError(absl::StrCat(
          "scene '", req.scene_id(),
          "' is not in the cache (never uploaded, released or evicted): upload it again"));
    if (job.scene->kind != CacheEntry::Kind::kScene)
      return absl::InvalidArgumentError(
          absl::StrCat("'", req.scene_id(), "' is an object id; scene_id needs a scene id"));
    SCN_ASSIGN_OR_RETURN(job.checker, FindChecker(job.scene->checker));
    info->threshold = static_cast<float>(job.checker->caps.default_threshold);
    if (req.has_threshold()) {
      if (!std::isfinite(req.threshold()) || req.threshold() < 0.f || req.threshold() > 1.f)
        return absl::InvalidArgumentError(
            absl::StrFormat("threshold %g is not in [0, 1]", req.threshold()));
      info->threshold = req.threshold();
    }
    auto lookup_object =
        [&](const std::string& id,
            const char* field) -> absl::StatusOr<std::shared_ptr<const CacheEntry>> {
      auto e = cache.Lookup(id);
      if (e == nullptr)
        return absl::NotFoundError(absl::StrCat(
            "object '", id, "' (", field,
            ") is not in the cache (never uploaded, released or evicted): upload it again"));
      if (e->kind != CacheEntry::Kind::kObject)
        return absl::InvalidArgumentError(
            absl::StrCat("'", id, "' is a scene id; ", field, " needs an object id"));
      if (e->checker != job.scene->checker)
        return absl::InvalidArgumentError(
            absl::StrCat("object '", id, "' was encoded by checker '", e->checker, "' but scene '",
                         job.scene->id, "' by '", job.scene->checker,
                         "': upload the object for the scene's checker"));
      return e;
    };

    switch (req.query_case()) {
      case v1::QueryRequest::kPoses: {
        const v1::PoseQuery& q = req.poses();
        info->object_id = q.object_id();
        if (q.object_id().empty()) return absl::InvalidArgumentError("poses.object_id is empty");
        SCN_ASSIGN_OR_RETURN(job.object, lookup_object(q.object_id(), "poses.object_id"));
        if (q.poses_size() % 12 != 0)
          return absl::InvalidArgumentError(absl::StrFormat(
              "poses has %d values, not a multiple of 12 (R row-major, then t, per pose)",
              q.poses_size()));
        const int64_t n = q.poses_size() / 12;
        info->n = n;
        if (n > config.max_poses_per_request)
          return absl::ResourceExhaustedError(absl::StrFormat(
              "%d poses in one request; the limit is %d (--max-poses-per-request): split it", n,
              config.max_poses_per_request));
        job.poses = PoseInput{q.poses().data(), n};
        job.rows = n;
        job.key = absl::StrCat(job.scene->id, "|", job.object->id);
        return job;
      }
      case v1::QueryRequest::kRobot: {
        const v1::RobotQuery& q = req.robot();
        info->object_id = q.attached_object_id();
        if (!job.checker->robot)
          return absl::FailedPreconditionError(absl::StrCat(
              "checker '", job.checker->name,
              "' does not answer robot queries on this server (started with --no-robot?)"));
        if (q.joints_size() % panda::kNumJoints != 0)
          return absl::InvalidArgumentError(
              absl::StrFormat("robot.joints has %d values, not a multiple of 7", q.joints_size()));
        const int64_t Q = q.joints_size() / panda::kNumJoints;
        info->n = Q;
        if (Q > config.max_configs_per_request)
          return absl::ResourceExhaustedError(absl::StrFormat(
              "%d configurations in one request; the limit is %d (--max-configs-per-request)", Q,
              config.max_configs_per_request));
        if (q.openings_size() > 1 && q.openings_size() != Q)
          return absl::InvalidArgumentError(absl::StrFormat(
              "robot.openings has %d values; give none, one, or one per configuration (%d)",
              q.openings_size(), Q));
        RobotInput& in = job.robot_input;
        in.joints = q.joints().data();
        in.num_configs = Q;
        in.openings = q.openings().data();
        in.num_openings = q.openings_size();
        in.self_collision = !q.skip_self_collision();
        in.return_links = q.return_links();
        if (q.x_wb_size() != 0) {
          SCN_RETURN_IF_ERROR(ValidateFrame(q.x_wb().data(), q.x_wb_size(), "robot.x_wb"));
          in.X_WB = PoseFromRow12(q.x_wb().data());
        }
        if (!q.attached_object_id().empty()) {
          SCN_ASSIGN_OR_RETURN(job.object,
                               lookup_object(q.attached_object_id(), "robot.attached_object_id"));
          if (q.x_ho_size() == 0)
            return absl::InvalidArgumentError(
                "robot.attached_object_id needs robot.x_ho, the object's pose in the hand");
          SCN_RETURN_IF_ERROR(ValidateFrame(q.x_ho().data(), q.x_ho_size(), "robot.x_ho"));
          in.X_HO = PoseFromRow12(q.x_ho().data());
        } else if (q.x_ho_size() != 0) {
          return absl::InvalidArgumentError("robot.x_ho given without robot.attached_object_id");
        }
        job.robot = true;
        const int links = panda::kNumLearnedLinks + (job.object ? 1 : 0);
        job.rows = Q * links;
        job.key =
            absl::StrCat(job.scene->id, "|robot|", job.object ? job.object->id : std::string());
        return job;
      }
      case v1::QueryRequest::QUERY_NOT_SET:
        break;
    }
    return absl::InvalidArgumentError("the request sets neither poses nor robot");
  }

  static void FillResponse(const RequestInfo& info, const QueryOutput& out,
                           v1::QueryResponse* resp) {
    resp->set_request_id(info.request_id);
    resp->set_threshold(info.threshold);
    const int64_t n = static_cast<int64_t>(out.probabilities.size());
    auto* p = resp->mutable_probabilities();
    p->Resize(static_cast<int>(n), 0.f);
    if (n > 0) std::memcpy(p->mutable_data(), out.probabilities.data(), sizeof(float) * n);
    auto* coll = resp->mutable_collision();
    auto* oov = resp->mutable_out_of_volume();
    coll->Resize(static_cast<int>(n), false);
    oov->Resize(static_cast<int>(n), false);
    for (int64_t i = 0; i < n; ++i) {
      bool c = out.probabilities[i] > info.threshold;
      if (info.robot) c = c || out.self_collision[i];
      coll->Set(static_cast<int>(i), c);
      oov->Set(static_cast<int>(i), out.out_of_volume[i] != 0);
    }
    if (info.robot) {
      for (int64_t i = 0; i < n; ++i) {
        resp->add_self_collision(out.self_collision[i] != 0);
        resp->add_within_limits(out.within_limits[i] != 0);
      }
      if (out.num_links > 0) {
        resp->set_num_links(out.num_links);
        resp->mutable_link_probabilities()->Add(out.link_probabilities.begin(),
                                                out.link_probabilities.end());
        for (uint8_t f : out.link_out_of_volume) resp->add_link_out_of_volume(f != 0);
      }
    }
    v1::Timing* t = resp->mutable_timing();
    t->set_queue_us(Micros(out.queue_seconds));
    t->set_compute_us(Micros(out.compute_seconds));
    t->set_batch_rows(out.batch_rows);
    t->set_batch_requests(out.batch_requests);
  }

  void FillInfo(v1::ServerInfo* info) const {
    info->set_server_version(SCN_VERSION);
    info->set_api_version("scn.collision.v1");
    info->set_grpc_version(grpc::Version());
    info->set_protobuf_version(google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION));
    info->set_default_checker(config.default_checker);
    for (const auto& [name, c] : checkers) {
      v1::CheckerInfo* ci = info->add_checkers();
      ci->set_name(name);
      ci->set_description(c->description);
      ci->set_exact(c->caps.exact);
      ci->set_probabilistic(c->caps.probabilistic);
      ci->set_default_threshold(static_cast<float>(c->caps.default_threshold));
      for (int k = 0; k < 3; ++k) {
        ci->add_volume_min_m(static_cast<float>(c->caps.volume_M.min[k]));
        ci->add_volume_max_m(static_cast<float>(c->caps.volume_M.max[k]));
      }
      for (const auto& [k, v] : c->metadata) (*ci->mutable_metadata())[k] = v;
      ci->set_robot_queries(c->robot != nullptr);
    }
    v1::Limits* l = info->mutable_limits();
    l->set_max_cloud_points(config.max_cloud_points);
    l->set_max_poses_per_request(config.max_poses_per_request);
    l->set_max_configs_per_request(config.max_configs_per_request);
    l->set_max_message_bytes(config.max_message_bytes);
    l->set_max_batch_poses(config.max_batch_poses);
    l->set_max_batch_delay_us(config.max_batch_delay_us);
    l->set_max_queued_requests(config.max_queued_requests);
    l->set_max_queued_poses(config.max_queued_poses);
    l->set_max_inflight_per_stream(config.max_inflight_per_stream);
    const CacheStats s = cache.stats();
    v1::CacheStats* cs = info->mutable_cache();
    cs->set_entries(s.entries);
    cs->set_bytes(s.bytes);
    cs->set_budget_bytes(s.budget_bytes);
    cs->set_hits(s.hits);
    cs->set_misses(s.misses);
    cs->set_evictions(s.evictions);
    cs->set_releases(s.releases);
    v1::RobotInfo* r = info->mutable_robot();
    r->set_model("franka-panda");
    for (const auto& n : RobotCollisionChecker::LinkNames()) r->add_links(n);
    r->set_points_per_link(config.robot ? config.robot_points_per_link : 0);
    info->set_auth_required(!config.auth_token.empty());
    info->set_tls(tls);
    info->set_uptime_seconds(Since(started));
  }

  // ---- live streams, so a drain can reach them
  void RegisterStream(StreamQueryReactor* s) {
    std::lock_guard<std::mutex> lock(streams_mu_);
    streams_.insert(s);
    streams_active->Set(static_cast<double>(streams_.size()));
  }
  void UnregisterStream(StreamQueryReactor* s) {
    std::lock_guard<std::mutex> lock(streams_mu_);
    streams_.erase(s);
    streams_active->Set(static_cast<double>(streams_.size()));
    streams_cv_.notify_all();
  }
  void DrainStreams();

  // Every RPC reactor counts itself in and out, so a drain can wait for the
  // work in flight before gRPC's own shutdown (which cancels streams on some
  // transports).
  void RpcStarted() {
    std::lock_guard<std::mutex> lock(streams_mu_);
    ++active_rpcs_;
  }
  void RpcDone() {
    std::lock_guard<std::mutex> lock(streams_mu_);
    --active_rpcs_;
    streams_cv_.notify_all();
  }
  bool WaitRpcsDone(Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(streams_mu_);
    return streams_cv_.wait_until(lock, deadline, [this] { return active_rpcs_ == 0; });
  }
  // True when every stream has finished before `deadline`.
  bool WaitStreamsGone(Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(streams_mu_);
    return streams_cv_.wait_until(lock, deadline, [this] { return streams_.empty(); });
  }

 private:
  std::mutex streams_mu_;
  std::condition_variable streams_cv_;
  std::set<StreamQueryReactor*> streams_;
  int64_t active_rpcs_ = 0;
};

// ---------------------------------------------------------------------------
// Unary RPCs whose work runs off the reactor (uploads) or inline (cheap
// bookkeeping). One log line and one metric per RPC, in OnDone.

class UnaryReactor : public grpc::ServerUnaryReactor {
 public:
  UnaryReactor(Core* core, grpc::CallbackServerContext* ctx, const char* rpc)
      : core_(core), rpc_(rpc), peer_(ctx->peer()), cancelled_(false), start_(Clock::now()) {
    core_->RpcStarted();
  }

  // Runs `work` on the upload pool (RESOURCE_EXHAUSTED when it is full).
  void RunOnPool(std::function<absl::Status(std::string* fields)> work) {
    const bool queued = core_->uploads->TrySubmit([this, work = std::move(work)]() {
      if (cancelled_.load()) return FinishWith(absl::CancelledError("cancelled before it ran"));
      std::string fields;
      absl::Status st = Guarded([&] { return work(&fields); });
      fields_ = std::move(fields);
      FinishWith(st);
    });
    if (!queued)
      FinishWith(absl::ResourceExhaustedError(absl::StrFormat(
          "the upload queue is full (%d waiting); retry later", core_->config.max_queued_uploads)));
  }

  void RunInline(const std::function<absl::Status(std::string* fields)>& work) {
    std::string fields;
    absl::Status st = Guarded([&] { return work(&fields); });
    fields_ = std::move(fields);
    FinishWith(st);
  }

  void FinishWith(const absl::Status& st) {
    status_ = st;
    Finish(ToGrpc(st));
  }

  void OnCancel() override { cancelled_.store(true); }
  void OnDone() override {
    core_->RecordRpc(rpc_, peer_, status_, Since(start_), fields_);
    core_->RpcDone();
    delete this;
  }

 private:
  Core* core_;
  const char* rpc_;
  std::string peer_;
  std::atomic<bool> cancelled_;
  Clock::time_point start_;
  absl::Status status_;
  std::string fields_;
};

// Unary Query: the request goes to the batcher; the worker that runs it
// finishes the RPC.
class UnaryQueryReactor : public grpc::ServerUnaryReactor {
 public:
  UnaryQueryReactor(Core* core, grpc::CallbackServerContext* ctx, const v1::QueryRequest* req,
                    v1::QueryResponse* resp)
      : core_(core),
        peer_(ctx->peer()),
        req_(req),
        resp_(resp),
        cancelled_(std::make_shared<std::atomic<bool>>(false)),
        deadline_(SteadyDeadline(ctx->deadline())),
        start_(Clock::now()) {
    core_->RpcStarted();
    absl::Status st = core_->CheckAuth(ctx);
    if (!st.ok()) {
      FinishWith(st);
      return;
    }
    st = Guarded([this] { return Submit(); });
    if (!st.ok()) FinishWith(st);
  }

  void OnCancel() override { cancelled_->store(true); }
  void OnDone() override {
    core_->RecordQuery(info_, status_, status_.ok() ? &timing_ : nullptr, Since(start_));
    core_->RecordRpc("Query", peer_, status_, Since(start_), info_.Fields() + timing_fields_);
    core_->RpcDone();
    delete this;
  }

 private:
  absl::Status Submit() {
    SCN_ASSIGN_OR_RETURN(QueryJob job, core_->BuildJob(*req_, &info_));
    job.deadline = deadline_;
    job.cancelled = cancelled_;
    job.done = [this](const absl::Status& st, QueryOutput&& out) {
      absl::Status s = st;
      if (s.ok()) {
        s = Guarded([&] {
          Core::FillResponse(info_, out, resp_);
          return absl::OkStatus();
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

  void FinishWith(const absl::Status& st) {
    status_ = st;
    Finish(ToGrpc(st));
  }

  Core* core_;
  std::string peer_;
  const v1::QueryRequest* req_;
  v1::QueryResponse* resp_;
  std::shared_ptr<std::atomic<bool>> cancelled_;
  Clock::time_point deadline_;
  Clock::time_point start_;
  RequestInfo info_;
  QueryOutput timing_;  // only the timing fields are used
  std::string timing_fields_;
  absl::Status status_;
};

// ---------------------------------------------------------------------------
// Client-streamed uploads: chunks are appended on the reactor (a copy, no
// engine work); the cloud is hashed and encoded on the upload pool.

template <typename Request>
class UploadStreamReactor : public grpc::ServerReadReactor<Request> {
 public:
  static constexpr bool kScene = std::is_same_v<Request, v1::UploadSceneRequest>;

  UploadStreamReactor(Core* core, grpc::CallbackServerContext* ctx, v1::UploadResponse* resp)
      : core_(core), peer_(ctx->peer()), resp_(resp), start_(Clock::now()) {
    core_->RpcStarted();
    absl::Status st = core_->CheckAuth(ctx);
    if (!st.ok()) {
      FinishWith(st);
      return;
    }
    this->StartRead(&chunk_);
  }

  void OnReadDone(bool ok) override {
    absl::Status st = Guarded([&] { return ok ? Append() : Encode(); });
    if (!st.ok()) {
      FinishWith(st);
      return;
    }
    if (ok) {
      chunk_.Clear();
      this->StartRead(&chunk_);
    }
  }

  void OnCancel() override { cancelled_.store(true); }
  void OnDone() override {
    core_->RecordRpc(kScene ? "UploadSceneStream" : "UploadObjectStream", peer_, status_,
                     Since(start_), fields_ + absl::StrFormat(" chunks=%d", chunks_));
    core_->RpcDone();
    delete this;
  }

 private:
  absl::Status Append() {
    const int64_t max_values = 3 * core_->config.max_cloud_points;
    if (chunks_ == 0) {
      checker_ = chunk_.checker();
      if constexpr (kScene) x_wm_.assign(chunk_.x_wm().begin(), chunk_.x_wm().end());
      if (chunk_.total_points() > core_->config.max_cloud_points)
        return absl::ResourceExhaustedError(absl::StrFormat(
            "total_points %d is over this server's limit of %d points (--max-cloud-points)",
            chunk_.total_points(), core_->config.max_cloud_points));
      if (chunk_.total_points() > 0) values_.reserve(3 * chunk_.total_points());
    } else {
      bool header = !chunk_.checker().empty();
      if constexpr (kScene) header = header || chunk_.x_wm_size() != 0;
      if (header)
        return absl::InvalidArgumentError(
            absl::StrFormat("chunk %d sets checker or x_wm; only the first chunk may", chunks_));
    }
    ++chunks_;
    if (static_cast<int64_t>(values_.size()) + chunk_.points_size() > max_values)
      return absl::ResourceExhaustedError(
          absl::StrFormat("the streamed cloud passed %d points; this server takes at most %d "
                          "(--max-cloud-points)",
                          core_->config.max_cloud_points, core_->config.max_cloud_points));
    values_.insert(values_.end(), chunk_.points().begin(), chunk_.points().end());
    return absl::OkStatus();
  }

  absl::Status Encode() {
    const bool queued = core_->uploads->TrySubmit([this] {
      if (cancelled_.load()) return FinishWith(absl::CancelledError("cancelled before it ran"));
      absl::Status st = Guarded([&] {
        return core_->Upload(kScene, values_.data(), static_cast<int64_t>(values_.size()),
                             x_wm_.data(), static_cast<int>(x_wm_.size()), checker_, resp_,
                             &fields_);
      });
      FinishWith(st);
    });
    if (!queued)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the upload queue is full (%d waiting); retry later", core_->config.max_queued_uploads));
    return absl::OkStatus();
  }

  void FinishWith(const absl::Status& st) {
    status_ = st;
    this->Finish(ToGrpc(st));
  }

  Core* core_;
  std::string peer_;
  v1::UploadResponse* resp_;
  Clock::time_point start_;
  Request chunk_;
  std::vector<float> values_;
  std::vector<float> x_wm_;
  std::string checker_;
  int chunks_ = 0;
  std::atomic<bool> cancelled_{false};
  absl::Status status_;
  std::string fields_;
};

// ---------------------------------------------------------------------------
// StreamQuery: reads requests as long as fewer than max_inflight_per_stream
// are in progress, hands each to the batcher, and writes responses in
// completion order. All gRPC operations are issued from Pump(), outside the
// lock, from whatever thread changed the state. The stream finishes only
// when nothing is in progress, so worker completions never outlive it.

class StreamQueryReactor : public grpc::ServerBidiReactor<v1::QueryRequest, v1::QueryResponse> {
 public:
  StreamQueryReactor(Core* core, grpc::CallbackServerContext* ctx)
      : core_(core),
        peer_(ctx->peer()),
        id_(core->next_stream_id.fetch_add(1)),
        cancelled_(std::make_shared<std::atomic<bool>>(false)),
        deadline_(SteadyDeadline(ctx->deadline())),
        start_(Clock::now()),
        next_(std::make_unique<v1::QueryRequest>()) {
    core_->RpcStarted();
    absl::Status st = core_->CheckAuth(ctx);
    if (!st.ok()) {
      finish_called_ = true;
      final_status_ = st;
      Finish(ToGrpc(st));
      return;
    }
    core_->RegisterStream(this);
    registered_ = true;
    if (core_->draining.load()) draining_ = true;
    Pump();
  }

  void BeginDrain() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      draining_ = true;
    }
    Pump();
  }

  void OnReadDone(bool ok) override {
    std::shared_ptr<v1::QueryRequest> req;
    {
      std::lock_guard<std::mutex> lock(mu_);
      read_pending_ = false;
      if (!ok) {
        reads_done_ = true;
      } else if (!finish_called_) {
        req = std::shared_ptr<v1::QueryRequest>(std::move(next_));
        next_ = std::make_unique<v1::QueryRequest>();
        ++outstanding_;
        ++received_;
      }
    }
    if (req) Handle(std::move(req));
    Pump();
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      writing_ = false;
      current_.reset();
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

  void OnDone() override {
    if (registered_) core_->UnregisterStream(this);
    core_->RecordRpc(
        "StreamQuery", peer_, final_status_, Since(start_),
        absl::StrFormat("stream=%d requests=%d answered=%d", id_, received_, answered_));
    core_->RpcDone();
    delete this;
  }

 private:
  void Handle(std::shared_ptr<v1::QueryRequest> req) {
    auto info = std::make_shared<RequestInfo>();
    const Clock::time_point received = Clock::now();
    absl::StatusOr<QueryJob> job = absl::InternalError("unset");
    absl::Status st = Guarded([&] {
      job = core_->BuildJob(*req, info.get());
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
    auto resp = std::make_unique<v1::QueryResponse>();
    absl::Status s = st;
    if (s.ok())
      s = Guarded([&] {
        Core::FillResponse(info, *out, resp.get());
        return absl::OkStatus();
      });
    if (!s.ok()) {
      resp->Clear();
      resp->set_request_id(info.request_id);
      resp->set_status_code(static_cast<int>(s.code()));
      resp->set_status_message(std::string(s.message()));
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - received).count();
    core_->RecordQuery(info, s, s.ok() ? out : nullptr, seconds);
    if (core_->config.log_requests || !s.ok()) {
      std::string fields = absl::StrFormat("stream=%d %s", id_, info.Fields());
      if (s.ok())
        absl::StrAppendFormat(&fields, " queue_us=%d compute_us=%d batch_rows=%d batch_reqs=%d",
                              Micros(out->queue_seconds), Micros(out->compute_seconds),
                              out->batch_rows, out->batch_requests);
      core_->Log("StreamQuery.request", peer_, s, seconds, fields);
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      --outstanding_;
      if (!finish_called_ && !write_failed_) queue_.push_back(std::move(resp));
    }
    Pump();
  }

  void Pump() {
    const v1::QueryResponse* write = nullptr;
    v1::QueryRequest* read = nullptr;
    bool finish = false;
    grpc::Status status;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (finish_called_) return;
      if (write_failed_) queue_.clear();
      if (!writing_ && !queue_.empty()) {
        current_ = std::move(queue_.front());
        queue_.pop_front();
        writing_ = true;
        write = current_.get();
      }
      const bool stop_reading = reads_done_ || cancelled_seen_ || write_failed_ || draining_;
      if (!read_pending_ && !stop_reading && outstanding_ < core_->config.max_inflight_per_stream) {
        read_pending_ = true;
        read = next_.get();
      }
      if (!writing_ && queue_.empty() && outstanding_ == 0 && stop_reading) {
        finish_called_ = true;
        finish = true;
        if (cancelled_seen_ || write_failed_) {
          final_status_ = absl::CancelledError("the stream was cancelled");
        } else if (draining_ && !reads_done_) {
          final_status_ = absl::UnavailableError(absl::StrFormat(
              "the server is shutting down; %d requests read on this stream were all answered: "
              "reconnect and resend any that got no response",
              received_));
        } else {
          final_status_ = absl::OkStatus();
        }
        status = ToGrpc(final_status_);
      }
    }
    if (write != nullptr) StartWrite(write);
    if (read != nullptr) StartRead(read);
    if (finish) Finish(status);
  }

  Core* core_;
  std::string peer_;
  const uint64_t id_;
  std::shared_ptr<std::atomic<bool>> cancelled_;
  const Clock::time_point deadline_;
  const Clock::time_point start_;
  bool registered_ = false;

  std::mutex mu_;
  std::unique_ptr<v1::QueryRequest> next_;  // the read target
  std::deque<std::unique_ptr<v1::QueryResponse>> queue_;
  std::unique_ptr<v1::QueryResponse> current_;  // being written
  int outstanding_ = 0;
  int64_t received_ = 0;
  int64_t answered_ = 0;
  bool read_pending_ = false;
  bool writing_ = false;
  bool reads_done_ = false;
  bool write_failed_ = false;
  bool cancelled_seen_ = false;
  bool draining_ = false;
  bool finish_called_ = false;
  absl::Status final_status_;
};

void Core::DrainStreams() {
  // Under the lock: a stream cannot be deleted while it is in the set (its
  // OnDone unregisters first), and BeginDrain never runs OnDone inline.
  std::lock_guard<std::mutex> lock(streams_mu_);
  for (StreamQueryReactor* s : streams_) s->BeginDrain();
}

// ---------------------------------------------------------------------------

class CollisionServiceImpl final : public v1::CollisionService::CallbackService {
 public:
  explicit CollisionServiceImpl(Core* core) : core_(core) {}

  grpc::ServerUnaryReactor* UploadScene(grpc::CallbackServerContext* ctx,
                                        const v1::UploadSceneRequest* req,
                                        v1::UploadResponse* resp) override {
    auto* r = new UnaryReactor(core_, ctx, "UploadScene");
    absl::Status auth = core_->CheckAuth(ctx);
    if (!auth.ok()) {
      r->FinishWith(auth);
      return r;
    }
    r->RunOnPool([this, req, resp](std::string* fields) {
      return core_->Upload(true, req->points().data(), req->points_size(), req->x_wm().data(),
                           req->x_wm_size(), req->checker(), resp, fields);
    });
    return r;
  }

  grpc::ServerReadReactor<v1::UploadSceneRequest>* UploadSceneStream(
      grpc::CallbackServerContext* ctx, v1::UploadResponse* resp) override {
    return new UploadStreamReactor<v1::UploadSceneRequest>(core_, ctx, resp);
  }

  grpc::ServerUnaryReactor* UploadObject(grpc::CallbackServerContext* ctx,
                                         const v1::UploadObjectRequest* req,
                                         v1::UploadResponse* resp) override {
    auto* r = new UnaryReactor(core_, ctx, "UploadObject");
    absl::Status auth = core_->CheckAuth(ctx);
    if (!auth.ok()) {
      r->FinishWith(auth);
      return r;
    }
    r->RunOnPool([this, req, resp](std::string* fields) {
      return core_->Upload(false, req->points().data(), req->points_size(), nullptr, 0,
                           req->checker(), resp, fields);
    });
    return r;
  }

  grpc::ServerReadReactor<v1::UploadObjectRequest>* UploadObjectStream(
      grpc::CallbackServerContext* ctx, v1::UploadResponse* resp) override {
    return new UploadStreamReactor<v1::UploadObjectRequest>(core_, ctx, resp);
  }

  grpc::ServerBidiReactor<v1::QueryRequest, v1::QueryResponse>* StreamQuery(
      grpc::CallbackServerContext* ctx) override {
    return new StreamQueryReactor(core_, ctx);
  }

  grpc::ServerUnaryReactor* Query(grpc::CallbackServerContext* ctx, const v1::QueryRequest* req,
                                  v1::QueryResponse* resp) override {
    return new UnaryQueryReactor(core_, ctx, req, resp);
  }

  grpc::ServerUnaryReactor* Release(grpc::CallbackServerContext* ctx, const v1::ReleaseRequest* req,
                                    v1::ReleaseResponse* resp) override {
    auto* r = new UnaryReactor(core_, ctx, "Release");
    absl::Status auth = core_->CheckAuth(ctx);
    if (!auth.ok()) {
      r->FinishWith(auth);
      return r;
    }
    r->RunInline([this, req, resp](std::string* fields) {
      int released = 0;
      for (const std::string& id : req->ids()) {
        if (core_->cache.Release(id))
          ++released;
        else
          resp->add_not_found(id);
      }
      resp->set_released(released);
      *fields = absl::StrFormat("ids=%d released=%d", req->ids_size(), released);
      return absl::OkStatus();
    });
    return r;
  }

  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* ctx,
                                          const v1::GetServerInfoRequest* /*req*/,
                                          v1::ServerInfo* resp) override {
    auto* r = new UnaryReactor(core_, ctx, "GetServerInfo");
    absl::Status auth = core_->CheckAuth(ctx);
    if (!auth.ok()) {
      r->FinishWith(auth);
      return r;
    }
    r->RunInline([this, resp](std::string*) {
      core_->FillInfo(resp);
      return absl::OkStatus();
    });
    return r;
  }

 private:
  Core* core_;
};

// ---------------------------------------------------------------------------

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

absl::StatusOr<std::string> ReadFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat("cannot read ", what, " ", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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
    if (core.checkers.count(name)) continue;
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
    core.checkers[name] = std::move(loaded);
  }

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
  MetricsRegistry& m = core.metrics;
  auto cache_stat = [core_ptr](int64_t CacheStats::*field) {
    return [core_ptr, field] { return static_cast<double>(core_ptr->cache.stats().*field); };
  };
  m.AddCallback("scn_cache_hits_total", "encoding cache lookups that found the id", "counter",
                cache_stat(&CacheStats::hits));
  m.AddCallback("scn_cache_misses_total", "encoding cache lookups that did not", "counter",
                cache_stat(&CacheStats::misses));
  m.AddCallback("scn_cache_evictions_total", "entries evicted for the byte budget", "counter",
                cache_stat(&CacheStats::evictions));
  m.AddCallback("scn_cache_evicted_bytes_total", "bytes evicted", "counter",
                cache_stat(&CacheStats::evicted_bytes));
  m.AddCallback("scn_cache_releases_total", "entries dropped by Release", "counter",
                cache_stat(&CacheStats::releases));
  m.AddCallback("scn_cache_bytes", "bytes held by the encoding cache", "gauge",
                cache_stat(&CacheStats::bytes));
  m.AddCallback("scn_cache_entries", "entries in the encoding cache", "gauge",
                cache_stat(&CacheStats::entries));
  m.AddCallback("scn_cache_budget_bytes", "encoding cache budget", "gauge",
                cache_stat(&CacheStats::budget_bytes));
  m.AddCallback("scn_queue_requests", "query requests waiting in the batcher", "gauge",
                [core_ptr] { return static_cast<double>(core_ptr->batcher->queued_jobs()); });
  m.AddCallback("scn_queue_rows", "pose rows waiting in the batcher", "gauge",
                [core_ptr] { return static_cast<double>(core_ptr->batcher->queued_rows()); });
  m.AddCallback("scn_serving", "1 while serving, 0 once draining", "gauge",
                [core_ptr] { return core_ptr->serving.load() ? 1.0 : 0.0; });
  m.AddCallback("process_resident_memory_bytes", "resident memory", "gauge", [] {
    std::ifstream statm("/proc/self/statm");
    double pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * static_cast<double>(::sysconf(_SC_PAGESIZE));
  });
  m.GetGauge("scn_build_info", "build facts", {{"version", SCN_VERSION}, {"grpc", grpc::Version()}})
      ->Set(1);

  // gRPC.
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!config.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl(
        config.tls_client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                     : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    SCN_ASSIGN_OR_RETURN(std::string cert, ReadFile(config.tls_cert, "--tls-cert"));
    SCN_ASSIGN_OR_RETURN(std::string key, ReadFile(config.tls_key, "--tls-key"));
    ssl.pem_key_cert_pairs.push_back({key, cert});
    if (!config.tls_client_ca.empty()) {
      SCN_ASSIGN_OR_RETURN(ssl.pem_root_certs, ReadFile(config.tls_client_ca, "--tls-client-ca"));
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
    auto http = MetricsHttpServer::Start(
        host, port, [core_ptr] { return core_ptr->metrics.Render(); },
        [core_ptr] { return core_ptr->serving.load(); });
    if (!http.ok()) {
      impl->server->Shutdown();
      return http.status();
    }
    impl->http = std::move(*http);
    metrics_port = impl->http->port();
  }

  if (!config.port_file.empty()) {
    const std::string tmp = config.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << "grpc=" << impl->port << "\nmetrics=" << metrics_port << "\n";
    }
    std::rename(tmp.c_str(), config.port_file.c_str());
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
CacheStats CollisionServer::cache_stats() const { return impl_->core->cache.stats(); }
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
  spdlog::info("shutdown: done in {} ms", Micros(Since(t0)) / 1000);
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
