// In-process tests of the collision service: every RPC and its error paths,
// through the C++ client library (and the raw stub where the client would
// not send such a request), on an in-process channel.
#include "server/service.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <future>
#include <thread>

#include "client/collision_client.h"
#include "client/synthetic.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/pose.h"
#include "core/robot/kinematics.h"
#include "scn/collision/v1/collision_service.grpc.pb.h"
#include "tests/service/loopback.h"
#include "tests/service/test_checkers.h"

namespace scn::service {
namespace {

namespace v1 = ::scn::collision::v1;
using client::CollisionClient;
using client::QueryResult;
using testing::SphereStats;
using namespace std::chrono_literals;

// Scene points (M) for the sphere checker: a pose is in collision when its
// translation is within 5 cm of one of them.
const std::vector<float> kScene = {0, 0, 0, 0.2f, 0.3f, 0.1f, -0.3f, -0.5f, 0.05f};
const std::vector<float> kObject = {0.01f, 0, 0, -0.01f, 0, 0, 0, 0.01f, 0, 0, -0.01f, 0};

std::vector<float> Poses(const std::vector<Vec3>& translations, const Mat3& R = Mat3::Identity()) {
  std::vector<float> out(12 * translations.size());
  for (size_t i = 0; i < translations.size(); ++i)
    PoseToRow12(MakePose(R, translations[i]), out.data() + 12 * i);
  return out;
}

// The three canonical poses: colliding, free, out of volume.
const std::vector<float> kPoses = Poses({Vec3(0, 0, 0.02), Vec3(0, 0, 0.2), Vec3(2, 0, 0.1)});

using testing::HttpGet;

class ServiceTest : public ::testing::Test {
 protected:
  void Start(const std::function<void(ServerConfig*)>& tweak = nullptr) {
    stats_ = std::make_shared<SphereStats>();
    testing::RegisterSphere(&registry_, stats_);
    testing::RegisterSphere(&registry_, stats_, "thrower", /*always_throw=*/true);
    checkers::RegisterBuiltinCheckers(&registry_);
    ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.metrics_listen = "127.0.0.1:0";
    c.checkers = {"sphere", "point-distance", "thrower"};
    c.log_requests = false;
    c.drain_grace_ms = 0;
    c.shutdown_timeout_ms = 3000;
    c.robot_points_per_link = 64;
    c.workers = 2;
    if (tweak) tweak(&c);
    auto s = CollisionServer::Start(c, registry_);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = std::move(*s);
    client_ = MakeClient("");
    stub_ = v1::CollisionService::NewStub(server_->InProcessChannel());
  }

  std::unique_ptr<CollisionClient> MakeClient(const std::string& token) {
    client::ClientOptions o;
    o.auth_token = token;
    o.deadline = 10s;
    return std::make_unique<CollisionClient>(server_->InProcessChannel(), o);
  }

  std::string UploadScene(const std::vector<float>& cloud = kScene,
                          const std::string& checker = "sphere") {
    auto r = client_->UploadScene(cloud.data(), cloud.size() / 3, nullptr, checker);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->id : "";
  }
  std::string UploadObject(const std::string& checker = "sphere") {
    auto r = client_->UploadObject(kObject.data(), kObject.size() / 3, checker);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->id : "";
  }

  grpc::Status RawQuery(const v1::QueryRequest& req, v1::QueryResponse* resp) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    return stub_->Query(&ctx, req, resp);
  }

  checkers::CheckerCatalogue registry_;
  std::shared_ptr<SphereStats> stats_;
  std::unique_ptr<CollisionServer> server_;
  std::unique_ptr<CollisionClient> client_;
  std::unique_ptr<v1::CollisionService::Stub> stub_;
};

void ExpectCode(const absl::Status& st, absl::StatusCode code, const std::string& needle = "") {
  EXPECT_EQ(st.code(), code) << st;
  if (!needle.empty()) {
    EXPECT_NE(st.message().find(needle), std::string::npos) << st;
  }
}

// ---------------------------------------------------------------- info, health

TEST_F(ServiceTest, ServerInfoListsCheckersLimitsAndVersions) {
  Start();
  auto info = client_->GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->api_version, "scn.collision.v1");
  EXPECT_FALSE(info->grpc_version.empty());
  EXPECT_FALSE(info->protobuf_version.empty());
  EXPECT_EQ(info->default_checker, "sphere");
  ASSERT_EQ(info->checkers.size(), 3u);
  bool saw_pd = false;
  for (const auto& c : info->checkers) {
    if (c.name != "point-distance") continue;
    saw_pd = true;
    EXPECT_TRUE(c.exact);
    EXPECT_FALSE(c.probabilistic);
    EXPECT_TRUE(c.robot_queries);
    EXPECT_EQ(c.metadata.at("kind"), "baseline");
  }
  EXPECT_TRUE(saw_pd);
  EXPECT_EQ(info->max_cloud_points, 2'000'000);
  EXPECT_EQ(info->max_batch_poses, 4096);
  EXPECT_FALSE(info->auth_required);
}

TEST_F(ServiceTest, HealthServesThenDrains) {
  Start([](ServerConfig* c) { c->drain_grace_ms = 400; });
  auto h = client_->Health();
  ASSERT_TRUE(h.ok()) << h.status();
  EXPECT_EQ(*h, "SERVING");
  EXPECT_EQ(*client_->Health("scn.collision.v1.CollisionService"), "SERVING");
  const std::string scene = UploadScene(), object = UploadObject();
  auto done = std::async(std::launch::async, [&] { server_->Shutdown(); });
  std::this_thread::sleep_for(100ms);
  EXPECT_FALSE(server_->serving());
  EXPECT_EQ(*client_->Health(), "NOT_SERVING");
  // Still answering during the grace period.
  auto r = client_->QueryPoses(scene, object, kPoses.data(), 3);
  EXPECT_TRUE(r.ok()) << r.status();
  done.get();
}

