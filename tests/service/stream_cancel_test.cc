// Regression tests for StreamQuery streams that end while requests are in
// flight: cancelled after their answers were read, cancelled before, and
// dropped by a client process that was killed. With fewer in-flight slots
// than requests, reads are re-armed from the batcher's worker threads, and a
// worker still holding the reactor when another thread finished the call
// once aborted the server ("pure virtual method called"). The server runs in
// this process and is reached over loopback TCP, like any client would.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "core/geometry/pose.h"
#include "server/service.h"
#include "tests/service/test_checkers.h"

extern char** environ;

namespace scn::service {
namespace {

using namespace std::chrono_literals;

// Set in a child process of this binary: "host:port scene_id object_id".
constexpr char kChildEnv[] = "SCN_STREAM_CANCEL_TEST_CHILD";
constexpr int kInflightLimit = 2;
constexpr int kRequestsPerStream = 3;  // more than kInflightLimit
constexpr int64_t kPosesPerRequest = 1000;

const std::vector<float> kScene = {0, 0, 0, 0.2f, 0.3f, 0.1f};
const std::vector<float> kObject = {0.01f, 0, 0, -0.01f, 0, 0};

// n poses X_WO, n x 12 row-major, spread over the box so some collide.
std::vector<float> Poses(int64_t n) {
  std::vector<float> out(12 * n);
  for (int64_t i = 0; i < n; ++i)
    PoseToRow12(MakePose(Mat3::Identity(), Vec3(0.0002 * i, 0, 0.02)), &out[12 * i]);
  return out;
}

client::ClientOptions Options() {
  client::ClientOptions o;
  o.deadline = 10s;
  return o;
}

// A client on a connection of its own to `target`.
std::unique_ptr<client::CollisionClient> Connect(const std::string& target, int connection) {
  grpc::ChannelArguments args;
  args.SetInt("scn.test_connection", connection);  // no subchannel sharing
  return std::make_unique<client::CollisionClient>(
      grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args), Options());
}

// The child's part of ClientProcessKilledMidStreamLeavesTheServerUp: opens
// streams, sends every request, says so on stdout and waits to be killed.
[[noreturn]] void RunClientToBeKilled(const std::string& spec) {
  char target[256], scene[256], object[256];
  if (std::sscanf(spec.c_str(), "%255s %255s %255s", target, scene, object) != 3) std::_Exit(2);
  auto c = Connect(target, 1);
  const std::vector<float> poses = Poses(kPosesPerRequest);
  std::vector<std::unique_ptr<client::QueryStream>> streams;
  for (int s = 0; s < 4; ++s) {
    auto stream = c->OpenStream();
    if (!stream.ok()) std::_Exit(3);
    for (int i = 0; i < kRequestsPerStream; ++i)
      if (!(*stream)->SendPoses(i + 1, scene, object, poses.data(), kPosesPerRequest))
        std::_Exit(4);
    streams.push_back(std::move(*stream));
  }
  // One answer on the first stream, so the others are surely being served.
  client::QueryResult r;
  if (!streams[0]->Read(&r)) std::_Exit(5);
  std::fputs("sent\n", stdout);
  std::fflush(stdout);
  for (;;) std::this_thread::sleep_for(1s);
}

class StreamCancelTest : public ::testing::Test {
 protected:
  void Start() {
    stats_ = std::make_shared<testing::SphereStats>();
    testing::RegisterSphere(&registry_, stats_);
    ServerConfig c;
    c.listen = "127.0.0.1:0";
    c.metrics_listen = "";
    c.checkers = {"sphere"};
    c.log_requests = false;
    c.drain_grace_ms = 0;
    c.shutdown_timeout_ms = 3000;
    c.max_inflight_per_stream = kInflightLimit;
    c.max_poses_per_request = kPosesPerRequest;
    c.max_message_bytes = 65536;
    auto s = CollisionServer::Start(c, registry_);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = std::move(*s);
    target_ = "127.0.0.1:" + std::to_string(server_->port());
    client_ = Connect(target_, 0);
    auto scene = client_->UploadScene(kScene.data(), kScene.size() / 3);
    ASSERT_TRUE(scene.ok()) << scene.status();
    auto object = client_->UploadObject(kObject.data(), kObject.size() / 3);
    ASSERT_TRUE(object.ok()) << object.status();
    scene_ = scene->id;
    object_ = object->id;
  }

  // The server still serves: Health and GetServerInfo on a fresh connection.
  void ExpectServing(int connection) {
    auto c = Connect(target_, connection);
    auto health = c->Health();
    ASSERT_TRUE(health.ok()) << health.status();
    EXPECT_EQ(*health, "SERVING");
    auto info = c->GetServerInfo();
    ASSERT_TRUE(info.ok()) << info.status();
  }

