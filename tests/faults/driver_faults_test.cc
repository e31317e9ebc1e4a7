// Faults on the robot side, with real processes (tests/faults/cell.h):
//   - bad driver data (--inject-fault): the planner refuses the frame or
//     state with an error naming the fault, and the arm never moves;
//   - the planner SIGKILLed or hung (SIGSTOP) mid-reach: the driver's
//     command watchdog stops the arm within its bound and counts the stop,
//     and nothing touches the table or the object;
//   - the driver restarted mid-episode: mid-motion the planner ends within a
//     bound with the error that the arm is not where it was; before the
//     first motion it goes on and finishes the episode.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>

#include "tests/faults/cell.h"

namespace scn::faults_testing {
namespace {

panda::JointVector TrueQ(client::SimControlClient& sim) {
  auto truth = sim.SimGetGroundTruth();
  return truth.ok() ? truth->state.q : panda::JointVector::Constant(NAN);
}

// Samples the true joint state every 10 ms for `duration`; returns the
// time (s since `since`) of the last sample that differed from the one
// before it, -1 when none did.
double LastMotionAfter(client::SimControlClient& sim, Clock::time_point since,
                       std::chrono::milliseconds duration) {
  panda::JointVector q = TrueQ(sim);
  double last_change = -1;
  const auto end = Clock::now() + duration;
  while (Clock::now() < end) {
    std::this_thread::sleep_for(10ms);
    const panda::JointVector now = TrueQ(sim);
    if ((now - q).cwiseAbs().maxCoeff() > 1e-9)
      last_change = std::chrono::duration<double>(Clock::now() - since).count();
    q = now;
  }
  return last_change;
}

struct BadData {
  const char* fault;
  const char* refusal;  // in the planner's error
};

void PrintTo(const BadData& d, std::ostream* os) { *os << d.fault; }

class BadDriverData : public ::testing::TestWithParam<BadData> {};

// Each fault: the planner exits 1 with the refusal in its log and report,
// before any trajectory, and the true arm is exactly where it started.
TEST_P(BadDriverData, ThePlannerRefusesAndTheArmDoesNotMove) {
  const std::string dir = testing::MakeTempDir(std::string("scn_faults_") + GetParam().fault);
  auto server = StartServer(dir);
  ASSERT_TRUE(server->listening()) << server->log();
  auto driver = StartDriver(dir, "0", {"--inject-fault", GetParam().fault});
  ASSERT_TRUE(driver->listening()) << driver->log();
  auto sim = Sim(driver->target());
  ASSERT_NE(sim, nullptr);
  const panda::JointVector q0 = TrueQ(*sim);
  ASSERT_TRUE(q0.allFinite());

  const std::string out = dir + "/planner";
  TestProcess planner(dir, "planner", PlannerArgs(server->target(), driver->target(), out));
  EXPECT_EQ(planner.Wait(90s), 1) << planner.log();
  const std::string log = planner.log();
  EXPECT_NE(log.find(GetParam().refusal), std::string::npos) << log;
  EXPECT_EQ(log.find("-> trajectory"), std::string::npos) << log;
  const nlohmann::json report = Report(out);
  ASSERT_TRUE(report.is_object()) << log;
  EXPECT_NE(report["outcome"].get<std::string>().find(GetParam().refusal), std::string::npos)
      << report.dump();
  EXPECT_EQ(report["trajectories"], 0);
  EXPECT_EQ((TrueQ(*sim) - q0).cwiseAbs().maxCoeff(), 0.0);
  auto metrics = sim->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  EXPECT_EQ(metrics->grasps_attempted, 0);
}

INSTANTIATE_TEST_SUITE_P(
    Faults, BadDriverData,
    ::testing::Values(BadData{"depth-nan", "pixels with non-finite or negative depth"},
                      BadData{"depth-inf", "pixels with non-finite or negative depth"},
                      BadData{"depth-zero", "the camera sees nothing"},
                      BadData{"depth-size", "pixels, the camera's are"},
                      BadData{"joint-limit", "joint 1 at 3.0973 rad is outside its limits"}),
    [](const ::testing::TestParamInfo<BadData>& info) {
      std::string name = info.param.fault;
      for (char& c : name)
        if (c == '-') c = '_';
      return name;
    });

// The planner goes away mid-reach, by SIGKILL (its connection drops) or
// SIGSTOP (hung, its connection open): the arm was moving, and stops within
// the bound: at once for a dropped connection, within two command timeouts
// (keepalive ping interval + ping timeout) for a hung one, plus scheduling
// slack. The stop is counted and nothing was hit. A hung planner that
// resumes recovers (planner/driver_recovery.h) and plans on.
class PlannerGoesAway : public ::testing::TestWithParam<int> {};

TEST_P(PlannerGoesAway, TheDriverStopsTheArmWithinTheBound) {
  const int sig = GetParam();
  const std::string dir = testing::MakeTempDir("scn_faults_watchdog");
  auto server = StartServer(dir);
  ASSERT_TRUE(server->listening()) << server->log();
  auto driver = StartDriver(dir, "1", {"--command-timeout-ms", "200"});
  ASSERT_TRUE(driver->listening()) << driver->log();
  auto sim = Sim(driver->target());
  ASSERT_NE(sim, nullptr);
  const std::string out = dir + "/planner";
  TestProcess planner(dir, "planner",
                      PlannerArgs(server->target(), driver->target(), out,
                                  {"--velocity-scale", "0.05"}));
  ASSERT_TRUE(planner.WaitForLog("-> trajectory", 120s)) << planner.log();
  std::this_thread::sleep_for(300ms);
  // Moving now: the motion lasts seconds at this velocity scale.
  ASSERT_GT(LastMotionAfter(*sim, Clock::now(), 100ms), 0) << "the arm is not moving";
  const Clock::time_point t_fault = Clock::now();
  planner.Signal(sig);
  const double bound_s = sig == SIGKILL ? 0.3 : 2 * 0.2 + 0.3;
  const double last_motion_s = LastMotionAfter(*sim, t_fault, 1500ms);
  std::cout << "signal " << sig << ": the arm's last motion " << last_motion_s
            << " s after the signal (bound " << bound_s << " s)\n";
  EXPECT_LT(last_motion_s, bound_s) << driver->log();

  auto metrics = sim->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  EXPECT_EQ(metrics->watchdog_stops, 1) << driver->log();
  EXPECT_TRUE(metrics->collisions.empty()) << Contacts(*metrics);
  auto truth = sim->SimGetGroundTruth();
  ASSERT_TRUE(truth.ok()) << truth.status();
  EXPECT_NE(truth->state.status, client::RobotMotionStatus::kMoving);
  EXPECT_NE(driver->log().find("the arm stopped"), std::string::npos) << driver->log();
  if (sig == SIGSTOP) {
    // Resumed, the planner finds its motion gone and the arm where its last
    // progress left it: it recovers and goes on planning.
    planner.Signal(SIGCONT);
    EXPECT_TRUE(planner.WaitForLog("with the arm where it was", 30s)) << planner.log();
    EXPECT_TRUE(planner.WaitForLog("call 1 in reach", 60s)) << planner.log();
  }
}

INSTANTIATE_TEST_SUITE_P(Signals, PlannerGoesAway, ::testing::Values(SIGKILL, SIGSTOP),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(info.param == SIGKILL ? "Sigkill" : "Sigstop");
                         });

// The driver restarts (SIGKILL, then a new process on the same port) while
// the arm moves: the restarted driver is at its initial configuration, not
// where the arm was, so the planner ends within the bound (the driver's
// start plus the planner's poll) with that error, and its report counts
// the recovery it tried.
TEST(DriverRestart, MidMotionEndsWithTheArmNotWhereItWas) {
  const std::string dir = testing::MakeTempDir("scn_faults_restart");
  auto server = StartServer(dir);
  ASSERT_TRUE(server->listening()) << server->log();
  auto driver = StartDriver(dir, "1");
  ASSERT_TRUE(driver->listening()) << driver->log();
  const std::string listen = driver->target();
  const std::string out = dir + "/planner";
  TestProcess planner(dir, "planner",
                      PlannerArgs(server->target(), listen, out,
                                  {"--velocity-scale", "0.05", "--driver-reconnect-ms", "10000"}));
  ASSERT_TRUE(planner.WaitForLog("-> trajectory", 120s)) << planner.log();
  std::this_thread::sleep_for(500ms);
  const Clock::time_point t_kill = Clock::now();
  driver->Kill();
  driver = StartDriver(dir, "1", {}, listen, "driver-restarted");
  ASSERT_TRUE(driver->listening()) << driver->log();
  EXPECT_EQ(planner.Wait(30s), 1) << planner.log();
  const double seconds = std::chrono::duration<double>(Clock::now() - t_kill).count();
  std::cout << "driver restart mid-motion: the planner ended " << seconds
            << " s after the kill\n";
  EXPECT_LT(seconds, 15.0) << planner.log();
  const std::string log = planner.log();
  EXPECT_NE(log.find("the arm is not where it was"), std::string::npos) << log;
  const nlohmann::json report = Report(out);
  ASSERT_TRUE(report.is_object()) << log;
  EXPECT_EQ(report["driver_recoveries"], 1) << report.dump();
  EXPECT_NE(report["outcome"].get<std::string>().find("the arm is not where it was"),
            std::string::npos);
}

// The driver restarts before the arm has moved (during the first
// perception and plan): the arm is where it was, so the planner goes on,
// noticing the restart or not, and the episode ends as without the fault:
// the object moved, nothing hit.
TEST(DriverRestart, BeforeTheFirstMotionTheEpisodeGoesOn) {
  const std::string dir = testing::MakeTempDir("scn_faults_restart_early");
  auto server = StartServer(dir);
  ASSERT_TRUE(server->listening()) << server->log();
  auto driver = StartDriver(dir, "0");
  ASSERT_TRUE(driver->listening()) << driver->log();
  const std::string listen = driver->target();
  const std::string out = dir + "/planner";
  TestProcess planner(dir, "planner",
                      PlannerArgs(server->target(), listen, out, {"--time-limit", "150"}));
  ASSERT_TRUE(planner.WaitForLog("planner: perception 0", 120s)) << planner.log();
  driver->Kill();
  driver = StartDriver(dir, "0", {}, listen, "driver-restarted");
  ASSERT_TRUE(driver->listening()) << driver->log();
  EXPECT_EQ(planner.Wait(170s), 0) << planner.log();
  ExpectDoneWithNothingHit(out, driver->target(), planner.log());
}

}  // namespace
}  // namespace scn::faults_testing
