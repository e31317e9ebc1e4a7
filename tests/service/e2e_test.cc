// End-to-end: the real scn_server binary on a loopback port, driven by the
// C++ client library, the scn_client CLI, the Python example client and the
// load tester; and SIGTERM draining a stream that has work in flight.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "client/synthetic.h"
#include "core/common/child_process.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/pose.h"
#include "core/robot/panda_model.h"
#include "nlohmann/json.hpp"
#include "scn_shipped_model.h"
#include "tests/common/test_files.h"

namespace scn::client {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string ReadAll(const std::string& path) { return testing::ReadFileOrEmpty(path); }

std::string MakeTempDir() { return testing::MakeTempDir("scn_e2e"); }

// The server as a child process, killed (not drained) when a test ends.
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> extra) : dir_(MakeTempDir()) {
    const std::string port_file = dir_ + "/ports";
    std::vector<std::string> args = {SCN_SERVER_BIN,
                                     "--listen",
                                     "127.0.0.1:0",
                                     "--metrics-listen",
                                     "127.0.0.1:0",
                                     "--port-file",
                                     port_file,
                                     "--robot-points-per-link",
                                     "256",
                                     "--workers",
                                     "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto started = ChildProcess::Start(std::move(args), dir_ + "/server.log", port_file, 30s);
    if (started.ok()) process_ = std::move(*started);
  }
  ~ServerProcess() {
    if (process_) process_->Kill();
  }
  bool ok() const { return process_ != nullptr; }
  std::string target() const { return ok() ? process_->target() : ""; }
  std::string metrics() const {
    return ok() ? "127.0.0.1:" + std::to_string(process_->port("metrics")) : "";
  }
  std::string log() const { return ReadAll(dir_ + "/server.log"); }
  const std::string& dir() const { return dir_; }
  ChildProcess& process() { return *process_; }

 private:
  std::string dir_;
  std::unique_ptr<ChildProcess> process_;
};

// Runs a shell command; returns the exit code, output (stdout + stderr) in `out`.
int RunShell(const std::string& cmd, std::string* out) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return -1;
  char buf[4096];
  size_t n;
  out->clear();
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) out->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::unique_ptr<CollisionClient> Client(const ServerProcess& s) {
  ClientOptions o;
  o.target = s.target();
  o.deadline = 20s;
  auto c = CollisionClient::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? std::move(*c) : nullptr;
}

TEST(EndToEnd, CppClientDrivesTheRealServer) {
  ServerProcess server({});
  ASSERT_TRUE(server.ok()) << server.log();
  auto client = Client(server);
  ASSERT_TRUE(client);
  auto health = client->Health();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, "SERVING");
  auto info = client->GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->default_checker, "point-distance");

  // A scene in the world frame of a robot whose table volume sits 0.6 m in
  // front of the base and 0.1 m below it.
  const PointCloud scene_M = SyntheticTableScene(20000);
  const Pose X_WM = MakePose(AxisAngle(Vec3::UnitZ(), 0.3), Vec3(0.6, 0.0, -0.1));
  const PointCloud scene_W = TransformCloud(X_WM, scene_M);
  auto scene = client->UploadScene(scene_W.data(), scene_W.rows(), &X_WM);
  ASSERT_TRUE(scene.ok()) << scene.status();
  EXPECT_GT(scene->points_kept, 19000);
  auto again = client->UploadScene(scene_W.data(), scene_W.rows(), &X_WM);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->cache_hit);
  const PointCloud object = SyntheticBoxObject(1024);
  auto obj = client->UploadObject(object.data(), object.rows());
  ASSERT_TRUE(obj.ok()) << obj.status();

  // The same poses asked in M (a scene uploaded without a frame) and in W
  // give the same answers.
  auto scene_plain = client->UploadScene(scene_M.data(), scene_M.rows());
  ASSERT_TRUE(scene_plain.ok());
  const std::vector<float> poses_M = RandomPoses(256, 5);
  std::vector<float> poses_W(poses_M.size());
  for (int i = 0; i < 256; ++i)
    PoseToRow12(X_WM * PoseFromRow12(poses_M.data() + 12 * i), poses_W.data() + 12 * i);
  auto in_M = client->QueryPoses(scene_plain->id, obj->id, poses_M.data(), 256);
  auto in_W = client->QueryPoses(scene->id, obj->id, poses_W.data(), 256);
  ASSERT_TRUE(in_M.ok() && in_W.ok());
  int differ = 0, colliding = 0;
  for (int i = 0; i < 256; ++i) {
    differ += in_M->collision[i] != in_W->collision[i];
    colliding += in_M->collision[i];
  }
  EXPECT_LE(differ, 2);  // float rounding at the clearance boundary at most
  EXPECT_GT(colliding, 10);

  // Streaming with pipelining.
  auto stream = client->OpenStream(30s);
  ASSERT_TRUE(stream.ok());
  for (uint64_t id = 0; id < 16; ++id)
    ASSERT_TRUE((*stream)->SendPoses(id, scene_plain->id, obj->id, poses_M.data(), 256));
  (*stream)->WritesDone();
  int answered = 0;
  QueryResult r;
  while ((*stream)->Read(&r)) {
    EXPECT_TRUE(r.status.ok()) << r.status;
    EXPECT_EQ(r.collision, in_M->collision);
    ++answered;
  }
  EXPECT_TRUE((*stream)->Finish().ok());
  EXPECT_EQ(answered, 16);

  // Robot configurations in the same world frame (W = base).
  RobotQuery rq;
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < 7; ++i) rq.joints.push_back(panda::kInitialConfiguration[i] + 0.1 * k);
  auto robot = client->QueryRobot(scene->id, rq);
  ASSERT_TRUE(robot.ok()) << robot.status();
  EXPECT_EQ(robot->probabilities.size(), 4u);
  EXPECT_EQ(robot->within_limits.size(), 4u);

  auto released = client->Release({scene->id, scene_plain->id, obj->id});
  ASSERT_TRUE(released.ok());
  EXPECT_EQ(*released, 3);
}