// ---------------------------------------------------------------- uploads

TEST_F(ServiceTest, UploadIdsAreContentHashesAndReuploadIsACacheHit) {
  Start();
  auto a = client_->UploadScene(kScene.data(), 3, nullptr, "sphere");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->id.rfind("scene-", 0), 0u);
  EXPECT_EQ(a->id.size(), 6u + 32u);
  EXPECT_FALSE(a->cache_hit);
  EXPECT_EQ(a->points_in, 3);
  EXPECT_EQ(a->points_kept, 3);
  EXPECT_EQ(a->checker, "sphere");
  auto b = client_->UploadScene(kScene.data(), 3, nullptr, "");  // "" = the default, sphere
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->id, a->id);
  EXPECT_TRUE(b->cache_hit);
  // Another checker or another frame is another encoding.
  auto c = client_->UploadScene(kScene.data(), 3, nullptr, "point-distance");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_NE(c->id, a->id);
  const Pose X_WM = MakePose(Mat3::Identity(), Vec3(0, 0, 0.1));
  auto d = client_->UploadScene(kScene.data(), 3, &X_WM, "sphere");
  ASSERT_TRUE(d.ok());
  EXPECT_NE(d->id, a->id);
  auto o = client_->UploadObject(kObject.data(), 4, "sphere");
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->id.rfind("object-", 0), 0u);
  EXPECT_NEAR(o->centroid_O.norm(), 0.0, 1e-6);
  EXPECT_GE(server_->cache_stats().hits, 1);
}

TEST_F(ServiceTest, StreamedUploadMatchesUnaryUpload) {
  Start();
  const PointCloud cloud = client::SyntheticTableScene(1000);
  client::ClientOptions o;
  o.stream_chunk_points = 128;  // 8 chunks
  CollisionClient chunked(server_->InProcessChannel(), o);
  auto s = chunked.UploadScene(cloud.data(), cloud.rows(), nullptr, "point-distance");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->points_in, 1000);
  auto u = client_->UploadScene(cloud.data(), cloud.rows(), nullptr, "point-distance");
  ASSERT_TRUE(u.ok()) << u.status();
  EXPECT_EQ(u->id, s->id);
  EXPECT_TRUE(u->cache_hit);
  auto obj = chunked.UploadObject(cloud.data(), cloud.rows(), "point-distance");
  ASSERT_TRUE(obj.ok()) << obj.status();
  EXPECT_EQ(obj->points_in, 1000);
}

TEST_F(ServiceTest, UploadErrorsSayWhatWasWrong) {
  Start([](ServerConfig* c) { c->max_cloud_points = 500; });
  ExpectCode(client_->UploadScene(kScene.data(), 0).status(), absl::StatusCode::kInvalidArgument,
             "empty");
  std::vector<float> nan_cloud = kScene;
  nan_cloud[4] = std::nanf("");
  ExpectCode(client_->UploadScene(nan_cloud.data(), 3).status(), absl::StatusCode::kInvalidArgument,
             "NaN");
  nan_cloud[4] = INFINITY;
  ExpectCode(client_->UploadObject(nan_cloud.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "infinite");
  const PointCloud big = client::SyntheticTableScene(600);
  ExpectCode(client_->UploadScene(big.data(), 600).status(), absl::StatusCode::kResourceExhausted,
             "--max-cloud-points");
  client::ClientOptions o;
  o.stream_chunk_points = 100;
  CollisionClient chunked(server_->InProcessChannel(), o);
  ExpectCode(chunked.UploadScene(big.data(), 600).status(), absl::StatusCode::kResourceExhausted,
             "total_points 600");
  ExpectCode(client_->UploadScene(kScene.data(), 3, nullptr, "no-such").status(),
             absl::StatusCode::kNotFound, "not loaded");
  Pose sheared = Pose::Identity();
  sheared.linear()(0, 1) = 0.5;
  ExpectCode(client_->UploadScene(kScene.data(), 3, &sheared).status(),
             absl::StatusCode::kInvalidArgument, "x_wm");

  // What the client library never sends: odd value counts, a short frame,
  // headers on later chunks.
  grpc::ClientContext ctx;
  v1::UploadSceneRequest req;
  req.mutable_points()->Add(kScene.begin(), kScene.begin() + 4);
  v1::UploadResponse resp;
  grpc::Status st = stub_->UploadScene(&ctx, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("not a multiple of 3"), std::string::npos);
  grpc::ClientContext ctx2;
  req.Clear();
  req.mutable_points()->Add(kScene.begin(), kScene.end());
  for (int i = 0; i < 5; ++i) req.add_x_wm(0);
  st = stub_->UploadScene(&ctx2, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("x_wm has 5 values"), std::string::npos);
  {
    grpc::ClientContext c3;
    auto w = stub_->UploadSceneStream(&c3, &resp);
    v1::UploadSceneRequest chunk;
    chunk.mutable_points()->Add(kScene.begin(), kScene.end());
    w->Write(chunk);
    chunk.set_checker("sphere");
    w->Write(chunk);
    w->WritesDone();
    st = w->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("only the first chunk"), std::string::npos);
  }
  {
    // No total_points: the limit trips as the chunks add up.
    grpc::ClientContext c5;
    auto w = stub_->UploadSceneStream(&c5, &resp);
    v1::UploadSceneRequest chunk;
    for (int i = 0; i < 3; ++i) {
      chunk.Clear();
      chunk.mutable_points()->Add(big.data() + 600 * i, big.data() + 600 * (i + 1));
      if (!w->Write(chunk)) break;
    }
    w->WritesDone();
    st = w->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
    EXPECT_NE(st.error_message().find("passed 500 points"), std::string::npos);
  }
  {
    grpc::ClientContext c4;
    auto w = stub_->UploadObjectStream(&c4, &resp);
    v1::UploadObjectRequest chunk;
    chunk.set_total_points(1'000'000);
    chunk.mutable_points()->Add(kObject.begin(), kObject.end());
    w->Write(chunk);
    w->WritesDone();
    st = w->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
    EXPECT_NE(st.error_message().find("total_points"), std::string::npos);
  }
}

