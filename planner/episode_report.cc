#include "planner/episode_report.h"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/common/file_io.h"
#include "nlohmann/json.hpp"

namespace scn::planner {
namespace {

PolicyCallRecord CallFromJson(const nlohmann::json& j) {
  PolicyCallRecord c;
  c.index = j.at("index").get<int>();
  c.state = j.at("state").get<std::string>();
  c.time_s = j.at("time_s").get<double>();
  c.seconds = j.at("seconds").get<double>();
  c.command = j.at("command").get<std::string>();
  c.purpose = j.at("purpose").get<std::string>();
  c.robot_time_s = j.at("robot_time_s").get<double>();
  c.waypoints = j.at("waypoints").get<int>();
  c.mppi_configurations = j.at("mppi_configurations").get<int64_t>();
  c.plan_age_s = j.value("plan_age_s", 0.0);  // absent from reports before plan ages
  return c;
}

// nlohmann's exceptions name a missing field or one of the wrong type; an
// unknown state or cause name comes back as a status.
absl::StatusOr<planning::PolicyTransition> TransitionFromJson(const nlohmann::json& j,
                                                              size_t index) {
  const std::string where = absl::StrCat("transition ", index);
  if (!j.contains("cause")) {
    return absl::InvalidArgumentError(
        absl::StrCat(where,
                     " has no cause (a report from a planner before transition causes; "
                     "run the episode again)"));
  }
  const absl::StatusOr<planning::PolicyState> from =
      planning::ParsePolicyState(j.at("from").get<std::string>());
  const absl::StatusOr<planning::PolicyState> to =
      planning::ParsePolicyState(j.at("to").get<std::string>());
  const absl::StatusOr<planning::TransitionCause> cause =
      planning::ParseTransitionCause(j.at("cause").get<std::string>());
  for (const absl::Status& st : {from.status(), to.status(), cause.status()})
    if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat(where, ": ", st.message()));
  planning::PolicyTransition t;
  t.from = *from;
  t.to = *to;
  t.cause = *cause;
  t.detail = j.at("detail").get<std::string>();
  t.time_s = j.at("time_s").get<double>();
  t.object = j.at("object").get<int>();
  return t;
}

}  // namespace

int EpisodeReport::CountTransitions(planning::TransitionCause cause) const {
  return static_cast<int>(
      std::count_if(transitions.begin(), transitions.end(),
                    [cause](const planning::PolicyTransition& t) { return t.cause == cause; }));
}

MppiCallSeconds EpisodeReport::MppiCalls() const {
  std::vector<double> seconds;
  for (const PolicyCallRecord& c : policy_calls)
    if (c.mppi_configurations > 0) seconds.push_back(c.seconds);
  MppiCallSeconds s;
  if (seconds.empty()) return s;
  std::sort(seconds.begin(), seconds.end());
  s.count = static_cast<int>(seconds.size());
  s.median = seconds[seconds.size() / 2];
  s.max = seconds.back();
  return s;
}

std::string EpisodeReportJson(const EpisodeReport& r) {
  nlohmann::json j;
  j["outcome"] = r.outcome;
  j["objects_moved"] = r.objects_moved;
  j["grasps_attempted"] = r.grasps_attempted;
  j["grasps_succeeded"] = r.grasps_succeeded;
  j["gripper_opens"] = r.gripper_opens;
  j["perceptions"] = r.perceptions;
  j["objects_seen"] = r.objects_seen;
  j["trajectories"] = r.trajectories;
  j["collided_motions"] = r.collided_motions;
  j["late_plans"] = r.late_plans;
  j["driver_recoveries"] = r.driver_recoveries;
  j["wall_s"] = r.wall_s;
  j["perception_s"] = r.perception_s;
  j["execution_s"] = r.execution_s;
  j["state_seconds"] = r.state_seconds;
  j["checker_seconds"] = r.checker_seconds;
  j["checks_below_table"] = r.checks_below_table;
  j["policy_calls"] = nlohmann::json::array();
  for (const PolicyCallRecord& c : r.policy_calls) {
    j["policy_calls"].push_back({{"index", c.index},
                                 {"state", c.state},
                                 {"time_s", c.time_s},
                                 {"seconds", c.seconds},
                                 {"command", c.command},
                                 {"purpose", c.purpose},
                                 {"robot_time_s", c.robot_time_s},
                                 {"waypoints", c.waypoints},
                                 {"mppi_configurations", c.mppi_configurations},
                                 {"plan_age_s", c.plan_age_s}});
  }
  if (const MppiCallSeconds mppi = r.MppiCalls(); mppi.count > 0) {
    j["mppi_call_seconds"] = {{"count", mppi.count}, {"median", mppi.median}, {"max", mppi.max}};
  }
  j["transitions"] = nlohmann::json::array();
  for (const planning::PolicyTransition& t : r.transitions) {
    j["transitions"].push_back({{"from", planning::PolicyStateName(t.from)},
                                {"to", planning::PolicyStateName(t.to)},
                                {"cause", planning::TransitionCauseName(t.cause)},
                                {"detail", t.detail},
                                {"time_s", t.time_s},
                                {"object", t.object}});
  }
  return j.dump(2) + "\n";
}

absl::StatusOr<EpisodeReport> ParseEpisodeReportJson(const std::string& text) {
  EpisodeReport r;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    r.outcome = j.at("outcome").get<std::string>();
    r.objects_moved = j.at("objects_moved").get<int>();
    r.grasps_attempted = j.at("grasps_attempted").get<int>();
    r.grasps_succeeded = j.at("grasps_succeeded").get<int>();
    r.gripper_opens = j.at("gripper_opens").get<int>();
    r.perceptions = j.at("perceptions").get<int>();
    r.objects_seen = j.at("objects_seen").get<std::vector<int>>();
    r.trajectories = j.at("trajectories").get<int>();
    r.collided_motions = j.at("collided_motions").get<int>();
    // Absent from reports before the fault handling: none happened.
    r.late_plans = j.value("late_plans", 0);
    r.driver_recoveries = j.value("driver_recoveries", 0);
    r.wall_s = j.at("wall_s").get<double>();
    r.perception_s = j.at("perception_s").get<double>();
    r.execution_s = j.at("execution_s").get<double>();
    r.state_seconds = j.at("state_seconds").get<std::map<std::string, double>>();
    // Absent from reports before the checker's time was kept.
    if (j.contains("checker_seconds"))
      r.checker_seconds = j.at("checker_seconds").get<std::map<std::string, double>>();
    // Absent from reports before the table plane was tested.
    r.checks_below_table = j.value("checks_below_table", int64_t{0});
    for (const nlohmann::json& c : j.at("policy_calls")) r.policy_calls.push_back(CallFromJson(c));
    for (const nlohmann::json& jt : j.at("transitions")) {
      absl::StatusOr<planning::PolicyTransition> t = TransitionFromJson(jt, r.transitions.size());
      if (!t.ok()) return t.status();
      r.transitions.push_back(*std::move(t));
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(e.what());
  }
  return r;
}

absl::Status WriteReport(const std::string& path, const EpisodeReport& report) {
  return WriteFile(path, EpisodeReportJson(report));
}

}  // namespace scn::planner