TEST(EndToEnd, CommandLineClientUploadsFilesAndQueriesPoses) {
  ServerProcess server({});
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string dir = server.dir();
  // Scene as ASCII PCD, object as PLY, poses as CSV.
  {
    const PointCloud scene = SyntheticTableScene(5000);
    std::ofstream pcd(dir + "/scene.pcd");
    pcd << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << scene.rows()
        << "\nHEIGHT 1\nPOINTS " << scene.rows() << "\nDATA ascii\n";
    for (int64_t i = 0; i < scene.rows(); ++i)
      pcd << scene(i, 0) << " " << scene(i, 1) << " " << scene(i, 2) << "\n";
  }
  ASSERT_TRUE(SavePointCloudPly(dir + "/object.ply", SyntheticBoxObject(512)).ok());
  {
    std::ofstream csv(dir + "/poses.csv");
    csv << "# x y z qw qx qy qz\n0 0 0.05 1 0 0 0\n0 0 0.29 1 0 0 0\n5 0 0.1 1 0 0 0\n";
  }
  const std::string cli = std::string(SCN_CLIENT_BIN) + " --target " + server.target() + " ";
  std::string out;
  ASSERT_EQ(RunShell(cli + "upload-scene " + dir + "/scene.pcd", &out), 0) << out;
  const std::string scene_id = out.substr(out.find("scene-"), 38);
  ASSERT_EQ(RunShell(cli + "upload-object " + dir + "/object.ply", &out), 0) << out;
  const std::string object_id = out.substr(out.find("object-"), 39);
  ASSERT_EQ(RunShell(cli + "query --scene " + scene_id + " --object " + object_id + " --poses " +
                         dir + "/poses.csv",
                     &out),
            0)
      << out;
  EXPECT_NE(out.find("3 poses, 1 in collision, 1 out of volume"), std::string::npos) << out;
  ASSERT_EQ(RunShell(cli + "--json query --stream --batch 1 --scene " + scene_id + " --object " +
                         object_id + " --poses " + dir + "/poses.csv",
                     &out),
            0)
      << out;
  EXPECT_NE(out.find("\"request_id\": 2"), std::string::npos) << out;
  ASSERT_EQ(RunShell(cli + "info", &out), 0) << out;
  EXPECT_NE(out.find("checker point-distance (default)"), std::string::npos) << out;
  EXPECT_EQ(RunShell(cli + "health", &out), 0) << out;
  EXPECT_NE(RunShell(cli + "query --scene scene-nope --object " + object_id + " --poses " + dir +
                         "/poses.csv",
                     &out),
            0);
  EXPECT_NE(out.find("NOT_FOUND"), std::string::npos) << out;
  ASSERT_EQ(RunShell(cli + "release " + scene_id + " " + object_id, &out), 0) << out;
  EXPECT_NE(out.find("released 2"), std::string::npos) << out;
  ASSERT_EQ(RunShell(cli + "demo --requests 20 --batch 256", &out), 0) << out;
  EXPECT_NE(out.find("streamed 20 requests"), std::string::npos) << out;
}

