// Regression tests for the service's hardening: malformed messages, ids and
// frames, isolation of merged robot queries, the upload buffer budget, the
// drain, start-time checks, the metrics endpoint under slow clients, and
// HTTP/2 stream abuse. In-process where possible; loopback TCP where the
// transport itself is under test.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "core/geometry/pose.h"
#include "scn/collision/v1/collision_service.grpc.pb.h"
#include "server/service.h"
#include "tests/service/loopback.h"
#include "tests/service/test_checkers.h"

namespace scn::service {
namespace {

namespace v1 = ::scn::collision::v1;
using namespace std::chrono_literals;

constexpr char kMethod[] = "/scn.collision.v1.CollisionService/";
const std::vector<float> kScene = {0, 0, 0, 0.2f, 0.3f, 0.1f};
const std::vector<float> kObject = {0.01f, 0, 0, -0.01f, 0, 0};

grpc::ByteBuffer ToBytes(const std::string& s) {
  grpc::Slice slice(s);
  return grpc::ByteBuffer(&slice, 1);
}

std::string FromBytes(const grpc::ByteBuffer& bb) {
  std::vector<grpc::Slice> slices;
  (void)bb.Dump(&slices);
  std::string s;
  for (const auto& sl : slices) s.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  return s;
}

void Next(grpc::CompletionQueue* cq) {
  void* tag = nullptr;
  bool ok = false;
  ASSERT_TRUE(cq->Next(&tag, &ok));
}

// One unary call with raw request bytes.
grpc::Status RawUnary(const std::shared_ptr<grpc::Channel>& ch, const std::string& rpc,
                      const std::string& bytes, std::string* out) {
  grpc::GenericStub stub(ch);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  grpc::CompletionQueue cq;
  grpc::ByteBuffer resp;
  grpc::Status st;
  auto call = stub.PrepareUnaryCall(&ctx, kMethod + rpc, ToBytes(bytes), &cq);
  call->StartCall();
  call->Finish(&resp, &st, reinterpret_cast<void*>(1));
  Next(&cq);
  *out = FromBytes(resp);
  cq.Shutdown();
  void* tag;
  bool ok;
  while (cq.Next(&tag, &ok)) {
  }
  return st;
}

// A StreamQuery with raw messages: writes all, half-closes, reads all.
grpc::Status RawStream(const std::shared_ptr<grpc::Channel>& ch,
                       const std::vector<std::string>& messages,
                       std::vector<v1::QueryResponse>* responses) {
  grpc::GenericStub stub(ch);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  grpc::CompletionQueue cq;
  void* tag;
  bool ok;
  auto call = stub.PrepareCall(&ctx, std::string(kMethod) + "StreamQuery", &cq);
  call->StartCall(reinterpret_cast<void*>(1));
  cq.Next(&tag, &ok);
  for (const std::string& m : messages) {
    call->Write(ToBytes(m), reinterpret_cast<void*>(2));
    cq.Next(&tag, &ok);
  }
  call->WritesDone(reinterpret_cast<void*>(3));
  cq.Next(&tag, &ok);
  for (;;) {
    grpc::ByteBuffer bb;
    call->Read(&bb, reinterpret_cast<void*>(4));
    if (!cq.Next(&tag, &ok) || !ok) break;
    v1::QueryResponse r;
    r.ParseFromString(FromBytes(bb));
    responses->push_back(r);
  }
  grpc::Status st;
  call->Finish(&st, reinterpret_cast<void*>(5));
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return st;
}

std::vector<float> PoseRows(const std::vector<Vec3>& t) {
  std::vector<float> out(12 * t.size());
  for (size_t i = 0; i < t.size(); ++i) PoseToRow12(MakePose(Mat3::Identity(), t[i]), &out[12 * i]);
  return out;
}

class HardeningTest : public ::testing::Test {
 protected:
  void Start(const std::function<void(ServerConfig*)>& tweak = nullptr) {
    stats_ = std::make_shared<testing::SphereStats>();
    testing::RegisterSphere(&registry_, stats_);
    ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.metrics_listen = "127.0.0.1:0";
    c.checkers = {"sphere"};
    c.log_requests = false;
    c.drain_grace_ms = 0;
    c.shutdown_timeout_ms = 3000;
    c.robot_points_per_link = 32;
    if (tweak) tweak(&c);
    auto s = CollisionServer::Start(c, registry_);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = std::move(*s);
    channel_ = server_->InProcessChannel();
    client::ClientOptions o;
    o.deadline = 10s;
    client_ = std::make_unique<client::CollisionClient>(channel_, o);
  }
  std::string Scene() {
    auto r = client_->UploadScene(kScene.data(), kScene.size() / 3);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->id : "";
  }
  std::string Object() {
    auto r = client_->UploadObject(kObject.data(), kObject.size() / 3);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->id : "";
  }
  v1::QueryRequest PoseRequest(uint64_t id, const std::string& scene, const std::string& object) {
    v1::QueryRequest req;
    req.set_request_id(id);
    req.set_scene_id(scene);
    req.mutable_poses()->set_object_id(object);
    for (float v : PoseRows({Vec3(0, 0, 0.02)})) req.mutable_poses()->add_poses(v);
    return req;
  }