TEST_F(ServiceTest, OversizeMessagesAreRefused) {
  Start([](ServerConfig* c) { c->max_message_bytes = 4096; });
  const PointCloud cloud = client::SyntheticTableScene(1000);  // 12 kB of floats
  ExpectCode(client_->UploadScene(cloud.data(), cloud.rows()).status(),
             absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(client_->UploadScene(kScene.data(), 3).ok());  // small ones still pass
}

// ---------------------------------------------------------------- queries

TEST_F(ServiceTest, UnaryQueryScoresFlagsAndEchoesTheRequest) {
  Start();
  const std::string scene = UploadScene(), object = UploadObject();
  auto r = client_->QueryPoses(scene, object, kPoses.data(), 3, std::nullopt, 42);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->request_id, 42u);
  EXPECT_EQ(r->probabilities, (std::vector<float>{1, 0, 0}));
  EXPECT_EQ(r->collision, (std::vector<uint8_t>{1, 0, 0}));
  EXPECT_EQ(r->out_of_volume, (std::vector<uint8_t>{0, 0, 1}));
  EXPECT_FLOAT_EQ(r->threshold, 0.5f);
  EXPECT_EQ(r->timing.batch_rows, 3);
  EXPECT_GE(r->timing.batch_requests, 1);
  // A threshold of 1 makes nothing collide (collision iff p > threshold).
  r = client_->QueryPoses(scene, object, kPoses.data(), 3, 1.0f);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->collision, (std::vector<uint8_t>{0, 0, 0}));
  EXPECT_FLOAT_EQ(r->threshold, 1.0f);
  // No poses: an empty answer.
  r = client_->QueryPoses(scene, object, nullptr, 0);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->probabilities.empty());
}

TEST_F(ServiceTest, WorldFrameScenesConvertPosesAtTheEdge) {
  Start();
  const std::string object = UploadObject();
  const Pose X_WM = MakePose(AxisAngle(Vec3::UnitZ(), M_PI / 2) * AxisAngle(Vec3::UnitX(), 0.3),
                             Vec3(1.0, 2.0, 0.5));
  std::vector<float> cloud_W(kScene.size());
  for (size_t i = 0; i < kScene.size() / 3; ++i) {
    const Vec3 p_W = X_WM * Vec3(kScene[3 * i], kScene[3 * i + 1], kScene[3 * i + 2]);
    for (int k = 0; k < 3; ++k) cloud_W[3 * i + k] = static_cast<float>(p_W[k]);
  }
  auto s = client_->UploadScene(cloud_W.data(), 3, &X_WM, "sphere");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->points_kept, 3);  // the cloud landed back in the volume
  std::vector<float> poses_W(kPoses.size());
  const Mat3 R = AxisAngle(Vec3(1, 2, 3), 0.7);
  const std::vector<float> poses_M = Poses({Vec3(0, 0, 0.02), Vec3(0, 0, 0.2), Vec3(2, 0, 0.1)}, R);
  for (int i = 0; i < 3; ++i)
    PoseToRow12(X_WM * PoseFromRow12(poses_M.data() + 12 * i), poses_W.data() + 12 * i);
  auto r = client_->QueryPoses(s->id, object, poses_W.data(), 3);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->collision, (std::vector<uint8_t>{1, 0, 0}));
  EXPECT_EQ(r->out_of_volume, (std::vector<uint8_t>{0, 0, 1}));
}

