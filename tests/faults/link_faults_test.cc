// A slow or stalled link, through scn_fault_proxy (fault_proxy.cc) between
// the planner and the collision service and between the planner and the
// driver:
//   - 20 ms +- 10 ms each way on both links: the episode finishes as
//     without it, nothing hit, every executed plan younger than
//     --max-plan-age-ms;
//   - a 2 s stall of the service link while the planner plans its first
//     reach (--max-plan-age-ms 2000): that plan is late, is not executed and
//     is planned again (late_plans counts it; the
//     calls' plan ages show it was the only late one), and the episode
//     finishes with nothing hit;
//   - the same stall with a 500 ms service deadline: the deadline fires and
//     the episode ends with DEADLINE_EXCEEDED in bounded time, unmoved;
//   - a 2 s stall of the driver link mid-motion: the driver's keepalive
//     fails and it stops the arm within two command timeouts.
#include <gtest/gtest.h>
#include <signal.h>

#include "tests/faults/cell.h"

namespace scn::faults_testing {
namespace {

struct Cell {
  std::string dir, out;
  std::unique_ptr<TestProcess> server, driver, service_link, driver_link;
};

// Server and driver, each behind its own proxy.
void StartCell(const std::string& name, const std::string& real_time_factor, double latency_ms,
               double jitter_ms, Cell* cell) {
  cell->dir = testing::MakeTempDir(name);
  cell->out = cell->dir + "/planner";
  cell->server = StartServer(cell->dir);
  ASSERT_TRUE(cell->server->listening()) << cell->server->log();
  cell->driver = StartDriver(cell->dir, real_time_factor);
  ASSERT_TRUE(cell->driver->listening()) << cell->driver->log();
  cell->service_link = StartProxy(cell->dir, "service-link", cell->server->target(), latency_ms,
                                  jitter_ms);
  ASSERT_TRUE(cell->service_link->listening()) << cell->service_link->log();
  cell->driver_link =
      StartProxy(cell->dir, "driver-link", cell->driver->target(), latency_ms, jitter_ms);
  ASSERT_TRUE(cell->driver_link->listening()) << cell->driver_link->log();
}

// Executed plans' ages, and how many were over `max_s`.
int PlansOver(const nlohmann::json& report, double max_s, double* oldest_s) {
  int over = 0;
  *oldest_s = 0;
  for (const auto& c : report["policy_calls"]) {
    const double age = c.value("plan_age_s", 0.0);
    *oldest_s = std::max(*oldest_s, age);
    over += age > max_s;
  }
  return over;
}

TEST(SlowLink, TwentyMillisecondsWithJitterOnBothLinksChangesNothing) {
  Cell cell;
  ASSERT_NO_FATAL_FAILURE(StartCell("scn_faults_latency", "0", 20, 10, &cell));
  TestProcess planner(cell.dir, "planner",
                      PlannerArgs(cell.service_link->target(), cell.driver_link->target(),
                                  cell.out,
                                  {"--time-limit", "200", "--max-plan-age-ms", "10000"}));
  EXPECT_EQ(planner.Wait(230s), 0) << planner.log();
  ExpectDoneWithNothingHit(cell.out, cell.driver->target(), planner.log());
  const nlohmann::json report = Report(cell.out);
  double oldest_s = 0;
  EXPECT_EQ(PlansOver(report, 10.0, &oldest_s), 0);
  EXPECT_EQ(report["late_plans"], 0);
  std::cout << "20 +- 10 ms: " << report["policy_calls"].size() << " policy calls in "
            << report["wall_s"] << " s, oldest plan " << oldest_s << " s\n";
}

TEST(SlowLink, AServiceStallMakesAPlanLateAndItIsNotExecuted) {
  Cell cell;
  ASSERT_NO_FATAL_FAILURE(StartCell("scn_faults_stall", "0", 0, 0, &cell));
  // The stall starts after the first perception, so the first reach plan
  // (a receding MPPI plan, planned again when late) waits for it: its age
  // is over 2 s however fast the rest is. Unstalled plans here take about
  // 1.3 s from their observation, first perception included.
  const double max_age_s = 2.0;
  TestProcess planner(cell.dir, "planner",
                      PlannerArgs(cell.service_link->target(), cell.driver_link->target(),
                                  cell.out,
                                  {"--time-limit", "200", "--max-plan-age-ms", "2000",
                                   "--deadline-ms", "10000"}));
  ASSERT_TRUE(planner.WaitForLog("planner: perception 0", 120s)) << planner.log();
  cell.service_link->Signal(SIGUSR1);
  EXPECT_EQ(planner.Wait(230s), 0) << planner.log();
  const std::string log = planner.log();
  EXPECT_NE(log.find("over --max-plan-age-ms 2000: not executed"), std::string::npos) << log;
  ExpectDoneWithNothingHit(cell.out, cell.driver->target(), log);
  const nlohmann::json report = Report(cell.out);
  ASSERT_TRUE(report.is_object());
  double oldest_s = 0;
  const int over = PlansOver(report, max_age_s, &oldest_s);
  EXPECT_GE(report["late_plans"].get<int>(), 1) << report.dump();
  // Every plan over the age is one that was refused.
  EXPECT_EQ(over, report["late_plans"].get<int>()) << report.dump();
  std::cout << "2 s service stall: " << report["late_plans"] << " late plan(s) not executed, "
            << "oldest " << oldest_s << " s\n";
}

// The same stall with a service deadline shorter than it: the call's
// deadline fires (its retries bounded within it), the policy call fails and
// the episode ends with DEADLINE_EXCEEDED within the deadline and the
// planner's own slack; nothing was executed from the failed call, and the
// arm did not move.
TEST(SlowLink, AStallLongerThanTheDeadlineEndsTheEpisodeInBoundedTime) {
  Cell cell;
  ASSERT_NO_FATAL_FAILURE(StartCell("scn_faults_deadline", "0", 0, 0, &cell));
  TestProcess planner(cell.dir, "planner",
                      PlannerArgs(cell.service_link->target(), cell.driver_link->target(),
                                  cell.out, {"--deadline-ms", "500"}));
  ASSERT_TRUE(planner.WaitForLog("planner: perception 0", 120s)) << planner.log();
  const Clock::time_point t_stall = Clock::now();
  cell.service_link->Signal(SIGUSR1);
  EXPECT_EQ(planner.Wait(30s), 1) << planner.log();
  const double seconds = std::chrono::duration<double>(Clock::now() - t_stall).count();
  std::cout << "2 s stall, 500 ms deadline: the planner ended " << seconds
            << " s after the stall began\n";
  EXPECT_LT(seconds, 5.0) << planner.log();
  const std::string log = planner.log();
  EXPECT_NE(log.find("DEADLINE_EXCEEDED"), std::string::npos) << log;
  const nlohmann::json report = Report(cell.out);
  ASSERT_TRUE(report.is_object()) << log;
  EXPECT_EQ(report["trajectories"], 0) << report.dump();
  auto sim = Sim(cell.driver->target());
  ASSERT_NE(sim, nullptr);
  auto metrics = sim->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  EXPECT_EQ(metrics->sim_time_s, 0.0) << "the arm moved";
}

TEST(SlowLink, ADriverStallMidMotionStopsTheArm) {
  Cell cell;
  ASSERT_NO_FATAL_FAILURE(StartCell("scn_faults_driver_stall", "1", 0, 0, &cell));
  auto sim = Sim(cell.driver->target());
  ASSERT_NE(sim, nullptr);
  TestProcess planner(cell.dir, "planner",
                      PlannerArgs(cell.service_link->target(), cell.driver_link->target(),
                                  cell.out, {"--velocity-scale", "0.05"}));
  ASSERT_TRUE(planner.WaitForLog("-> trajectory", 120s)) << planner.log();
  std::this_thread::sleep_for(500ms);
  auto q = [&] {
    auto t = sim->SimGetGroundTruth();
    return t.ok() ? t->state.q : panda::JointVector::Zero();
  };
  const panda::JointVector q_before = q();
  std::this_thread::sleep_for(50ms);
  ASSERT_GT((q() - q_before).cwiseAbs().maxCoeff(), 0.0) << "the arm is not moving";
  cell.driver_link->Signal(SIGUSR1);
  // Two command timeouts (ping interval + ping timeout) and slack.
  std::this_thread::sleep_for(700ms);
  const panda::JointVector q_stopped = q();
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ((q() - q_stopped).cwiseAbs().maxCoeff(), 0.0) << cell.driver->log();
  auto metrics = sim->SimGetMetrics();
  ASSERT_TRUE(metrics.ok()) << metrics.status();
  EXPECT_EQ(metrics->watchdog_stops, 1) << cell.driver->log();
  EXPECT_TRUE(metrics->collisions.empty()) << Contacts(*metrics);
}

}  // namespace
}  // namespace scn::faults_testing