TEST(EndToEnd, PythonClientAndReflection) {
  ServerProcess server({});
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string py = std::string("PYTHONPATH=") + SCN_PYTHON_GEN_DIR + " " + SCN_PYTHON + " ";
  std::string out;
  EXPECT_EQ(RunShell(py + SCN_PYTHON_EXAMPLE + " --check --target " + server.target(), &out), 0)
      << out;
  EXPECT_NE(out.find("all checks passed"), std::string::npos) << out;
  EXPECT_EQ(RunShell(py + SCN_REFLECTION_CHECK + " --target " + server.target(), &out), 0) << out;
}

// A bad checker name or parameter value is a usage error: a clear message
// and exit code 2, never an exception escaping main.
TEST(EndToEnd, BadCheckerParametersExitWithUsageError) {
  const std::string server = std::string(SCN_SERVER_BIN) +
                             " --listen 127.0.0.1:0 --metrics-listen '' --no-robot ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--checkers learned-random --checker-param seed=abc", "seed='abc'"},
      {"--checkers learned-random --checker-param seed=99999999999999999999999", "seed="},
      {"--checkers point-distance --checker-param clearance=abc", "clearance='abc'"},
      {"--checkers point-distance --checker-param clearence=0.02", "clearance"},
      {"--checkers point-distance --checker-param mc-fcl.pitch=0.02", "not served"},
      {"--checkers mc-fcll", "known: "},
      {"--checkers ground-truth", "true meshes"},
  };
  for (const auto& [args, message] : cases) {
    std::string out;
    EXPECT_EQ(RunShell(server + args, &out), 2) << args << "\n" << out;
    EXPECT_NE(out.find(message), std::string::npos) << args << "\n" << out;
    EXPECT_EQ(out.find("terminate called"), std::string::npos) << out;
  }
}

TEST(EndToEnd, HelpListsCheckersAndTheirParameters) {
  std::string out;
  ASSERT_EQ(RunShell(std::string(SCN_SERVER_BIN) + " --help", &out), 0) << out;
  for (const char* text : {"learned  [probabilistic", "mc-sdf-scene", "mc-fcl-tuned",
                           "clearance (default '0.01')", "precision (default 'auto')"})
    EXPECT_NE(out.find(text), std::string::npos) << text << "\n" << out;
}

// The example client against a server with four checkers: one scene and
// one object per checker, pose and robot answers from each.
TEST(EndToEnd, PythonClientQueriesEveryServedChecker) {
  const std::string model = SCN_SOURCE_DIR "/" SCN_SHIPPED_MODEL_PATH;
  ServerProcess server({"--checkers", "learned,mc-sdf-scene,mc-fcl,point-distance", "--model",
                        model, "--no-log-requests"});
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string py = std::string("PYTHONPATH=") + SCN_PYTHON_GEN_DIR + " " + SCN_PYTHON + " ";
  std::string out;
  EXPECT_EQ(RunShell(py + SCN_PYTHON_EXAMPLE + " --check --checker all --target " +
                         server.target(), &out), 0)
      << out;
  for (const char* name : {"learned", "mc-sdf-scene", "mc-fcl", "point-distance"})
    EXPECT_NE(out.find(std::string("ok    ") + name + " answers a robot configuration"),
              std::string::npos) << name << "\n" << out;
}

TEST(EndToEnd, LoadTesterReportsRatesPercentilesAndMemory) {
  ServerProcess server({"--no-log-requests"});
  ASSERT_TRUE(server.ok()) << server.log();
  const std::string dir = server.dir();
  const std::string lt = std::string(SCN_LOADTEST_BIN) + " --target " + server.target() +
                         " --metrics " + server.metrics() + " --metrics-interval 0.5 ";
  std::string out;
  ASSERT_EQ(RunShell(lt + "-c 4 -b 64 -z 1.5 --warmup 0.3 --json " + dir + "/closed.json", &out), 0)
      << out;
  EXPECT_NE(out.find("latency ms"), std::string::npos) << out;
  nlohmann::json j = nlohmann::json::parse(ReadAll(dir + "/closed.json"));
  EXPECT_EQ(j["errors"], 0);
  EXPECT_GT(j["requests_ok"].get<int64_t>(), 20);
  EXPECT_NEAR(j["queries_per_second"].get<double>(), 64 * j["requests_per_second"].get<double>(),
              1.0);
  EXPECT_GT(j["latency_ms"]["p99"].get<double>(), 0);
  EXPECT_GE(j["latency_ms"]["p99.9"].get<double>(), j["latency_ms"]["p50"].get<double>());
  EXPECT_GT(j["server_rss_bytes"]["last"].get<double>(), 1e6);
  ASSERT_EQ(
      RunShell(lt + "--mode unary -c 2 -r 200 -b 16 -z 1 --warmup 0.2 --json " + dir + "/open.json",
               &out),
      0)
      << out;
  j = nlohmann::json::parse(ReadAll(dir + "/open.json"));
  EXPECT_EQ(j["loop"], "open");
  EXPECT_NEAR(j["requests_ok"].get<double>(), 200, 30);
}