TEST_F(ServiceTest, QueryErrorsSayWhatWasWrong) {
  Start([](ServerConfig* c) { c->max_poses_per_request = 10; });
  const std::string scene = UploadScene(), object = UploadObject();
  const std::string pd_object = UploadObject("point-distance");
  ExpectCode(client_->QueryPoses("scene-nope", object, kPoses.data(), 3).status(),
             absl::StatusCode::kNotFound, "upload it again");
  ExpectCode(client_->QueryPoses(scene, "object-nope", kPoses.data(), 3).status(),
             absl::StatusCode::kNotFound, "poses.object_id");
  ExpectCode(client_->QueryPoses(object, object, kPoses.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "is an object id");
  ExpectCode(client_->QueryPoses(scene, scene, kPoses.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "is a scene id");
  ExpectCode(client_->QueryPoses(scene, pd_object, kPoses.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "encoded by checker 'point-distance'");
  ExpectCode(client_->QueryPoses("", object, kPoses.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "scene_id is empty");
  ExpectCode(client_->QueryPoses(scene, object, kPoses.data(), 3, 1.5f).status(),
             absl::StatusCode::kInvalidArgument, "threshold");
  std::vector<float> bad = kPoses;
  bad[12 + 10] = std::nanf("");
  ExpectCode(client_->QueryPoses(scene, object, bad.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "pose 1 has a NaN");
  bad = kPoses;
  bad[24 + 1] = 0.3f;  // pose 2 is sheared
  ExpectCode(client_->QueryPoses(scene, object, bad.data(), 3).status(),
             absl::StatusCode::kInvalidArgument, "pose 2: rotation is not orthonormal");
  bad = kPoses;
  for (int k : {0, 4, 8}) bad[k] = -1;  // a reflection
  ExpectCode(client_->QueryPoses(scene, object, bad.data(), 1).status(),
             absl::StatusCode::kInvalidArgument, "determinant");
  const std::vector<float> many = client::RandomPoses(11);
  ExpectCode(client_->QueryPoses(scene, object, many.data(), 11).status(),
             absl::StatusCode::kResourceExhausted, "--max-poses-per-request");

  v1::QueryRequest req;
  v1::QueryResponse resp;
  req.set_scene_id(scene);
  grpc::Status st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("neither poses nor robot"), std::string::npos);
  req.mutable_poses()->set_object_id(object);
  req.mutable_poses()->mutable_poses()->Add(kPoses.begin(), kPoses.begin() + 13);
  st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("13 values"), std::string::npos);
  // The server is still fine.
  EXPECT_TRUE(client_->QueryPoses(scene, object, kPoses.data(), 3).ok());
}

TEST_F(ServiceTest, CheckerExceptionsBecomeInternalAndTheServerCarriesOn) {
  Start();
  const std::vector<float> cloud = kScene;
  auto s = client_->UploadScene(cloud.data(), 3, nullptr, "thrower");
  auto o = client_->UploadObject(kObject.data(), 4, "thrower");
  ASSERT_TRUE(s.ok() && o.ok());
  ExpectCode(client_->QueryPoses(s->id, o->id, kPoses.data(), 3).status(),
             absl::StatusCode::kInternal, "told to throw");
  const std::string scene = UploadScene(), object = UploadObject();
  EXPECT_TRUE(client_->QueryPoses(scene, object, kPoses.data(), 3).ok());
}

TEST_F(ServiceTest, StreamAnswersEveryRequestAndErrorsStayPerRequest) {
  Start();
  const std::string scene = UploadScene(), object = UploadObject();
  auto stream = client_->OpenStream(10s);
  ASSERT_TRUE(stream.ok()) << stream.status();
  for (uint64_t id = 1; id <= 20; ++id) {
    const std::string s = id == 7 ? "scene-missing" : scene;
    ASSERT_TRUE((*stream)->SendPoses(id, s, object, kPoses.data(), 3));
  }
  ASSERT_TRUE((*stream)->WritesDone());
  std::map<uint64_t, QueryResult> got;
  QueryResult r;
  while ((*stream)->Read(&r)) got[r.request_id] = r;
  EXPECT_TRUE((*stream)->Finish().ok());
  ASSERT_EQ(got.size(), 20u);
  for (const auto& [id, res] : got) {
    if (id == 7) {
      ExpectCode(res.status, absl::StatusCode::kNotFound, "scene-missing");
      continue;
    }
    EXPECT_TRUE(res.status.ok()) << id << " " << res.status;
    EXPECT_EQ(res.collision, (std::vector<uint8_t>{1, 0, 0})) << id;
  }
}

TEST_F(ServiceTest, ConcurrentRequestsForOneSceneAreMerged) {
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->max_batch_delay_us = 20000;
    c->checker_params = {"delay_ms=50"};
  });
  const std::string scene = UploadScene(), object = UploadObject();
  auto stream = client_->OpenStream(20s);
  ASSERT_TRUE(stream.ok());
  for (uint64_t id = 0; id < 8; ++id)
    ASSERT_TRUE((*stream)->SendPoses(id, scene, object, kPoses.data(), 3));
  (*stream)->WritesDone();
  int max_merged = 0, n = 0;
  QueryResult r;
  while ((*stream)->Read(&r)) {
    ASSERT_TRUE(r.status.ok()) << r.status;
    max_merged = std::max(max_merged, r.timing.batch_requests);
    ++n;
  }
  EXPECT_TRUE((*stream)->Finish().ok());
  EXPECT_EQ(n, 8);
  EXPECT_GE(max_merged, 2);
  EXPECT_LT(stats_->calls.load(), 8);  // fewer engine calls than requests
  EXPECT_EQ(stats_->rows.load(), 24);
  EXPECT_NE(server_->RenderMetrics().find("scn_batch_requests_bucket"), std::string::npos);
}

TEST_F(ServiceTest, FullQueueFailsFastWithResourceExhausted) {
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->max_queued_requests = 2;
    c->checker_params = {"delay_ms=150"};
  });
  const std::string scene = UploadScene(), object = UploadObject();
  auto stream = client_->OpenStream(20s);
  ASSERT_TRUE(stream.ok());
  for (uint64_t id = 0; id < 8; ++id)
    ASSERT_TRUE((*stream)->SendPoses(id, scene, object, kPoses.data(), 3));
  (*stream)->WritesDone();
  int ok = 0, exhausted = 0;
  QueryResult r;
  while ((*stream)->Read(&r)) {
    if (r.status.ok()) {
      ++ok;
    } else {
      ExpectCode(r.status, absl::StatusCode::kResourceExhausted, "queue is full");
      ++exhausted;
    }
  }
  EXPECT_TRUE((*stream)->Finish().ok());
  EXPECT_EQ(ok + exhausted, 8);
  EXPECT_GE(exhausted, 1);
  EXPECT_GE(ok, 1);
}

TEST_F(ServiceTest, ExpiredDeadlinesSkipTheWork) {
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->checker_params = {"delay_ms=250"};
  });
  const std::string scene = UploadScene(), object = UploadObject();
  auto first = std::async(std::launch::async, [&] {
    return client_->QueryPoses(scene, object, kPoses.data(), 3).status();
  });
  std::this_thread::sleep_for(60ms);  // the first occupies the only worker
  client::ClientOptions o;
  o.deadline = 50ms;
  CollisionClient hasty(server_->InProcessChannel(), o);
  ExpectCode(hasty.QueryPoses(scene, object, kPoses.data(), 3).status(),
             absl::StatusCode::kDeadlineExceeded);
  EXPECT_TRUE(first.get().ok());
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(stats_->calls.load(), 1);  // the expired request never ran
}