  checkers::CheckerCatalogue registry_;
  std::shared_ptr<testing::SphereStats> stats_;
  std::unique_ptr<CollisionServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<client::CollisionClient> client_;
};

// ---------------------------------------------------------------- malformed input

TEST_F(HardeningTest, UnparseableStreamMessageIsAnsweredAndTheStreamGoesOn) {
  Start();
  const std::string scene = Scene(), object = Object();
  std::vector<v1::QueryResponse> got;
  const grpc::Status st =
      RawStream(channel_,
                {PoseRequest(1, scene, object).SerializeAsString(), std::string("\x12\x64" "abc"),
                 PoseRequest(3, scene, object).SerializeAsString(),
                 PoseRequest(4, scene, object).SerializeAsString()},
                &got);
  EXPECT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(got.size(), 4u);
  int ok = 0, invalid = 0;
  for (const auto& r : got) {
    if (r.status_code() == 0) {
      ++ok;
      EXPECT_EQ(r.collision_size(), 1);
    } else {
      ++invalid;
      EXPECT_EQ(r.status_code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
      EXPECT_NE(r.status_message().find("request 2 of the stream"), std::string::npos)
          << r.status_message();
    }
  }
  EXPECT_EQ(ok, 3);
  EXPECT_EQ(invalid, 1);
}

TEST_F(HardeningTest, UnparseableUnaryBodiesAreInvalidArgumentNamingTheMessage) {
  Start();
  std::string out;
  for (const char* rpc : {"Query", "UploadScene", "UploadObject", "Release", "GetServerInfo"}) {
    const grpc::Status st = RawUnary(channel_, rpc, std::string("\x12\x64" "abc"), &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << rpc;
    EXPECT_NE(st.error_message().find("scn.collision.v1."), std::string::npos)
        << rpc << ": " << st.error_message();
  }
  // Invalid UTF-8 in a string field.
  v1::QueryRequest req;
  req.set_scene_id("x");
  std::string bytes = req.SerializeAsString();
  bytes.back() = '\xff';
  EXPECT_EQ(RawUnary(channel_, "Query", bytes, &out).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(HardeningTest, HugeAndMalformedIdsAreInvalidArgumentWithShortMessages) {
  Start();
  const std::string object = Object();
  const std::string huge(100000, 's');
  auto r = client_->QueryPoses(huge, object, PoseRows({Vec3(0, 0, 0.1)}).data(), 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  EXPECT_LT(r.status().message().size(), 500u);
  r = client_->QueryPoses("scene id\n", object, PoseRows({Vec3(0, 0, 0.1)}).data(), 1);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  v1::ReleaseRequest rel;
  rel.add_ids(huge);
  std::string out;
  const grpc::Status st = RawUnary(channel_, "Release", rel.SerializeAsString(), &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_LT(st.error_message().size(), 500u);
}

TEST_F(HardeningTest, CoordinatesBeyondTheBoundAreRefusedNamingTheField) {
  Start();
  const std::vector<float> far = {2e6f, 0, 0};
  auto up = client_->UploadScene(far.data(), 1);
  ASSERT_FALSE(up.ok());
  EXPECT_EQ(up.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(up.status().message().find("points"), std::string::npos) << up.status();
  const Pose X_WM = MakePose(Mat3::Identity(), Vec3(-1e38, 0, 0));
  up = client_->UploadScene(kScene.data(), 2, &X_WM);
  ASSERT_FALSE(up.ok());
  EXPECT_NE(up.status().message().find("x_wm: translation"), std::string::npos) << up.status();
}

TEST_F(HardeningTest, StreamedOverLimitMessagePrintsTheLimitOnce) {
  Start([](ServerConfig* c) { c->max_cloud_points = 4; });
  v1::UploadResponse resp;
  grpc::ClientContext ctx;
  auto stub = v1::CollisionService::NewStub(channel_);
  auto writer = stub->UploadSceneStream(&ctx, &resp);
  v1::UploadSceneRequest chunk;
  for (int i = 0; i < 15; ++i) chunk.add_points(0.01f * i);
  writer->Write(chunk);
  writer->WritesDone();
  const grpc::Status st = writer->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  const std::string& m = st.error_message();
  EXPECT_EQ(m.find(" 4 "), m.rfind(" 4 ")) << m;
  EXPECT_NE(m.find("--max-cloud-points"), std::string::npos) << m;
}

// ---------------------------------------------------------------- isolation, budgets, drain

TEST_F(HardeningTest, MergedRobotQueryDoesNotFailForAnotherRequestsFailure) {
  // One worker that waits to merge: both requests go into one ScoreLinks
  // call, which throws for B's poses (its base is far along x).
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->batch_wait_when_idle = true;
    c->max_batch_delay_us = 300000;
    c->checker_params = {"throw_beyond_x=3"};
  });
  const std::string scene = Scene();
  client::RobotQuery a, b;
  for (int i = 0; i < 7; ++i) a.joints.push_back(0.0);
  a.joints[3] = -1.5;
  a.joints[5] = 1.5;
  b = a;
  a.X_WB = MakePose(Mat3::Identity(), Vec3(0, 0, 0));
  b.X_WB = MakePose(Mat3::Identity(), Vec3(10, 0, 0));
  auto fa = std::async(std::launch::async, [&] { return client_->QueryRobot(scene, a); });
  auto fb = std::async(std::launch::async, [&] { return client_->QueryRobot(scene, b); });
  auto ra = fa.get();
  auto rb = fb.get();
  EXPECT_TRUE(ra.ok()) << ra.status();
  EXPECT_FALSE(rb.ok());
  EXPECT_EQ(rb.status().code(), absl::StatusCode::kInternal) << rb.status();
  EXPECT_NE(server_->RenderMetrics().find("scn_batch_requests_sum 4"), std::string::npos)
      << "the two requests were not merged; the test proves nothing\n"
      << server_->RenderMetrics();
}

TEST_F(HardeningTest, OpenUploadStreamsShareOneBufferBudget) {
  Start([](ServerConfig* c) { c->max_upload_buffer_bytes = 1 << 20; });
  auto stub = v1::CollisionService::NewStub(channel_);
  v1::UploadSceneRequest chunk;
  chunk.set_total_points(1'000'000);  // a promise; must not reserve 12 MB
  for (int i = 0; i < 3 * 60000; ++i) chunk.add_points(0.001f * (i % 100));  // 720 kB
  v1::UploadResponse ra, rb;
  grpc::ClientContext ca, cb;
  auto a = stub->UploadSceneStream(&ca, &ra);
  ASSERT_TRUE(a->Write(chunk));  // A holds 720 kB and stays open
  std::this_thread::sleep_for(100ms);
  auto b = stub->UploadSceneStream(&cb, &rb);
  b->Write(chunk);  // 720 kB more would pass 1 MiB
  b->WritesDone();
  const grpc::Status sb = b->Finish();
  EXPECT_EQ(sb.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << sb.error_message();
  EXPECT_NE(sb.error_message().find("--max-upload-buffer-bytes"), std::string::npos);
  a->WritesDone();
  EXPECT_TRUE(a->Finish().ok());
  // A's bytes are returned once it is done: the same upload now fits.
  std::this_thread::sleep_for(100ms);
  grpc::ClientContext cc;
  v1::UploadResponse rc;
  auto c = stub->UploadSceneStream(&cc, &rc);
  c->Write(chunk);
  c->WritesDone();
  const grpc::Status sc = c->Finish();
  EXPECT_TRUE(sc.ok()) << sc.error_message();
}

TEST_F(HardeningTest, UnaryCallArrivingWhileDrainingGetsUnavailable) {
  Start([](ServerConfig* c) { c->checker_params = {"delay_ms=800"}; });
  const std::string scene = Scene(), object = Object();
  const std::vector<float> poses = PoseRows({Vec3(0, 0, 0.02)});
  auto slow = std::async(std::launch::async,
                         [&] { return client_->QueryPoses(scene, object, poses.data(), 1); });
  std::this_thread::sleep_for(200ms);
  std::thread stopper([&] { server_->Shutdown(0ms, 3000ms); });
  std::this_thread::sleep_for(200ms);  // draining; the slow query still runs
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 5s);
  v1::QueryResponse resp;
  auto stub = v1::CollisionService::NewStub(channel_);
  const grpc::Status st = stub->Query(&ctx, PoseRequest(5, scene, object), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  EXPECT_TRUE(slow.get().ok());
  stopper.join();
}

TEST(HardeningStart, CacheBudgetBelowOneSceneAndObjectIsRefused) {
  checkers::CheckerCatalogue registry;
  testing::RegisterSphere(&registry, std::make_shared<testing::SphereStats>());
  ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "";
  c.checkers = {"sphere"};
  c.cache_bytes = 500;
  auto s = CollisionServer::Start(c, registry);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("--cache-bytes"), std::string::npos) << s.status();
}

// ---------------------------------------------------------------- transport

using testing::HttpGet;

TEST_F(HardeningTest, SlowAndIdleHttpClientsDoNotBlockHealthOrMetrics) {
  Start([](ServerConfig* c) {
    c->metrics_max_connections = 128;
    c->metrics_request_timeout_ms = 500;
  });
  const int port = server_->metrics_port();
  // One client sending a request a byte every 100 ms, for 3 s.
  std::atomic<bool> stop{false};
  std::thread slow([&] {
    const int fd = testing::ConnectLoopback(port);
    const std::string req = "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n";
    for (size_t i = 0; i < req.size() && !stop.load(); ++i) {
      if (::send(fd, &req[i], 1, MSG_NOSIGNAL) != 1) break;
      std::this_thread::sleep_for(100ms);
    }
    ::close(fd);
  });
  // And 300 sockets that connect and say nothing, more than the endpoint
  // holds at once.
  std::vector<int> idle;
  for (int i = 0; i < 300; ++i) idle.push_back(testing::ConnectLoopback(port));
  int answered = 0;
  for (int i = 0; i < 10; ++i) {
    const std::string path = i % 2 ? "/metrics" : "/healthz";
    const std::string r = HttpGet(port, path, 3000ms);
    answered += r.find("200 OK") != std::string::npos;
  }
  stop.store(true);
  slow.join();
  for (int fd : idle) ::close(fd);
  EXPECT_EQ(answered, 10);
  EXPECT_NE(HttpGet(port, "/metrics", 3000ms).find("scn_serving 1"), std::string::npos);
}

TEST_F(HardeningTest, RapidStreamResetsDoNotStarveOtherClients) {
  Start([](ServerConfig* c) { c->max_concurrent_streams = 32; });
  const std::string scene = Scene(), object = Object();
  const std::string target = "127.0.0.1:" + std::to_string(server_->port());
  // The victim: another connection, connected and answered once before the
  // abuse starts.
  auto victim_channel = grpc::CreateChannel(target, grpc::InsecureChannelCredentials());
  client::ClientOptions o;
  // Answered is the check, not how fast: the wait while the abuse lasts is
  // gRPC's (no rapid-reset defence in 1.51) and grows with the machine's
  // load, up to 2.7 s here idle and past 10 s under a parallel test run, so
  // the deadline only bounds a victim that is never served.
  o.deadline = 60s;
  client::CollisionClient victim(victim_channel, o);
  const std::vector<float> poses = PoseRows({Vec3(0, 0, 0.02)});
  ASSERT_TRUE(victim.QueryPoses(scene, object, poses.data(), 1).ok());
  // The abuser: its own connection, opening StreamQuery calls and cancelling
  // each at once, as fast as it can, for 2 s.
  std::atomic<bool> stop{false};
  std::atomic<int64_t> resets{0};
  std::thread abuser([&] {
    grpc::ChannelArguments args;
    args.SetInt("scn.abuser", 1);  // a connection of its own
    auto ch = grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
    grpc::GenericStub stub(ch);
    grpc::CompletionQueue cq;
    struct Call {
      grpc::ClientContext ctx;
      std::unique_ptr<grpc::GenericClientAsyncReaderWriter> rw;
      grpc::Status st;
      int pending = 2;
    };
    int64_t outstanding = 0;
    auto drain_one = [&](gpr_timespec deadline) {
      void* tag;
      bool ok;
      if (cq.AsyncNext(&tag, &ok, deadline) != grpc::CompletionQueue::GOT_EVENT) return false;
      auto* c = static_cast<Call*>(tag);
      if (--c->pending == 0) {
        delete c;
        --outstanding;
      }
      return true;
    };
    const auto end = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < end) {
      auto* c = new Call;
      c->rw = stub.PrepareCall(&c->ctx, std::string(kMethod) + "StreamQuery", &cq);
      c->rw->StartCall(c);
      c->ctx.TryCancel();
      c->rw->Finish(&c->st, c);
      ++outstanding;
      resets.fetch_add(1);
      while (outstanding > 256) drain_one(gpr_inf_future(GPR_CLOCK_MONOTONIC));
      while (drain_one(gpr_time_0(GPR_CLOCK_MONOTONIC))) {
      }
    }
    while (outstanding > 0) drain_one(gpr_inf_future(GPR_CLOCK_MONOTONIC));
    cq.Shutdown();
    void* tag;
    bool ok;
    while (cq.Next(&tag, &ok)) {
    }
  });
  std::this_thread::sleep_for(200ms);
  int ok = 0, total = 0;
  absl::Status first_error;
  const auto end = std::chrono::steady_clock::now() + 1500ms;
  double slowest_ms = 0;
  while (std::chrono::steady_clock::now() < end) {
    ++total;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = victim.QueryPoses(scene, object, poses.data(), 1);
    slowest_ms = std::max(
        slowest_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ok += r.ok();
    if (!r.ok() && first_error.ok()) first_error = r.status();
  }
  abuser.join();
  EXPECT_GT(resets.load(), 100) << "the abuser did not get going";
  // Every query of the other client is answered. How long they wait while
  // the abuse lasts is a figure, not a check (printed below): gRPC 1.51 has
  // no rapid-reset defence of its own (docs/service.md).
  EXPECT_GE(total, 1);
  EXPECT_EQ(ok, total) << first_error;
  RecordProperty("resets", static_cast<int>(resets.load()));
  RecordProperty("victim_queries", total);
  RecordProperty("victim_slowest_ms", static_cast<int>(slowest_ms));
  std::printf("rapid resets: %ld streams opened and cancelled; victim %d queries, slowest %.1f ms\n",
              static_cast<long>(resets.load()), total, slowest_ms);
}

}  // namespace
}  // namespace scn::service