TEST(EndToEnd, TlsAndBearerToken) {
  const std::string dir = MakeTempDir();
  std::string out;
  if (RunShell("openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost "
               "-addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " +
                   dir + "/key.pem -out " + dir + "/cert.pem",
               &out) != 0)
    GTEST_SKIP() << "no openssl to make a certificate: " << out;
  {
    std::ofstream token(dir + "/token");
    token << "t0ken\n";
  }
  ServerProcess server({"--tls-cert", dir + "/cert.pem", "--tls-key", dir + "/key.pem",
                        "--auth-token-file", dir + "/token"});
  ASSERT_TRUE(server.ok()) << server.log();
  ClientOptions o;
  o.target = server.target();
  o.tls = true;
  o.tls_ca_file = dir + "/cert.pem";
  o.tls_server_name = "localhost";
  o.auth_token = "t0ken";
  o.deadline = 10s;
  auto secure = CollisionClient::Connect(o);
  ASSERT_TRUE(secure.ok()) << secure.status();
  auto info = (*secure)->GetServerInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_TRUE(info->tls);
  EXPECT_TRUE(info->auth_required);
  o.auth_token.clear();
  auto no_token = CollisionClient::Connect(o);
  EXPECT_EQ((*no_token)->GetServerInfo().status().code(), absl::StatusCode::kUnauthenticated);
  ClientOptions plain;
  plain.target = server.target();
  plain.deadline = 2s;
  plain.max_attempts = 1;
  auto insecure = CollisionClient::Connect(plain);
  EXPECT_FALSE((*insecure)->Health().ok());  // a plaintext client cannot talk to a TLS port
  EXPECT_EQ(RunShell(std::string(SCN_CLIENT_BIN) + " --target " + server.target() + " --tls-ca " +
                         dir + "/cert.pem --tls-server-name localhost --token t0ken info",
                     &out),
            0)
      << out;
}

TEST(EndToEnd, SigtermDrainsInFlightStreamsAndExits) {
  ServerProcess server(
      {"--workers", "1", "--drain-grace-ms", "300", "--shutdown-timeout-ms", "5000"});
  ASSERT_TRUE(server.ok()) << server.log();
  auto client = Client(server);
  ASSERT_TRUE(client);
  const PointCloud scene = SyntheticTableScene(20000);
  const PointCloud object = SyntheticBoxObject(1024);
  auto s = client->UploadScene(scene.data(), scene.rows());
  auto o = client->UploadObject(object.data(), object.rows());
  ASSERT_TRUE(s.ok() && o.ok());
  const std::vector<float> poses = RandomPoses(4096, 9, 0.0, 0.1);  // near the table: real work
  auto stream = client->OpenStream(30s);
  ASSERT_TRUE(stream.ok());
  const int kRequests = 12;
  for (uint64_t id = 0; id < kRequests; ++id) {
    ASSERT_TRUE((*stream)->SendPoses(id, s->id, o->id, poses.data(), 4096, 0.5f));
  }
  std::this_thread::sleep_for(20ms);
  const auto t0 = Clock::now();
  server.process().Signal(SIGTERM);
  std::this_thread::sleep_for(50ms);
  // During the grace period: NOT_SERVING, but still answering.
  auto health = client->Health();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, "NOT_SERVING");
  int ok = 0;
  QueryResult r;
  while ((*stream)->Read(&r)) {
    EXPECT_TRUE(r.status.ok()) << r.status;
    ok += r.status.ok();
  }
  const absl::Status fin = (*stream)->Finish();
  stream->reset();
  EXPECT_EQ(ok, kRequests);  // all accepted work answered
  EXPECT_EQ(fin.code(), absl::StatusCode::kUnavailable) << fin;
  auto code = server.process().Wait(8s);  // already signalled; wait for the exit
  EXPECT_EQ(code.value_or(-1), 0) << server.log();
  EXPECT_LT(Clock::now() - t0, 3s);  // grace 0.3 s + the work, not the 5 s timeout
  const std::string log = server.log();
  EXPECT_NE(log.find("shutdown: done"), std::string::npos) << log;
}

}  // namespace
}  // namespace scn::client