TEST_F(ServiceTest, CancelledStreamsSkipQueuedWork) {
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->checker_params = {"delay_ms=200"};
  });
  const std::string scene = UploadScene(), object = UploadObject();
  {
    auto stream = client_->OpenStream(20s);
    ASSERT_TRUE(stream.ok());
    ASSERT_TRUE((*stream)->SendPoses(1, scene, object, kPoses.data(), 3));
    std::this_thread::sleep_for(50ms);
    for (uint64_t id = 2; id < 6; ++id)
      ASSERT_TRUE((*stream)->SendPoses(id, scene, object, kPoses.data(), 3));
    std::this_thread::sleep_for(50ms);
    (*stream)->Cancel();
    QueryResult r;
    while ((*stream)->Read(&r)) {
    }
    EXPECT_EQ((*stream)->Finish().code(), absl::StatusCode::kCancelled);
  }
  std::this_thread::sleep_for(400ms);
  EXPECT_EQ(stats_->calls.load(), 1);
  EXPECT_NE(server_->RenderMetrics().find("code=\"CANCELLED\""), std::string::npos);
  // The server is still fine.
  EXPECT_TRUE(client_->QueryPoses(scene, object, kPoses.data(), 3).ok());
}

// ---------------------------------------------------------------- cache

TEST_F(ServiceTest, ReleaseDropsEntriesButNotQueriesInFlight) {
  Start([](ServerConfig* c) { c->checker_params = {"delay_ms=150"}; });
  const std::string scene = UploadScene(), object = UploadObject();
  auto running = std::async(std::launch::async,
                            [&] { return client_->QueryPoses(scene, object, kPoses.data(), 3); });
  std::this_thread::sleep_for(50ms);
  std::vector<std::string> missing;
  auto released = client_->Release({scene, object, "scene-unknown"}, &missing);
  ASSERT_TRUE(released.ok()) << released.status();
  EXPECT_EQ(*released, 2);
  EXPECT_EQ(missing, std::vector<std::string>{"scene-unknown"});
  auto r = running.get();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->collision, (std::vector<uint8_t>{1, 0, 0}));
  ExpectCode(client_->QueryPoses(scene, object, kPoses.data(), 3).status(),
             absl::StatusCode::kNotFound);
  EXPECT_EQ(server_->cache_stats().releases, 2);
}

TEST_F(ServiceTest, EvictionKeepsTheBudgetAndNeverBreaksAQueryInFlight) {
  // Sphere scenes of 3 points cost ~1.1 kB with their entry: room for two.
  Start([](ServerConfig* c) {
    c->cache_bytes = 3000;
    c->checkers = {"sphere"};  // a point-distance scene alone needs ~3 MB: refused at start
    c->checker_params = {"delay_ms=150"};
  });
  const std::string object = UploadObject();
  const std::string a = UploadScene();
  auto running = std::async(std::launch::async,
                            [&] { return client_->QueryPoses(a, object, kPoses.data(), 3); });
  std::this_thread::sleep_for(50ms);
  std::vector<float> other = kScene;
  for (int k = 0; k < 3; ++k) {
    other[0] += 0.01f;
    UploadScene(other);
  }
  const CacheStats s = server_->cache_stats();
  EXPECT_GE(s.evictions, 1);
  EXPECT_LE(s.bytes, 3000);
  auto r = running.get();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->collision, (std::vector<uint8_t>{1, 0, 0}));
  ExpectCode(client_->QueryPoses(a, object, kPoses.data(), 3).status(), absl::StatusCode::kNotFound,
             "evicted");
  EXPECT_NE(server_->RenderMetrics().find("scn_cache_evictions_total"), std::string::npos);
}

// ---------------------------------------------------------------- robot

TEST_F(ServiceTest, RobotConfigurationsScoreLinksAndSelfCollision) {
  Start();
  // Put the robot base where the hand of the initial configuration lands at
  // (0.1, 0.1, 0.1) in M, with a scene point there.
  panda::JointVector q0;
  for (int i = 0; i < 7; ++i) q0[i] = panda::kInitialConfiguration[i];
  const auto frames = panda::ForwardKinematics(q0, 0.08);
  const Vec3 p_BH = frames[static_cast<int>(panda::Frame::kHand)].translation();
  const Pose X_WB = MakePose(Mat3::Identity(), Vec3(0.1, 0.1, 0.1) - p_BH);
  const std::vector<float> cloud = {0.1f, 0.1f, 0.1f};
  const std::string scene = UploadScene(cloud), object = UploadObject();

  client::RobotQuery rq;
  rq.joints.assign(q0.data(), q0.data() + 7);
  panda::JointVector q1 = q0;
  q1[1] += 0.8;  // the shoulder swings the hand away
  rq.joints.insert(rq.joints.end(), q1.data(), q1.data() + 7);
  panda::JointVector q2 = q0;
  q2[3] = 0.0;  // beyond joint 4's upper limit
  rq.joints.insert(rq.joints.end(), q2.data(), q2.data() + 7);
  rq.X_WB = X_WB;
  rq.return_links = true;
  auto r = client_->QueryRobot(scene, rq);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->probabilities.size(), 3u);
  EXPECT_EQ(r->collision[0], 1);
  EXPECT_EQ(r->collision[1], 0) << "self " << int(r->self_collision[1]) << " p "
                                << r->probabilities[1] << " links "
                                << ::testing::PrintToString(r->link_probabilities);
  EXPECT_EQ(r->within_limits, (std::vector<uint8_t>{1, 1, 0}));
  EXPECT_EQ(r->self_collision[0], 0);
  ASSERT_EQ(r->num_links, 10);
  ASSERT_EQ(r->link_probabilities.size(), 30u);
  EXPECT_EQ(r->link_probabilities[7], 1.f);  // link order: link1..link7, hand, fingers
  EXPECT_EQ(r->link_probabilities[0], 0.f);

  // An attached object 10 cm along the hand's z axis, in collision with a
  // scene point placed there.
  rq.joints.assign(q0.data(), q0.data() + 7);
  rq.attached_object_id = object;
  rq.X_HO = MakePose(Mat3::Identity(), Vec3(0, 0, 0.1));
  r = client_->QueryRobot(scene, rq);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->num_links, 11);
  ASSERT_EQ(r->link_probabilities.size(), 11u);

  // Errors.
  rq.attached_object_id = "object-missing";
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kNotFound,
             "robot.attached_object_id");
  rq.attached_object_id.clear();
  rq.joints.push_back(0.0);
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kInvalidArgument,
             "not a multiple of 7");
  rq.joints.assign(q0.data(), q0.data() + 7);
  rq.openings = {0.5};
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kInvalidArgument,
             "finger opening");
  rq.openings = {0.01, 0.02};
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kInvalidArgument,
             "openings has 2 values");
  rq.openings.clear();
  rq.joints[2] = std::nan("");
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kInvalidArgument,
             "joint 3 is NaN");
  v1::QueryRequest req;
  v1::QueryResponse resp;
  req.set_scene_id(scene);
  for (int i = 0; i < 7; ++i) req.mutable_robot()->add_joints(0);
  req.mutable_robot()->set_attached_object_id(object);  // no x_ho
  grpc::Status st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("needs robot.x_ho"), std::string::npos);
}

