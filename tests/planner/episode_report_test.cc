#include "planner/episode_report.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "core/common/file_io.h"
#include "nlohmann/json.hpp"

namespace scn::planner {
namespace {

using planning::PolicyState;
using planning::PolicyTransition;
using planning::TransitionCause;

// Every field set, the doubles ones whose decimal forms are long.
EpisodeReport FullReport() {
  EpisodeReport r;
  r.outcome = "done";
  r.objects_moved = 2;
  r.grasps_attempted = 4;
  r.grasps_succeeded = 3;
  r.gripper_opens = 6;
  r.perceptions = 5;
  r.trajectories = 17;
  r.collided_motions = 1;
  r.late_plans = 2;
  r.driver_recoveries = 1;
  r.wall_s = 61.0 / 3;
  r.perception_s = 0.1 + 0.2;
  r.execution_s = 1e-7;
  r.policy_calls = {{0, "reach", 0.0, 0.25, "gripper-move", "open for the reach", 12.5, 0, 0},
                    {1, "reach", 0.3, 1.0 / 7, "trajectory", "reach", 13.0, 32, 80000, 0.75},
                    {2, "grasp", 1.9, 0.002, "none", "", 14.25, 0, 0}};
  r.state_seconds = {{"reach", 2.0 / 3}, {"grasp", 0.5}};
  r.checker_seconds = {{"set_scene", 0.125}, {"trajectories", 1.0 / 3}};
  r.checks_below_table = 7;
  r.transitions = {{PolicyState::kReach, PolicyState::kGrasp, TransitionCause::kPregraspReached,
                    "pre-grasp 0 reached: width 0.0500 m", 1.75, 0},
                   {PolicyState::kGrasp, PolicyState::kReach, TransitionCause::kGraspMissed,
                    "fingers closed on nothing (width 0.0000 m), 2 attempts used", 3.5, 0},
                   {PolicyState::kReach, PolicyState::kDone, TransitionCause::kNoObjectsLeft,
                    "no objects left (2 moved, 3 attempted)", 9.0, 1}};
  r.objects_seen = {3, 2, 0};
  return r;
}

void ExpectSameReport(const EpisodeReport& a, const EpisodeReport& b) {
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.objects_moved, b.objects_moved);
  EXPECT_EQ(a.grasps_attempted, b.grasps_attempted);
  EXPECT_EQ(a.grasps_succeeded, b.grasps_succeeded);
  EXPECT_EQ(a.gripper_opens, b.gripper_opens);
  EXPECT_EQ(a.perceptions, b.perceptions);
  EXPECT_EQ(a.trajectories, b.trajectories);
  EXPECT_EQ(a.collided_motions, b.collided_motions);
  EXPECT_EQ(a.late_plans, b.late_plans);
  EXPECT_EQ(a.driver_recoveries, b.driver_recoveries);
  EXPECT_EQ(a.checks_below_table, b.checks_below_table);
  // Exactly: the JSON keeps every double's shortest round-trip form.
  EXPECT_EQ(a.wall_s, b.wall_s);
  EXPECT_EQ(a.perception_s, b.perception_s);
  EXPECT_EQ(a.execution_s, b.execution_s);
  ASSERT_EQ(a.policy_calls.size(), b.policy_calls.size());
  for (size_t i = 0; i < a.policy_calls.size(); ++i) {
    const PolicyCallRecord &x = a.policy_calls[i], &y = b.policy_calls[i];
    EXPECT_EQ(x.index, y.index) << i;
    EXPECT_EQ(x.state, y.state) << i;
    EXPECT_EQ(x.time_s, y.time_s) << i;
    EXPECT_EQ(x.seconds, y.seconds) << i;
    EXPECT_EQ(x.command, y.command) << i;
    EXPECT_EQ(x.purpose, y.purpose) << i;
    EXPECT_EQ(x.robot_time_s, y.robot_time_s) << i;
    EXPECT_EQ(x.waypoints, y.waypoints) << i;
    EXPECT_EQ(x.mppi_configurations, y.mppi_configurations) << i;
    EXPECT_EQ(x.plan_age_s, y.plan_age_s) << i;
  }
  EXPECT_EQ(a.state_seconds, b.state_seconds);
  EXPECT_EQ(a.checker_seconds, b.checker_seconds);
  ASSERT_EQ(a.transitions.size(), b.transitions.size());
  for (size_t i = 0; i < a.transitions.size(); ++i) {
    const PolicyTransition &x = a.transitions[i], &y = b.transitions[i];
    EXPECT_EQ(x.from, y.from) << i;
    EXPECT_EQ(x.to, y.to) << i;
    EXPECT_EQ(x.cause, y.cause) << i;
    EXPECT_EQ(x.detail, y.detail) << i;
    EXPECT_EQ(x.time_s, y.time_s) << i;
    EXPECT_EQ(x.object, y.object) << i;
  }
  EXPECT_EQ(a.objects_seen, b.objects_seen);
}

TEST(EpisodeReportTest, AReportWrittenThenReadIsTheSame) {
  const std::string path = ::testing::TempDir() + "/episode_report_test.json";
  for (const EpisodeReport& written : {FullReport(), EpisodeReport{}}) {
    ASSERT_TRUE(WriteReport(path, written).ok());
    const absl::StatusOr<std::string> text = ReadFile(path);
    ASSERT_TRUE(text.ok()) << text.status();
    const absl::StatusOr<EpisodeReport> read = ParseEpisodeReportJson(*text);
    ASSERT_TRUE(read.ok()) << read.status() << "\n" << *text;
    ExpectSameReport(written, *read);
    EXPECT_EQ(EpisodeReportJson(*read), *text);
  }
}

// A report from a planner before the fault handling (no late_plans,
// driver_recoveries or plan ages) reads with none of them.
TEST(EpisodeReportTest, AReportWithoutTheFaultCountsReadsAsNone) {
  nlohmann::json j = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  j.erase("late_plans");
  j.erase("driver_recoveries");
  j.erase("checker_seconds");
  j.erase("checks_below_table");
  for (auto& c : j["policy_calls"]) c.erase("plan_age_s");
  const absl::StatusOr<EpisodeReport> read = ParseEpisodeReportJson(j.dump());
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_TRUE(read->checker_seconds.empty());
  EXPECT_EQ(read->checks_below_table, 0);
  EXPECT_EQ(read->late_plans, 0);
  EXPECT_EQ(read->driver_recoveries, 0);
  EXPECT_EQ(read->policy_calls[1].plan_age_s, 0.0);
}

// One key per field, named as the field; mppi_call_seconds is derived.
TEST(EpisodeReportTest, TheKeysAreTheFieldNames) {
  const nlohmann::json j = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  std::set<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.insert(key);
  const std::set<std::string> expected = {
      "outcome",       "objects_moved", "grasps_attempted", "grasps_succeeded",
      "gripper_opens", "perceptions",   "trajectories",     "collided_motions",
      "wall_s",        "perception_s",  "execution_s",      "policy_calls",
      "state_seconds", "transitions",   "objects_seen",     "mppi_call_seconds",
      "late_plans",    "driver_recoveries", "checker_seconds", "checks_below_table"};
  EXPECT_EQ(keys, expected);
  const nlohmann::json& t = j["transitions"][1];
  EXPECT_EQ(t["from"], "grasp");
  EXPECT_EQ(t["to"], "reach");
  EXPECT_EQ(t["cause"], "grasp_missed");
  EXPECT_EQ(t["detail"], "fingers closed on nothing (width 0.0000 m), 2 attempts used");
  EXPECT_EQ(t.size(), 6u);
  EXPECT_EQ(j["policy_calls"][0].size(), 10u);
}

TEST(EpisodeReportTest, MppiCallsAreThePlanningCalls) {
  EpisodeReport r = FullReport();
  r.policy_calls[0].mppi_configurations = 100;
  r.policy_calls[0].seconds = 0.5;
  r.policy_calls[2].mppi_configurations = 100;
  r.policy_calls[2].seconds = 0.1;
  const MppiCallSeconds s = r.MppiCalls();
  EXPECT_EQ(s.count, 3);
  EXPECT_DOUBLE_EQ(s.median, 1.0 / 7);
  EXPECT_DOUBLE_EQ(s.max, 0.5);
  const nlohmann::json j = nlohmann::json::parse(EpisodeReportJson(r));
  EXPECT_EQ(j["mppi_call_seconds"]["count"], 3);
  EXPECT_DOUBLE_EQ(j["mppi_call_seconds"]["median"].get<double>(), 1.0 / 7);
  EXPECT_EQ(EpisodeReport{}.MppiCalls().count, 0);
  EXPECT_FALSE(
      nlohmann::json::parse(EpisodeReportJson(EpisodeReport{})).contains("mppi_call_seconds"));
}

TEST(EpisodeReportTest, CountsTransitionsByCause) {
  const EpisodeReport r = FullReport();
  EXPECT_EQ(r.CountTransitions(TransitionCause::kGraspMissed), 1);
  EXPECT_EQ(r.CountTransitions(TransitionCause::kNoGraspFound), 0);
}

// A report from before transition causes has "reason" prose only: refused,
// not guessed from the words.
TEST(EpisodeReportTest, RefusesAReportWithoutCauses) {
  nlohmann::json j = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  for (auto& t : j["transitions"]) {
    t["reason"] = t["detail"];
    t.erase("detail");
    t.erase("cause");
  }
  const absl::StatusOr<EpisodeReport> r = ParseEpisodeReportJson(j.dump());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("transition 0 has no cause"), std::string::npos)
      << r.status();
}

TEST(EpisodeReportTest, MalformedReportsAreInvalidArguments) {
  nlohmann::json unknown = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  unknown["transitions"][2]["cause"] = "gave_up";
  nlohmann::json missing = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  missing.erase("wall_s");
  nlohmann::json wrong_type = nlohmann::json::parse(EpisodeReportJson(FullReport()));
  wrong_type["policy_calls"][1]["seconds"] = "fast";
  for (const std::string& text : {std::string("{\"outcome\": "), std::string("[]"), unknown.dump(),
                                  missing.dump(), wrong_type.dump()}) {
    const absl::StatusOr<EpisodeReport> r = ParseEpisodeReportJson(text);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << text;
  }
  EXPECT_NE(ParseEpisodeReportJson(unknown.dump())
                .status()
                .message()
                .find("transition 2: unknown transition cause 'gave_up'"),
            std::string::npos);
}

}  // namespace
}  // namespace scn::planner
