// The planner end to end: the real scn_server (point-distance checker), the
// real scn_sim_driver (a seeded scene, collisions counted, not stopped on)
// and scn_planner as processes on loopback. The verdict comes from the
// driver's own episode metrics (ground truth the planner never sees).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <fstream>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client/robot_driver_client.h"
#include "client/sim_control_client.h"
#include "core/common/child_process.h"
#include "nlohmann/json.hpp"
#include "tests/common/test_files.h"
#include "tests/common/test_process.h"

namespace scn::client {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string ReadAll(const std::string& path) { return testing::ReadFileOrEmpty(path); }

using Process = testing::TestProcess;

std::string MakeTempDir() { return testing::MakeTempDir("scn_planner_e2e"); }

// The point-distance checker: exact on the observed clouds (no false
// negatives from a network), so a zero-collision verdict tests the planner
// and perception, not a model's accuracy. 3 mm clearance: at 1 cm every
// gripper pose of this scene touches the table or the object's edge
// points. 64 points a link keep robot queries cheap on 2 cores.
std::vector<std::string> ServerArgs(const std::string& port_file, const std::string& name) {
  return {SCN_SERVER_BIN, "--listen", "127.0.0.1:0", "--metrics-listen", "",
          "--port-file", port_file, "--checkers", "point-distance",
          "--pd-clearance", "0.003", "--pd-max-object-points", "256",
          "--robot-points-per-link", "64", "--workers", "2", "--no-log-requests",
          "--replica-name", name};
}

Process StartServer(const std::string& dir) {
  return Process(dir, "server", ServerArgs(dir + "/server.port", "server"), dir + "/server.port");
}

// Scene seed 4: one object (a bottle) the arm can reach.
Process StartDriver(const std::string& dir, const std::string& real_time_factor) {
  return Process(dir, "driver",
                 {SCN_SIM_DRIVER_BIN, "--listen", "127.0.0.1:0", "--port-file",
                  dir + "/driver.port", "--real-time-factor", real_time_factor, "--seed", "4",
                  "--num-objects", "1"},
                 dir + "/driver.port");
}

// The planner on a client-side ring of three replicas (--service-replicas,
// --route-key): every call of the episode goes to the key's replica, whose
// log shows the uploads, and the episode ends as over one target.
TEST(PlannerEndToEnd, RunsOnARingOfThreeReplicas) {
  const std::string dir = MakeTempDir();
  std::vector<std::unique_ptr<Process>> replicas;
  std::string list;
  for (const char* name : {"replica-a", "replica-b", "replica-c"}) {
    const std::string port_file = dir + "/" + name + ".port";
    replicas.push_back(
        std::make_unique<Process>(dir, name, ServerArgs(port_file, name), port_file));
    ASSERT_TRUE(replicas.back()->listening()) << replicas.back()->log();
    list += (list.empty() ? "" : ",") + replicas.back()->target();
  }
  Process driver = StartDriver(dir, "0");
  ASSERT_TRUE(driver.listening()) << driver.log();
  const std::string out = dir + "/planner";
  Process planner(dir, "planner",
                  {SCN_PLANNER_BIN, "--service-replicas", list, "--route-key", "planner-1",
                   "--driver", driver.target(), "--targets", "1", "--rollouts", "40",
                   "--horizon", "20", "--checks-per-segment", "3", "--seed", "1",
                   "--time-limit", "150", "--out", out, "--no-pictures"});
  const int code = planner.Wait(170s);
  const std::string log = planner.log();
  EXPECT_EQ(code, 0) << log;
  EXPECT_NE(log.find("0 failovers"), std::string::npos) << log;
  const nlohmann::json report = nlohmann::json::parse(ReadAll(out + "/report.json"));
  EXPECT_EQ(report["outcome"], "done") << report.dump();
  EXPECT_EQ(report["objects_moved"], 1) << report.dump();
  // The ring named one replica, and that one is what the planner used.
  int serving = 0;
  for (const auto& r : replicas) serving += log.find(r->target()) != std::string::npos;
  EXPECT_EQ(serving, 1) << log;
}

TEST(PlannerEndToEnd, MovesOneObjectWithoutCollisions) {
  const std::string dir = MakeTempDir();
  // The point-distance checker: exact on the observed clouds (no false
  // negatives from a network), so a zero-collision verdict tests the
  // planner and perception, not the model's accuracy; 64 points a link
  // keep its robot queries cheap enough for a 2-core machine.
  Process server = StartServer(dir);
  ASSERT_TRUE(server.listening()) << server.log();
  Process driver = StartDriver(dir, "0");
  ASSERT_TRUE(driver.listening()) << driver.log();

  const std::string out = dir + "/planner";
  Process planner(dir, "planner",
                  {SCN_PLANNER_BIN, "--service", server.target(), "--driver", driver.target(),
                   "--targets", "1", "--rollouts", "40", "--horizon", "20",
                   "--checks-per-segment", "3", "--seed", "1", "--time-limit", "150",
                   "--output", out, "--no-pictures"});
  const int code = planner.Wait(170s);
  const std::string log = planner.log();
  EXPECT_EQ(code, 0) << log;

  SimControlClientOptions options;
  options.target = driver.target();
  auto sim = SimControlClient::Connect(options);
  ASSERT_TRUE(sim.ok()) << sim.status();
  auto metrics = (*sim)->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  std::string collisions;
  for (const SimContact& c : metrics->collisions)
    collisions += c.type + " " + c.link + " depth " + std::to_string(c.depth_m) + "\n";
  const std::string summary =
      "grasps " + std::to_string(metrics->grasps_succeeded) + "/" +
      std::to_string(metrics->grasps_attempted) + ", placements " +
      std::to_string(metrics->placements_succeeded) + "/" +
      std::to_string(metrics->placements_attempted) + ", collisions " +
      std::to_string(metrics->collisions.size()) + "\n" + collisions;
  std::cout << summary;
  EXPECT_TRUE(metrics->collisions.empty()) << summary << log;
  EXPECT_GE(metrics->grasps_succeeded, 1) << summary << log;
  EXPECT_GE(metrics->placements_succeeded, 1) << summary << log;

  const std::string report_text = ReadAll(out + "/report.json");
  ASSERT_FALSE(report_text.empty()) << log;
  const nlohmann::json report = nlohmann::json::parse(report_text);
  EXPECT_EQ(report["outcome"], "done") << report_text;
  EXPECT_EQ(report["objects_moved"], 1) << report_text;
  EXPECT_GE(report["perceptions"].get<int>(), 1);
  // Perception's first view: the object, and possibly fragments (the
  // planner moves the largest first and stops after --targets 1).
  EXPECT_GE(report["objects_seen"][0].get<int>(), 1) << report_text;
  // Every command is named and stamped on the robot's clock, in order.
  std::set<std::string> purposes;
  double last_robot_time = 0;
  for (const auto& c : report["policy_calls"]) {
    if (c["command"] == "none" || c["command"] == "done") continue;
    purposes.insert(c["purpose"].get<std::string>());
    EXPECT_GE(c["robot_time_s"].get<double>(), last_robot_time) << c.dump();
    last_robot_time = c["robot_time_s"].get<double>();
  }
  for (const char* p : {"reach", "approach", "close", "lift", "place", "release"})
    EXPECT_EQ(purposes.count(p), 1u) << p << " missing; " << report_text;
  EXPECT_EQ(purposes.count(""), 0u) << report_text;
  std::cout << "planner report: " << report_text.substr(0, 600) << "\n";
}

// SIGTERM mid-episode: the planner stops the arm, writes its report with
// outcome "stopped" and exits 0. The driver runs in real time at a low
// velocity scale so that the episode is still moving when the signal comes.
TEST(PlannerEndToEnd, SigtermStopsTheArmAndWritesTheReport) {
  const std::string dir = MakeTempDir();
  Process server = StartServer(dir);
  ASSERT_TRUE(server.listening()) << server.log();
  Process driver = StartDriver(dir, "1");
  ASSERT_TRUE(driver.listening()) << driver.log();
  const std::string out = dir + "/planner";
  Process planner(dir, "planner",
                  {SCN_PLANNER_BIN, "--service", server.target(), "--driver", driver.target(),
                   "--rollouts", "40", "--horizon", "20", "--checks-per-segment", "3",
                   "--seed", "1", "--velocity-scale", "0.05", "--output", out,
                   "--no-pictures"});
  // Wait for the first trajectory to start.
  const auto deadline = Clock::now() + 120s;
  while (Clock::now() < deadline && planner.log().find("-> trajectory") == std::string::npos &&
         !planner.Exited())
    std::this_thread::sleep_for(50ms);
  ASSERT_NE(planner.log().find("-> trajectory"), std::string::npos) << planner.log();
  std::this_thread::sleep_for(300ms);
  planner.Signal(SIGTERM);
  EXPECT_EQ(planner.Wait(30s), 0) << planner.log();
  const std::string report_text = ReadAll(out + "/report.json");
  ASSERT_FALSE(report_text.empty()) << planner.log();
  EXPECT_EQ(nlohmann::json::parse(report_text)["outcome"], "stopped") << report_text;

  RobotDriverClientOptions options;
  options.target = driver.target();
  auto client = RobotDriverClient::Connect(options);
  ASSERT_TRUE(client.ok()) << client.status();
  auto state = (*client)->GetJointState();
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_NE(state->status, RobotMotionStatus::kMoving);
}

// The driver dies mid-motion (a crash or a restart): the planner neither
// hangs nor crashes. It ends with a clear error naming the driver's RPC,
// within its deadlines, and still writes its report.
TEST(PlannerEndToEnd, DriverLostMidEpisodeEndsWithAClearError) {
  const std::string dir = MakeTempDir();
  Process server = StartServer(dir);
  ASSERT_TRUE(server.listening()) << server.log();
  auto driver = std::make_unique<Process>(dir, "driver",
                                          std::vector<std::string>{
                                              SCN_SIM_DRIVER_BIN, "--listen", "127.0.0.1:0",
                                              "--port-file", dir + "/driver.port",
                                              "--real-time-factor", "1", "--seed", "4",
                                              "--num-objects", "1"},
                                          dir + "/driver.port");
  ASSERT_TRUE(driver->listening()) << driver->log();
  const std::string out = dir + "/planner";
  Process planner(dir, "planner",
                  {SCN_PLANNER_BIN, "--service", server.target(), "--driver", driver->target(),
                   "--rollouts", "40", "--horizon", "20", "--checks-per-segment", "3",
                   "--seed", "1", "--velocity-scale", "0.05", "--rpc-deadline-ms", "3000",
                   "--output", out, "--no-pictures"});
  const auto deadline = Clock::now() + 120s;
  while (Clock::now() < deadline && planner.log().find("-> trajectory") == std::string::npos &&
         !planner.Exited())
    std::this_thread::sleep_for(50ms);
  ASSERT_NE(planner.log().find("-> trajectory"), std::string::npos) << planner.log();
  driver.reset();  // SIGKILL while the arm moves
  const auto t0 = Clock::now();
  const int code = planner.Wait(60s);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string log = planner.log();
  EXPECT_EQ(code, 1) << log;  // an error exit, not a signal (crash) and not a hang (-1)
  EXPECT_LT(seconds, 30.0) << log;
  EXPECT_NE(log.find("UNAVAILABLE"), std::string::npos) << log;
  const std::string report_text = ReadAll(out + "/report.json");
  ASSERT_FALSE(report_text.empty()) << log;
  const std::string outcome = nlohmann::json::parse(report_text)["outcome"];
  EXPECT_EQ(outcome.rfind("error", 0), 0u) << report_text;
}

}  // namespace
}  // namespace scn::client