// Rollouts of float32 rows: A swings the hand from away onto the scene
// point (collides part-way), B stays away (free), C has no waypoints.
TEST_F(ServiceTest, TrajectoriesAreCutAtTheirFirstCollisionAndAnswerAsRobotQueries) {
  Start();
  panda::JointVector q0;
  for (int i = 0; i < 7; ++i) q0[i] = panda::kInitialConfiguration[i];
  const auto frames = panda::ForwardKinematics(q0, 0.08);
  const Vec3 p_BH = frames[static_cast<int>(panda::Frame::kHand)].translation();
  const Pose X_WB = MakePose(Mat3::Identity(), Vec3(0.1, 0.1, 0.1) - p_BH);
  const std::string scene = UploadScene({0.1f, 0.1f, 0.1f});
  panda::JointVector away = q0;
  away[1] += 0.8;
  panda::JointVector away2 = away;
  away2[0] += 0.3;
  std::vector<float> joints;
  auto add = [&](const panda::JointVector& q) {
    for (int j = 0; j < 7; ++j) joints.push_back(static_cast<float>(q[j]));
  };
  add(away), add(0.5 * (away + q0)), add(q0), add(away);  // A: 3 waypoints
  add(away), add(away2);                                  // B: 1 waypoint
  add(away);                                              // C: none
  const std::vector<int32_t> counts = {3, 1, 0};
  const int C = 5;
  client::TrajectoryRequest tq;
  tq.rollouts.joints = joints.data();
  tq.rollouts.waypoint_counts = counts.data();
  tq.rollouts.num_rollouts = 3;
  tq.rollouts.checks_per_segment = C;
  tq.rollouts.return_step_probabilities = true;
  tq.X_WB = X_WB;
  auto t = client_->QueryTrajectories(scene, tq);
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->first_collision.size(), 3u);

  // The same configurations as one robot query, reduced here.
  client::RobotQuery rq;
  size_t row = 0;
  for (int32_t W : counts) {
    for (int32_t k = 0; k < W; ++k, ++row)
      for (int s = 1; s <= C; ++s)
        for (int j = 0; j < 7; ++j) {
          const double a = joints[row * 7 + j], b = joints[(row + 1) * 7 + j];
          rq.joints.push_back(a + (static_cast<double>(s) / C) * (b - a));
        }
    ++row;
  }
  rq.X_WB = X_WB;
  auto r = client_->QueryRobot(scene, rq);
  ASSERT_TRUE(r.ok()) << r.status();
  size_t i = 0;
  for (size_t k = 0; k < counts.size(); ++k) {
    int first = -1;
    for (int c = 0; c < counts[k] * C; ++c)
      if (first < 0 && (r->collision[i + c] || !r->within_limits[i + c])) first = c;
    EXPECT_EQ(t->first_collision[k], first) << "rollout " << k;
    i += counts[k] * C;
  }
  EXPECT_GT(t->first_collision[0], 0);  // A collides, after some free checks
  EXPECT_EQ(t->cause[0], static_cast<uint8_t>(CollisionCause::kScene));
  EXPECT_LT(t->first_collision[0], 3 * C);
  EXPECT_EQ(t->first_collision[1], -1);
  EXPECT_EQ(t->first_collision[2], -1);
  EXPECT_EQ(t->step_probabilities.size(), static_cast<size_t>(t->first_collision[0] + 1 + C));
  EXPECT_LT(t->checks_scored, 4 * C);  // A's last segment was never scored
  EXPECT_FLOAT_EQ(t->threshold, 0.5f);

  // Bad input: clear errors, and the server goes on answering.
  tq.attached_object_id = "object-missing";
  ExpectCode(client_->QueryTrajectories(scene, tq).status(), absl::StatusCode::kNotFound,
             "trajectory.attached_object_id");
  tq.attached_object_id.clear();
  tq.rollouts.opening = 0.5;
  ExpectCode(client_->QueryTrajectories(scene, tq).status(), absl::StatusCode::kInvalidArgument,
             "finger opening");
  tq.rollouts.opening = 0.08;
  std::vector<float> nan_joints = joints;
  nan_joints[7 * 2 + 3] = std::nanf("");
  tq.rollouts.joints = nan_joints.data();
  ExpectCode(client_->QueryTrajectories(scene, tq).status(), absl::StatusCode::kInvalidArgument,
             "NaN");
  tq.rollouts.joints = joints.data();
  ExpectCode(client_->QueryTrajectories("scene-missing", tq).status(),
             absl::StatusCode::kNotFound, "not in the cache");
  v1::QueryRequest req;
  v1::QueryResponse resp;
  req.set_scene_id(scene);
  v1::TrajectoryQuery* raw = req.mutable_trajectory();
  raw->add_waypoint_counts(1);
  for (int k = 0; k < 14; ++k) raw->add_joints(0.f);
  raw->set_checks_per_segment(0);
  grpc::Status st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("checks_per_segment"), std::string::npos) << st.error_message();
  raw->set_checks_per_segment(1);
  raw->set_waypoint_counts(0, 2);  // one row short
  st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("trajectory.joints has 14 values"), std::string::npos)
      << st.error_message();
  raw->set_waypoint_counts(0, -1);
  st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  raw->set_waypoint_counts(0, 1);
  raw->set_checks_per_segment(2'000'000);  // 2M checks: over --max-checks-per-request
  st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  raw->set_checks_per_segment(2);
  raw->add_x_ho(1.f);
  st = RawQuery(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  raw->clear_x_ho();
  st = RawQuery(req, &resp);
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.trajectory().first_collision_size(), 1);
  EXPECT_EQ(resp.probabilities_size(), 0);  // no per-configuration vectors
}

