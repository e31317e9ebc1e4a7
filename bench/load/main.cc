// scn_loadtest: a load generator for the collision service, in the spirit of
// ghz. Uploads a synthetic scene and object, then drives Query (unary) or
// StreamQuery for a fixed duration:
//   closed loop (--rate 0): every worker keeps --pipeline requests in flight;
//   open loop (--rate R): requests leave at R per second in total, spread over
//     the workers, whatever the responses do; latency is measured from each
//     request's scheduled send time, so a slow server is not hidden by a
//     slowed-down sender.
// --mode robot and --mode trajectory drive the planner's policy call instead
// (unary, as the planner's scorer sends it): T rollouts of H waypoints
// checked at C points a segment, as T * H * C configurations in one robot
// query (7 float64 each) or as one trajectory query (the rollouts' float32
// waypoints, interpolated and cut at first collisions by the server); the
// rollouts are straight joint-space rays from the ready pose, some into the
// table. Rows are the configurations asked for in both.
// Prints requests/s, rows/s, latency percentiles, errors by code and the
// server's own queue/compute split; --json FILE writes the same as JSON.
// --metrics HOST:PORT samples the server's resident memory during the run.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"
#include "client/collision_client.h"
#include "client/latency_stats.h"
#include "client/synthetic.h"
#include "core/common/file_io.h"
#include "core/common/random.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/panda_model.h"
#include "nlohmann/json.hpp"
#include "scn/collision/v1/collision_service.grpc.pb.h"

namespace {

namespace v1 = ::scn::collision::v1;
using Clock = std::chrono::steady_clock;

struct Options {
  scn::client::ClientOptions client;
  std::string mode = "stream";
  int concurrency = 8;
  int connections = 1;
  double rate = 0;  // requests/s in total; 0: closed loop
  double duration_s = 10;
  double warmup_s = 1;
  int64_t batch = 64;
  int pipeline = 1;
  int64_t scene_points = 32768;
  int64_t object_points = 1024;
  std::string checker;
  std::string json_path;
  std::string metrics;  // host:port of the server's /metrics
  double metrics_interval_s = 2;
  int variants = 16;  // distinct pose batches cycled through
  uint64_t seed = 7;
  int64_t deadline_ms = 30000;
  // --mode robot / trajectory: the policy call's shape.
  int rollouts = 200, horizon = 40, checks = 10;
};

bool PolicyMode(const Options& o) { return o.mode == "robot" || o.mode == "trajectory"; }

// T rays of H waypoints from the ready pose, `step` rad apart along random
// joint-space directions, clipped to the limits: T x (H + 1) x 7.
std::vector<double> PolicyRollouts(int T, int H, uint64_t seed, double step = 0.05) {
  scn::Rng rng(seed);
  constexpr int kJ = scn::panda::kNumJoints;
  std::vector<double> q(static_cast<size_t>(T) * (H + 1) * kJ);
  for (int t = 0; t < T; ++t) {
    double d[kJ], norm = 0;
    for (int j = 0; j < kJ; ++j) {
      d[j] = rng.Normal(0.0, 1.0);
      norm += d[j] * d[j];
    }
    norm = std::sqrt(norm);
    double* w = &q[static_cast<size_t>(t) * (H + 1) * kJ];
    for (int j = 0; j < kJ; ++j) w[j] = scn::panda::kInitialConfiguration[j];
    for (int k = 1; k <= H; ++k)
      for (int j = 0; j < kJ; ++j)
        w[k * kJ + j] = std::clamp(w[(k - 1) * kJ + j] + step * d[j] / norm,
                                   scn::panda::kLowerLimits[j], scn::panda::kUpperLimits[j]);
  }
  return q;
}

// The same rollouts as one request of either kind, the base at X_WB.
v1::QueryRequest PolicyRequest(const Options& o, const std::string& scene,
                               const std::vector<double>& w, const scn::Pose& X_WB) {
  constexpr int kJ = scn::panda::kNumJoints;
  const int T = o.rollouts, H = o.horizon, C = o.checks;
  v1::QueryRequest req;
  req.set_scene_id(scene);
  float x_wb[12];
  scn::PoseToRow12(X_WB, x_wb);
  if (o.mode == "trajectory") {
    v1::TrajectoryQuery* q = req.mutable_trajectory();
    for (int t = 0; t < T; ++t) q->add_waypoint_counts(H);
    q->mutable_joints()->Reserve(static_cast<int>(w.size()));
    for (double v : w) q->add_joints(static_cast<float>(v));
    q->set_checks_per_segment(C);
    q->set_opening(0.08f);
    q->mutable_x_wb()->Add(x_wb, x_wb + 12);
    return req;
  }
  v1::RobotQuery* q = req.mutable_robot();
  q->mutable_joints()->Reserve(T * H * C * kJ);
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < H; ++k)
      for (int s = 1; s <= C; ++s)
        for (int j = 0; j < kJ; ++j) {
          const double a = w[(static_cast<size_t>(t) * (H + 1) + k) * kJ + j];
          const double b = w[(static_cast<size_t>(t) * (H + 1) + k + 1) * kJ + j];
          q->add_joints(a + (static_cast<double>(s) / C) * (b - a));
        }
  q->add_openings(0.08);
  q->mutable_x_wb()->Add(x_wb, x_wb + 12);
  return req;
}