  std::unique_ptr<client::QueryStream> OpenAndSend(client::CollisionClient* c) {
    auto stream = c->OpenStream();
    EXPECT_TRUE(stream.ok()) << stream.status();
    if (!stream.ok()) return nullptr;
    for (int i = 0; i < kRequestsPerStream; ++i)
      EXPECT_TRUE((*stream)->SendPoses(i + 1, scene_, object_, poses_.data(), kPosesPerRequest));
    return std::move(*stream);
  }

  checkers::CheckerCatalogue registry_;
  std::shared_ptr<testing::SphereStats> stats_;
  std::unique_ptr<CollisionServer> server_;
  std::string target_, scene_, object_;
  std::unique_ptr<client::CollisionClient> client_;
  const std::vector<float> poses_ = Poses(kPosesPerRequest);
};

int Iterations() {
  const char* n = std::getenv("SCN_STREAM_CANCEL_ITERATIONS");
  return n != nullptr ? std::atoi(n) : 300;
}

// Runs `loop(client, thread)` on kClientThreads threads, each with a
// connection of its own: more threads than cores make the server's threads
// lose the CPU at any point, which is what the lifetime races need.
constexpr int kClientThreads = 4;
void OnClientThreads(const std::string& target,
                     const std::function<void(client::CollisionClient*, int)>& loop) {
  std::vector<std::thread> threads;
  for (int t = 0; t < kClientThreads; ++t)
    threads.emplace_back([&, t] {
      auto c = Connect(target, 10 + t);
      loop(c.get(), t);
    });
  for (auto& t : threads) t.join();
}

TEST_F(StreamCancelTest, CancelAfterReadingEveryAnswerWithMoreRequestsThanInflightSlots) {
  Start();
  const int n = Iterations();
  OnClientThreads(target_, [&](client::CollisionClient* c, int t) {
    for (int it = 0; it < n; ++it) {
      auto stream = OpenAndSend(c);
      ASSERT_NE(stream, nullptr);
      for (int i = 0; i < kRequestsPerStream; ++i) {
        client::QueryResult r;
        ASSERT_TRUE(stream->Read(&r)) << "thread " << t << ", iteration " << it << ", answer " << i;
        ASSERT_TRUE(r.status.ok()) << r.status;
        ASSERT_EQ(r.probabilities.size(), static_cast<size_t>(kPosesPerRequest));
      }
      stream->Cancel();
      stream.reset();
    }
  });
  ExpectServing(1);
}

TEST_F(StreamCancelTest, CancelBeforeReadingAnswersLeavesTheServerUp) {
  Start();
  const int n = Iterations();
  OnClientThreads(target_, [&](client::CollisionClient* c, int) {
    for (int it = 0; it < n; ++it) {
      auto stream = OpenAndSend(c);
      ASSERT_NE(stream, nullptr);
      if (it % 2 == 1) {
        client::QueryResult r;
        (void)stream->Read(&r);  // one answer of three, then cancel mid-flight
      }
      stream->Cancel();
      stream.reset();
    }
  });
  ExpectServing(1);
}

TEST_F(StreamCancelTest, ClientConnectionsDroppedMidStreamLeaveTheServerUp) {
  Start();
  const int n = Iterations() / 10 + 1;
  for (int it = 0; it < n; ++it) {
    // Streams with requests in flight, then the client, its channel and its
    // connection go away without reading or cancelling first.
    auto c = Connect(target_, 100 + it);
    std::vector<std::unique_ptr<client::QueryStream>> streams;
    for (int s = 0; s < 4; ++s) streams.push_back(OpenAndSend(c.get()));
    c.reset();
    streams.clear();
  }
  ExpectServing(1);
}

TEST_F(StreamCancelTest, ClientProcessKilledMidStreamLeavesTheServerUp) {
  if (const char* spec = std::getenv(kChildEnv)) RunClientToBeKilled(spec);
  Start();
  const std::string spec = target_ + " " + scene_ + " " + object_;
  std::vector<std::string> env_strings = {std::string(kChildEnv) + "=" + spec};
  for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string self(4096, '\0');
  const ssize_t len = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  ASSERT_GT(len, 0);
  self.resize(len);
  std::string filter =
      "--gtest_filter=StreamCancelTest.ClientProcessKilledMidStreamLeavesTheServerUp";
  std::vector<char*> argv = {self.data(), filter.data(), nullptr};

  const int kills = 5;
  for (int it = 0; it < kills; ++it) {
    int out[2];
    ASSERT_EQ(::pipe(out), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, self.c_str(), &actions, nullptr, argv.data(), envp.data()), 0);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    // Wait for "sent" (the child's gtest banner comes first).
    std::string got;
    const auto end = std::chrono::steady_clock::now() + 20s;
    while (got.find("sent\n") == std::string::npos && std::chrono::steady_clock::now() < end) {
      pollfd p{out[0], POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[512];
      const ssize_t r = ::read(out[0], buf, sizeof(buf));
      if (r <= 0) break;
      got.append(buf, r);
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(out[0]);
    ASSERT_NE(got.find("sent\n"), std::string::npos) << "the client process said: " << got;
    ExpectServing(1000 + it);
  }
}

}  // namespace
}  // namespace scn::service