TEST_F(ServiceTest, RobotQueriesNeedRobotSupport) {
  Start([](ServerConfig* c) { c->robot = false; });
  const std::string scene = UploadScene();
  client::RobotQuery rq;
  rq.joints.assign(7, 0.0);
  ExpectCode(client_->QueryRobot(scene, rq).status(), absl::StatusCode::kFailedPrecondition,
             "robot queries");
}

TEST_F(ServiceTest, RobotMeshDirectoryIsUsedOrRefusedAtStart) {
  // A directory that does not exist is refused at start, naming the flag.
  ServerConfig bad;
  bad.listen = "127.0.0.1:0";
  bad.metrics_listen = "";
  bad.checkers = {"sphere"};
  bad.robot_meshes = "/nonexistent/robot/meshes";
  testing::RegisterSphere(&registry_, std::make_shared<SphereStats>());
  auto refused = CollisionServer::Start(bad, registry_);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--robot-meshes"), std::string::npos)
      << refused.status();

  // The shared franka_description meshes stand in for a user's directory.
  const std::string meshes = SCN_SHARED_DIR "/assets/franka_panda/collision";
  if (!std::filesystem::exists(meshes + "/link0.stl"))
    GTEST_SKIP() << "needs the shared Panda collision meshes at " << meshes;
  ASSERT_NO_FATAL_FAILURE(Start([&](ServerConfig* c) { c->robot_meshes = meshes; }));
  const std::string scene = UploadScene();
  client::RobotQuery rq;
  rq.joints = {-1.2215, -1.5416, -0.3666, -2.2358, 0.5335, 1.0491, -0.1469};
  auto r = client_->QueryRobot(scene, rq);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->probabilities.size(), 1u);
}

// ---------------------------------------------------------------- auth, metrics, drain

TEST_F(ServiceTest, BearerTokenGuardsEveryRpc) {
  Start([](ServerConfig* c) { c->auth_token = "s3cret"; });
  auto anon = MakeClient("");
  auto wrong = MakeClient("guess");
  auto good = MakeClient("s3cret");
  ExpectCode(anon->GetServerInfo().status(), absl::StatusCode::kUnauthenticated, "bearer token");
  ExpectCode(wrong->UploadScene(kScene.data(), 3).status(), absl::StatusCode::kUnauthenticated);
  client::ClientOptions o;
  o.stream_chunk_points = 1;
  o.auth_token = "guess";
  CollisionClient chunked(server_->InProcessChannel(), o);
  ExpectCode(chunked.UploadObject(kObject.data(), 4).status(), absl::StatusCode::kUnauthenticated);
  ExpectCode(anon->Release({"x"}).status(), absl::StatusCode::kUnauthenticated);
  ExpectCode(anon->QueryPoses("s", "o", kPoses.data(), 3).status(),
             absl::StatusCode::kUnauthenticated);
  auto stream = anon->OpenStream(5s);
  ASSERT_TRUE(stream.ok());
  QueryResult r;
  EXPECT_FALSE((*stream)->Read(&r));
  EXPECT_EQ((*stream)->Finish().code(), absl::StatusCode::kUnauthenticated);
  auto info = good->GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_TRUE(info->auth_required);
  auto s = good->UploadScene(kScene.data(), 3);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(anon->Health().ok());  // health stays open for load balancers
}