struct WorkerStats {
  std::vector<double> latency_us;
  int64_t ok = 0;
  int64_t rows = 0;
  std::map<std::string, int64_t> errors;
  double queue_us = 0, compute_us = 0, batch_rows = 0;
  int64_t timed = 0;  // responses with server timing summed above
};

std::string CodeName(int code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

struct Run {
  const Options& o;
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  std::vector<v1::QueryRequest> requests;  // one per variant
  Clock::time_point measure_start, end;
  int64_t rows_per_request = 0;  // policy modes: configurations asked for

  void Prepare(grpc::ClientContext* ctx) const {
    if (!o.client.auth_token.empty())
      ctx->AddMetadata("authorization", "Bearer " + o.client.auth_token);
    if (!o.client.route_key.empty()) ctx->AddMetadata("x-scn-route-key", o.client.route_key);
  }

  // Streams stamp a request id into each request, so every worker writes
  // its own copies (as many variants as fit in 8 MB, at least one).
  std::vector<v1::QueryRequest> OwnRequests(int w) const {
    const size_t bytes = std::max<size_t>(1, requests.front().ByteSizeLong());
    const size_t k = std::clamp<size_t>((8u << 20) / bytes, 1, requests.size());
    std::vector<v1::QueryRequest> mine;
    for (size_t i = 0; i < k; ++i) mine.push_back(requests[(w + i) % requests.size()]);
    return mine;
  }

  void Record(WorkerStats* s, Clock::time_point sent, const v1::QueryResponse& r, int code) const {
    const auto now = Clock::now();
    if (sent < measure_start || sent >= end) return;
    s->latency_us.push_back(std::chrono::duration<double, std::micro>(now - sent).count());
    if (code != 0) {
      ++s->errors[CodeName(code)];
      return;
    }
    ++s->ok;
    s->rows += rows_per_request > 0 ? rows_per_request : r.probabilities_size();
    s->queue_us += static_cast<double>(r.timing().queue_us());
    s->compute_us += static_cast<double>(r.timing().compute_us());
    s->batch_rows += static_cast<double>(r.timing().batch_rows());
    ++s->timed;
  }

  // Closed loop on one stream: `pipeline` requests in flight.
  void StreamClosed(int w, WorkerStats* s) {
    auto stub = v1::CollisionService::NewStub(channels[w % channels.size()]);
    grpc::ClientContext ctx;
    Prepare(&ctx);
    auto rw = stub->StreamQuery(&ctx);
    std::vector<v1::QueryRequest> mine = OwnRequests(w);
    std::unordered_map<uint64_t, Clock::time_point> sent;
    uint64_t next = static_cast<uint64_t>(w) << 40;
    int outstanding = 0;
    auto send = [&]() -> bool {
      v1::QueryRequest& req = mine[next % mine.size()];
      req.set_request_id(next);
      sent[next] = Clock::now();
      ++next;
      if (!rw->Write(req)) return false;
      ++outstanding;
      return true;
    };
    bool alive = true;
    for (int i = 0; i < o.pipeline && alive; ++i) alive = send();
    v1::QueryResponse resp;
    while (outstanding > 0 && rw->Read(&resp)) {
      --outstanding;
      auto it = sent.find(resp.request_id());
      if (it != sent.end()) {
        Record(s, it->second, resp, resp.status_code());
        sent.erase(it);
      }
      if (alive && Clock::now() < end) alive = send();
    }
    rw->WritesDone();
    while (rw->Read(&resp)) {
    }
    const grpc::Status st = rw->Finish();
    if (!st.ok()) ++s->errors[CodeName(st.error_code()) + " (stream)"];
  }

  // Open loop on one stream: a writer keeps the schedule, a reader records.
  void StreamOpen(int w, WorkerStats* s) {
    auto stub = v1::CollisionService::NewStub(channels[w % channels.size()]);
    grpc::ClientContext ctx;
    Prepare(&ctx);
    auto rw = stub->StreamQuery(&ctx);
    std::mutex mu;
    std::unordered_map<uint64_t, Clock::time_point> scheduled;
    std::atomic<int64_t> in_flight{0};
    std::atomic<bool> writer_done{false};
    std::vector<v1::QueryRequest> mine = OwnRequests(w);
    const double per_worker = o.rate / o.concurrency;
    const auto start = Clock::now();
    std::thread writer([&] {
      for (uint64_t k = 0;; ++k) {
        const auto t = start + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(k / per_worker));
        if (t >= end) break;
        std::this_thread::sleep_until(t);
        const uint64_t id = (static_cast<uint64_t>(w) << 40) | k;
        v1::QueryRequest& req = mine[k % mine.size()];
        {
          std::lock_guard<std::mutex> lock(mu);
          scheduled[id] = t;
        }
        req.set_request_id(id);
        in_flight.fetch_add(1);
        if (!rw->Write(req)) {
          in_flight.fetch_sub(1);
          break;
        }
      }
      writer_done.store(true);
      rw->WritesDone();
    });
    v1::QueryResponse resp;
    while (rw->Read(&resp)) {
      Clock::time_point t;
      {
        std::lock_guard<std::mutex> lock(mu);
        auto it = scheduled.find(resp.request_id());
        if (it == scheduled.end()) continue;
        t = it->second;
        scheduled.erase(it);
      }
      in_flight.fetch_sub(1);
      Record(s, t, resp, resp.status_code());
    }
    writer.join();
    const grpc::Status st = rw->Finish();
    if (!st.ok()) ++s->errors[CodeName(st.error_code()) + " (stream)"];
  }

  void UnaryClosed(int w, WorkerStats* s) {
    auto stub = v1::CollisionService::NewStub(channels[w % channels.size()]);
    for (uint64_t k = 0; Clock::now() < end; ++k) {
      grpc::ClientContext ctx;
      Prepare(&ctx);
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(o.deadline_ms));
      v1::QueryResponse resp;
      const auto t = Clock::now();
      const grpc::Status st = stub->Query(&ctx, requests[k % requests.size()], &resp);
      Record(s, t, resp, st.error_code());
    }
  }

  // Open loop with the callback API: calls leave on schedule, completions
  // arrive on gRPC's threads.
  void UnaryOpen(int w, WorkerStats* s) {
    auto stub = v1::CollisionService::NewStub(channels[w % channels.size()]);
    struct Call {
      grpc::ClientContext ctx;
      v1::QueryResponse resp;
      Clock::time_point scheduled;
    };
    std::mutex mu;
    std::condition_variable cv;
    int64_t in_flight = 0;
    const double per_worker = o.rate / o.concurrency;
    const auto start = Clock::now();
    for (uint64_t k = 0;; ++k) {
      const auto t = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(k / per_worker));
      if (t >= end) break;
      std::this_thread::sleep_until(t);
      auto* call = new Call();
      call->scheduled = t;
      Prepare(&call->ctx);
      call->ctx.set_deadline(std::chrono::system_clock::now() +
                             std::chrono::milliseconds(o.deadline_ms));
      {
        std::lock_guard<std::mutex> lock(mu);
        ++in_flight;
      }
      stub->async()->Query(&call->ctx, &requests[k % requests.size()], &call->resp,
                           [&, call](grpc::Status st) {
                             std::lock_guard<std::mutex> lock(mu);
                             Record(s, call->scheduled, call->resp, st.error_code());
                             delete call;
                             if (--in_flight == 0) cv.notify_all();
                           });
    }
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [&] { return in_flight == 0; });
  }
};

