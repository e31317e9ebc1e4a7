// The fault-injection tests' workcell on loopback: scn_server (the
// point-distance checker, exact on the observed clouds, so a verdict tests
// the fault handling and not a model), scn_sim_driver (scene seed 4: one
// bottle the arm can reach) and scn_planner as real processes, with the
// driver's ground truth (SimControl) as the judge.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/robot_driver_client.h"
#include "client/sim_control_client.h"
#include "nlohmann/json.hpp"
#include "tests/common/test_files.h"
#include "tests/common/test_process.h"

namespace scn::faults_testing {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::TestProcess;

inline std::vector<std::string> ServerArgs(const std::string& port_file, const std::string& name) {
  return {SCN_SERVER_BIN, "--listen", "127.0.0.1:0", "--metrics-listen", "",
          "--port-file", port_file, "--checkers", "point-distance",
          "--pd-clearance", "0.003", "--pd-max-object-points", "256",
          "--robot-points-per-link", "64", "--workers", "2", "--no-log-requests",
          "--replica-name", name};
}

inline std::unique_ptr<TestProcess> StartServer(const std::string& dir,
                                                const std::string& name = "server") {
  const std::string port_file = dir + "/" + name + ".port";
  return std::make_unique<TestProcess>(dir, name, ServerArgs(port_file, name), port_file);
}

// listen: "127.0.0.1:0" picks a port; a fixed one restarts a driver in place.
inline std::unique_ptr<TestProcess> StartDriver(const std::string& dir,
                                                const std::string& real_time_factor,
                                                std::vector<std::string> extra = {},
                                                const std::string& listen = "127.0.0.1:0",
                                                const std::string& name = "driver") {
  std::vector<std::string> args = {SCN_SIM_DRIVER_BIN, "--listen", listen, "--port-file",
                                   dir + "/" + name + ".port", "--real-time-factor",
                                   real_time_factor, "--seed", "4", "--num-objects", "1"};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<TestProcess>(dir, name, std::move(args), dir + "/" + name + ".port");
}

// A loopback proxy between the planner and `upstream` (fault_proxy.cc).
inline std::unique_ptr<TestProcess> StartProxy(const std::string& dir, const std::string& name,
                                               const std::string& upstream, double latency_ms,
                                               double jitter_ms, double stall_ms = 2000) {
  return std::make_unique<TestProcess>(
      dir, name,
      std::vector<std::string>{SCN_FAULT_PROXY_BIN, "--upstream", upstream, "--port-file",
                               dir + "/" + name + ".port", "--latency-ms",
                               std::to_string(latency_ms), "--jitter-ms",
                               std::to_string(jitter_ms), "--stall-ms", std::to_string(stall_ms)},
      dir + "/" + name + ".port");
}

// The end-to-end tests' small planner (40 x 20 MPPI, one object), then
// `extra`.
inline std::vector<std::string> PlannerArgs(const std::string& service, const std::string& driver,
                                            const std::string& out,
                                            std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {SCN_PLANNER_BIN, "--service", service, "--driver", driver,
                                   "--targets", "1", "--rollouts", "40", "--horizon", "20",
                                   "--checks-per-segment", "3", "--seed", "1", "--out", out,
                                   "--no-pictures"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

inline std::unique_ptr<client::SimControlClient> Sim(const std::string& target) {
  client::SimControlClientOptions options;
  options.target = target;
  auto sim = client::SimControlClient::Connect(options);
  return sim.ok() ? std::move(*sim) : nullptr;
}

inline std::unique_ptr<client::RobotDriverClient> Robot(const std::string& target) {
  client::RobotDriverClientOptions options;
  options.target = target;
  options.deadline = 5s;
  auto robot = client::RobotDriverClient::Connect(options);
  return robot.ok() ? std::move(*robot) : nullptr;
}

// The simulator's contacts, one line each ("" when there were none).
inline std::string Contacts(const client::SimMetrics& m) {
  std::string out;
  for (const client::SimContact& c : m.collisions)
    out += c.type + " " + c.link + " / " + c.other_link + " depth " + std::to_string(c.depth_m) +
           "\n";
  return out;
}

inline nlohmann::json Report(const std::string& out) {
  const std::string text = testing::ReadFileOrEmpty(out + "/report.json");
  return text.empty() ? nlohmann::json() : nlohmann::json::parse(text, nullptr, false);
}

// The fault-free episode's outcome (tests/planner): done, the object moved
// and placed, and no contact in the simulator's ground truth.
inline void ExpectDoneWithNothingHit(const std::string& out, const std::string& driver_target,
                                     const std::string& log) {
  const nlohmann::json report = Report(out);
  ASSERT_TRUE(report.is_object()) << log;
  EXPECT_EQ(report["outcome"], "done") << report.dump();
  EXPECT_EQ(report["objects_moved"], 1) << report.dump();
  auto sim = Sim(driver_target);
  ASSERT_NE(sim, nullptr);
  auto metrics = sim->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  EXPECT_TRUE(metrics->collisions.empty()) << Contacts(*metrics);
  EXPECT_GE(metrics->placements_succeeded, 1);
}

}  // namespace scn::faults_testing