TEST_F(ServiceTest, MetricsEndpointServesPrometheusText) {
  Start();
  const std::string scene = UploadScene(), object = UploadObject();
  ASSERT_TRUE(client_->QueryPoses(scene, object, kPoses.data(), 3).ok());
  (void)client_->QueryPoses("scene-none", object, kPoses.data(), 3);
  // RPCs and query counts are recorded when the work is done on the server,
  // just after the client has its answer, and in no fixed order between the
  // two queries: poll until both queries' counters are there.
  std::string http;
  for (int i = 0; i < 100; ++i) {
    http = HttpGet(server_->metrics_port(), "/metrics");
    if (http.find("code=\"NOT_FOUND\",rpc=\"Query\"") != std::string::npos &&
        http.find("scn_query_requests_total{code=\"OK\",kind=\"poses\"} 1") != std::string::npos)
      break;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_NE(http.find("HTTP/1.1 200 OK"), std::string::npos) << http.substr(0, 200);
  EXPECT_NE(http.find("text/plain; version=0.0.4"), std::string::npos);
  for (const char* needle :
       {// prometheus-cpp writes labels in name order
        "scn_rpc_requests_total{code=\"OK\",rpc=\"UploadScene\"} 1",
        "scn_rpc_requests_total{code=\"NOT_FOUND\",rpc=\"Query\"} 1",
        "scn_query_requests_total{code=\"OK\",kind=\"poses\"} 1",
        "scn_query_rows_total{kind=\"poses\"} 3", "scn_query_queue_seconds_bucket",
        "scn_query_compute_seconds_bucket", "scn_rpc_latency_seconds_bucket{rpc=\"Query\"",
        "scn_batch_rows_bucket", "scn_cache_hits_total", "scn_cache_misses_total",
        "scn_cache_evictions_total", "scn_cache_bytes", "scn_queue_requests 0", "scn_serving 1",
        "process_resident_memory_bytes", "scn_build_info{"})
    EXPECT_NE(http.find(needle), std::string::npos) << needle;
  EXPECT_NE(HttpGet(server_->metrics_port(), "/healthz").find("200 OK"), std::string::npos);
  EXPECT_NE(HttpGet(server_->metrics_port(), "/nope").find("404"), std::string::npos);
}

TEST_F(ServiceTest, ShutdownAnswersAcceptedStreamRequestsThenCloses) {
  Start([](ServerConfig* c) {
    c->workers = 1;
    c->checker_params = {"delay_ms=80"};
  });
  const std::string scene = UploadScene(), object = UploadObject();
  client::ClientOptions o;
  o.target = "127.0.0.1:" + std::to_string(server_->port());
  auto tcp = CollisionClient::Connect(o);
  ASSERT_TRUE(tcp.ok());
  auto stream = (*tcp)->OpenStream(20s);
  ASSERT_TRUE(stream.ok());
  for (uint64_t id = 0; id < 4; ++id) {
    ASSERT_TRUE((*stream)->SendPoses(id, scene, object, kPoses.data(), 3, 0.5f + 0.01f * id));
  }
  std::this_thread::sleep_for(30ms);
  const auto t0 = std::chrono::steady_clock::now();
  auto done = std::async(std::launch::async, [&] { server_->Shutdown(0ms, 5000ms); });
  int ok = 0;
  QueryResult r;
  while ((*stream)->Read(&r)) ok += r.status.ok();
  const absl::Status fin = (*stream)->Finish();
  done.get();
  EXPECT_EQ(ok, 4);  // every request the server had read was answered
  ExpectCode(fin, absl::StatusCode::kUnavailable, "shutting down");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 4s);
}

}  // namespace
}  // namespace scn::service

namespace scn::service {
namespace {

// When the learned engine is built in, the served answers must be the
// engine's own, bit for bit (the batcher merges and splits, nothing else).
TEST(LearnedService, ServedProbabilitiesEqualTheEngine) {
  const checkers::CheckerCatalogue& registry = checkers::BuiltinCheckers();
  ServerConfig c;
  c.listen = "127.0.0.1:0";
  c.metrics_listen = "";
  c.checkers = {"learned-random"};
  c.robot = false;
  c.log_requests = false;
  c.workers = 1;
  c.drain_grace_ms = 0;
  auto server = CollisionServer::Start(c, registry);
  ASSERT_TRUE(server.ok()) << server.status();
  CollisionClient client((*server)->InProcessChannel(), client::ClientOptions{});
  const PointCloud scene = client::SyntheticTableScene(8192);
  const PointCloud object = client::SyntheticBoxObject(1024);
  auto s = client.UploadScene(scene.data(), scene.rows());
  auto o = client.UploadObject(object.data(), object.rows());
  ASSERT_TRUE(s.ok() && o.ok()) << s.status() << o.status();
  const std::vector<float> poses = client::RandomPoses(300, 4);
  auto stream = client.OpenStream(60s);
  ASSERT_TRUE(stream.ok());
  for (uint64_t id = 0; id < 3; ++id)
    ASSERT_TRUE((*stream)->SendPoses(id, s->id, o->id, poses.data() + 1200 * id, 100));
  (*stream)->WritesDone();
  std::map<uint64_t, QueryResult> got;
  QueryResult r;
  while ((*stream)->Read(&r)) got[r.request_id] = r;
  ASSERT_TRUE((*stream)->Finish().ok());
  ASSERT_EQ(got.size(), 3u);

  checkers::CheckerEnvironment env;
  env.workers = 1;
  auto engine = registry.Create("learned-random", {}, env);
  ASSERT_TRUE(engine.ok()) << engine.status();
  auto se = engine->checker->EncodeScene(scene.data(), scene.rows());
  auto oe = engine->checker->EncodeObject(object.data(), object.rows());
  ASSERT_TRUE(se.ok() && oe.ok());
  std::vector<float> p(300);
  std::vector<uint8_t> f(300);
  ASSERT_TRUE(engine->checker->ScorePoses(**se, **oe, poses.data(), 300, p.data(), f.data()).ok());
  for (uint64_t id = 0; id < 3; ++id) {
    ASSERT_TRUE(got[id].status.ok()) << got[id].status;
    for (int i = 0; i < 100; ++i) {
      EXPECT_EQ(got[id].probabilities[i], p[100 * id + i]) << id << " " << i;
      EXPECT_EQ(got[id].out_of_volume[i], f[100 * id + i]);
    }
  }
}

// Engine parameters from --checker-param: a scene point budget is applied
// and reported, a bad one is refused with a clear error.
TEST(LearnedService, ScenePointBudgetParameter) {
  const checkers::CheckerCatalogue& registry = checkers::BuiltinCheckers();
  checkers::CheckerEnvironment env;
  env.workers = 1;
  checkers::ParamMap params = {{"max_scene_points", "2048"}};
  auto engine = registry.Create("learned-random", params, env);
  ASSERT_TRUE(engine.ok()) << engine.status();
  EXPECT_EQ(engine->metadata["scene_points"], "2048");
  const PointCloud scene = client::SyntheticTableScene(8192);
  auto se = engine->checker->EncodeScene(scene.data(), scene.rows());
  ASSERT_TRUE(se.ok()) << se.status();
  EXPECT_EQ((*se)->points_kept, 2048);
  for (const char* bad : {"-5", "many"}) {
    params["max_scene_points"] = bad;
    auto refused = registry.Create("learned-random", params, env);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(std::string(refused.status().message()).find("max_scene_points"), std::string::npos);
  }
}

}  // namespace
}  // namespace scn::service