// GET http://host:port/metrics and read process_resident_memory_bytes.
double ScrapeRss(const std::string& hostport) {
  const size_t colon = hostport.rfind(':');
  if (colon == std::string::npos) return -1;
  const std::string host = hostport.substr(0, colon), port = hostport.substr(colon + 1);
  addrinfo hints{}, *res = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0) return -1;
  int fd = socket(res->ai_family, res->ai_socktype, res->ai_protocol);
  double rss = -1;
  if (fd >= 0 && connect(fd, res->ai_addr, res->ai_addrlen) == 0) {
    const std::string req =
        "GET /metrics HTTP/1.1\r\nHost: " + host + "\r\nConnection: close\r\n\r\n";
    (void)!write(fd, req.data(), req.size());
    std::string body;
    char buf[4096];
    ssize_t n;
    while ((n = read(fd, buf, sizeof(buf))) > 0) body.append(buf, n);
    const std::string key = "\nprocess_resident_memory_bytes ";
    const size_t at = body.find(key);
    if (at != std::string::npos) rss = std::atof(body.c_str() + at + key.size());
  }
  if (fd >= 0) close(fd);
  freeaddrinfo(res);
  return rss;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"scn_loadtest: load generator for the collision service"};
  app.add_option("--service,--target", o.client.target,
                 "collision service host:port (--target: the old spelling)")
      ->envname("SCN_TARGET")
      ->capture_default_str();
  app.add_option("--token", o.client.auth_token, "bearer token")->envname("SCN_TOKEN");
  app.add_option("--tls-ca", o.client.tls_ca_file, "PEM roots; enables TLS");
  app.add_option("--route-key", o.client.route_key, "x-scn-route-key metadata");
  app.add_option("--tls-server-name", o.client.tls_server_name, "certificate name to expect");
  app.add_option("--mode", o.mode,
                 "stream (StreamQuery of poses), unary (Query of poses), robot (a policy call "
                 "as configurations) or trajectory (the same call as a trajectory query)")
      ->check(CLI::IsMember({"stream", "unary", "robot", "trajectory"}))
      ->capture_default_str();
  app.add_option("--rollouts", o.rollouts, "robot/trajectory modes: T")->capture_default_str();
  app.add_option("--horizon", o.horizon, "robot/trajectory modes: H waypoints a rollout")
      ->capture_default_str();
  app.add_option("--checks", o.checks, "robot/trajectory modes: C checks a segment")
      ->capture_default_str();
  app.add_option("-c,--concurrency", o.concurrency, "workers (streams or unary callers)")
      ->capture_default_str();
  app.add_option("--connections", o.connections, "gRPC channels the workers share")
      ->capture_default_str();
  app.add_option("-r,--rate", o.rate, "requests/s in total (0: closed loop)")
      ->capture_default_str();
  app.add_option("-z,--duration", o.duration_s, "measured seconds")->capture_default_str();
  app.add_option("--warmup", o.warmup_s, "unmeasured seconds first")->capture_default_str();
  app.add_option("-b,--batch", o.batch, "poses per request")->capture_default_str();
  app.add_option("--pipeline", o.pipeline, "closed-loop requests in flight per stream")
      ->capture_default_str();
  app.add_option("--scene-points", o.scene_points)->capture_default_str();
  app.add_option("--object-points", o.object_points)->capture_default_str();
  app.add_option("--checker", o.checker, "checker to upload for (default: the server's)");
  app.add_option("--json", o.json_path, "write the report as JSON here ('-' for stdout)");
  app.add_option("--metrics", o.metrics, "server metrics host:port, to sample its memory");
  app.add_option("--metrics-interval", o.metrics_interval_s)->capture_default_str();
  app.add_option("--variants", o.variants, "distinct pose batches")->capture_default_str();
  app.add_option("--seed", o.seed)->capture_default_str();
  app.add_option("--deadline-ms", o.deadline_ms, "unary call deadline")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!o.client.tls_ca_file.empty()) o.client.tls = true;
  if (o.concurrency < 1 || o.connections < 1 || o.batch < 1 || o.pipeline < 1 || o.variants < 1 ||
      o.duration_s <= 0 || o.rate < 0 || o.rollouts < 1 || o.horizon < 1 || o.checks < 1) {
    std::fprintf(stderr,
                 "error: concurrency, connections, batch, pipeline and variants must be "
                 ">= 1, duration > 0 and rate >= 0\n");
    return 2;
  }

  // Set-up: upload the clouds through the client library.
  auto client = scn::client::CollisionClient::Connect(o.client);
  if (!client.ok()) {
    std::fprintf(stderr, "error: %s\n", client.status().ToString().c_str());
    return 1;
  }
  const scn::PointCloud scene = scn::client::SyntheticTableScene(o.scene_points, o.seed);
  const scn::PointCloud object = scn::client::SyntheticBoxObject(o.object_points);
  auto s = (*client)->UploadScene(scene.data(), scene.rows(), nullptr, o.checker);
  auto ob = s.ok() ? (*client)->UploadObject(object.data(), object.rows(), o.checker)
                   : absl::StatusOr<scn::client::UploadResult>(s.status());
  if (!s.ok() || !ob.ok()) {
    std::fprintf(stderr, "error: upload failed: %s\n",
                 (!s.ok() ? s.status() : ob.status()).ToString().c_str());
    return 1;
  }

  Run run{o, {}, {}, {}, {}};
  for (int i = 0; i < o.connections; ++i) {
    auto ch = scn::client::MakeChannel(o.client, i + 1);
    if (!ch.ok()) {
      std::fprintf(stderr, "error: %s\n", ch.status().ToString().c_str());
      return 1;
    }
    run.channels.push_back(*ch);
  }
  const scn::Pose X_WB(Eigen::Translation3d(-0.55, 0.0, 0.0));  // at the table's -x edge
  if (PolicyMode(o)) {
    o.batch = static_cast<int64_t>(o.rollouts) * o.horizon * o.checks;
    run.rows_per_request = o.batch;
  }
  for (int v = 0; v < o.variants && PolicyMode(o); ++v)
    run.requests.push_back(PolicyRequest(
        o, s->id, PolicyRollouts(o.rollouts, o.horizon, o.seed * 1000 + v), X_WB));
  for (int v = 0; v < o.variants && !PolicyMode(o); ++v) {
    v1::QueryRequest req;
    req.set_scene_id(s->id);
    const std::vector<float> poses = scn::client::RandomPoses(o.batch, o.seed * 1000 + v);
    req.mutable_poses()->set_object_id(ob->id);
    req.mutable_poses()->mutable_poses()->Add(poses.begin(), poses.end());
    run.requests.push_back(std::move(req));
  }

  const auto t0 = Clock::now();
  run.measure_start =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.warmup_s));
  run.end = run.measure_start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(o.duration_s));

  std::vector<std::pair<double, double>> rss;  // (seconds since start, bytes)
  std::atomic<bool> sampling{!o.metrics.empty()};
  std::thread sampler;
  if (sampling) {
    sampler = std::thread([&] {
      while (sampling.load()) {
        const auto now = Clock::now();
        if (now >= run.measure_start) {
          const double v = ScrapeRss(o.metrics);
          if (v > 0)
            rss.emplace_back(std::chrono::duration<double>(now - run.measure_start).count(), v);
        }
        const auto wake = now + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(o.metrics_interval_s));
        while (sampling.load() && Clock::now() < wake)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }

  std::vector<WorkerStats> stats(o.concurrency);
  std::vector<std::thread> workers;
  for (int w = 0; w < o.concurrency; ++w) {
    workers.emplace_back([&, w] {
      if (o.mode == "stream")
        o.rate > 0 ? run.StreamOpen(w, &stats[w]) : run.StreamClosed(w, &stats[w]);
      else
        o.rate > 0 ? run.UnaryOpen(w, &stats[w]) : run.UnaryClosed(w, &stats[w]);
    });
  }
  for (auto& t : workers) t.join();
  const auto t_end = Clock::now();
  if (sampler.joinable()) {
    const double v = ScrapeRss(o.metrics);
    sampling.store(false);
    sampler.join();
    if (v > 0)
      rss.emplace_back(std::chrono::duration<double>(t_end - run.measure_start).count(), v);
  }
  (void)(*client)->Release({s->id, ob->id});

  // Report.
  WorkerStats all;
  for (auto& w : stats) {
    all.latency_us.insert(all.latency_us.end(), w.latency_us.begin(), w.latency_us.end());
    all.ok += w.ok;
    all.rows += w.rows;
    for (const auto& [k, v] : w.errors) all.errors[k] += v;
    all.queue_us += w.queue_us;
    all.compute_us += w.compute_us;
    all.batch_rows += w.batch_rows;
    all.timed += w.timed;
  }
  int64_t errors = 0;
  for (const auto& [k, v] : all.errors) errors += v;
  const scn::client::LatencySummary lat = scn::client::Summarize(all.latency_us);
  const double secs = o.duration_s;
  const double rps = all.ok / secs, qps = all.rows / secs;
  const double avg_queue = all.timed ? all.queue_us / all.timed : 0;
  const double avg_compute = all.timed ? all.compute_us / all.timed : 0;
  const double avg_batch = all.timed ? all.batch_rows / all.timed : 0;

  std::printf("scn_loadtest: %s, %s loop%s, %d workers on %d connection(s), batch %lld, %.1f s\n",
              o.mode.c_str(), o.rate > 0 ? "open" : "closed",
              o.rate > 0
                  ? (" at " + std::to_string(static_cast<int64_t>(o.rate)) + " req/s").c_str()
                  : (", pipeline " + std::to_string(o.pipeline)).c_str(),
              o.concurrency, o.connections, (long long)o.batch, secs);
  std::printf("  requests   %lld ok, %lld errors\n", (long long)all.ok, (long long)errors);
  std::printf("  rate       %.1f requests/s, %.0f rows (%s)/s\n", rps, qps,
              PolicyMode(o) ? "configurations" : "poses");
  std::printf(
      "  latency ms min %.3f  mean %.3f  p50 %.3f  p90 %.3f  p99 %.3f  p99.9 %.3f  max %.3f\n",
      lat.min / 1e3, lat.mean / 1e3, lat.p50 / 1e3, lat.p90 / 1e3, lat.p99 / 1e3, lat.p999 / 1e3,
      lat.max / 1e3);
  std::printf("  server     queue %.0f us, compute %.0f us, batch %.0f rows (averages)\n",
              avg_queue, avg_compute, avg_batch);
  std::printf("  codes      OK %lld", (long long)all.ok);
  for (const auto& [k, v] : all.errors) std::printf(", %s %lld", k.c_str(), (long long)v);
  std::printf("\n");
  double rss_first = 0, rss_last = 0, rss_max = 0;
  if (!rss.empty()) {
    rss_first = rss.front().second;
    rss_last = rss.back().second;
    for (const auto& p : rss) rss_max = std::max(rss_max, p.second);
    std::printf("  server rss %.1f MB first, %.1f MB last, %.1f MB max (%zu samples)\n",
                rss_first / 1e6, rss_last / 1e6, rss_max / 1e6, rss.size());
  }

  if (!o.json_path.empty()) {
    nlohmann::json j = {
        {"mode", o.mode},
        {"loop", o.rate > 0 ? "open" : "closed"},
        {"rate", o.rate},
        {"concurrency", o.concurrency},
        {"connections", o.connections},
        {"pipeline", o.pipeline},
        {"batch", o.batch},
        {"rollouts", PolicyMode(o) ? o.rollouts : 0},
        {"horizon", PolicyMode(o) ? o.horizon : 0},
        {"checks_per_segment", PolicyMode(o) ? o.checks : 0},
        {"duration_s", secs},
        {"requests_ok", all.ok},
        {"errors", errors},
        {"errors_by_code", all.errors},
        {"requests_per_second", rps},
        {"queries_per_second", qps},
        {"latency_ms",
         {{"min", lat.min / 1e3},
          {"mean", lat.mean / 1e3},
          {"p50", lat.p50 / 1e3},
          {"p90", lat.p90 / 1e3},
          {"p99", lat.p99 / 1e3},
          {"p99.9", lat.p999 / 1e3},
          {"max", lat.max / 1e3}}},
        {"server_avg",
         {{"queue_us", avg_queue}, {"compute_us", avg_compute}, {"batch_rows", avg_batch}}},
        {"scene_id", s->id},
        {"object_id", ob->id},
    };
    if (!rss.empty()) {
      nlohmann::json samples = nlohmann::json::array();
      for (const auto& p : rss) samples.push_back({p.first, p.second});
      j["server_rss_bytes"] = {
          {"first", rss_first}, {"last", rss_last}, {"max", rss_max}, {"samples", samples}};
    }
    if (o.json_path == "-") {
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      if (auto st = scn::WriteFile(o.json_path, j.dump(2) + "\n"); !st.ok()) {
        std::fprintf(stderr, "error: %s\n", std::string(st.message()).c_str());
        return 1;
      }
    }
  }
  return errors == 0 ? 0 : 3;
}
