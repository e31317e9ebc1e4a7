// The planner's report of one episode (report.json in its output folder):
// what the planner did, in its own view (the rearrangement benchmark takes
// the ground truth from the driver and times and transitions from here).
// scn_planner writes it and scn_bench_rearrange reads it back through this
// one type and its JSON pair; every JSON key is its field's name.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/planning/policy_transition.h"

namespace scn::planner {

struct PolicyCallRecord {
  int index = 0;
  std::string state;   // before the call
  double time_s = 0;   // episode time at the call
  double seconds = 0;  // the call itself
  std::string command;
  std::string purpose;      // the command's (PolicyCommand::purpose)
  double robot_time_s = 0;  // the robot's clock (joint state stamp) at the call
  int waypoints = 0;
  int64_t mppi_configurations = 0;  // checked by the MPPI plan this call returned
  // A trajectory's age when it was sent or refused: since the joint state
  // it was planned from was read (s; 0 for other commands).
  double plan_age_s = 0;
};

// Durations of the policy calls that returned an MPPI plan (each includes a
// grasp or placement selection made in the same call), in s.
struct MppiCallSeconds {
  int count = 0;  // 0: no call planned, and the figures below are 0
  double median = 0, max = 0;
};

struct EpisodeReport {
  std::string outcome;  // "done", "time limit", "stopped", "error: ..."
  int objects_moved = 0, grasps_attempted = 0, grasps_succeeded = 0;
  int gripper_opens = 0;  // gripper moves wider than 1 cm: for the reach, after a miss, releases
  int perceptions = 0, trajectories = 0, collided_motions = 0;
  // Trajectories not executed for their age (--max-plan-age-ms), and
  // driver recoveries tried after the driver went away.
  int late_plans = 0, driver_recoveries = 0;
  double wall_s = 0, perception_s = 0, execution_s = 0;
  std::vector<PolicyCallRecord> policy_calls;
  std::map<std::string, double> state_seconds;  // wall time per policy state
  // Wall time waiting on the collision checker per scorer call kind
  // (planning::TimingScorer: "set_scene", "poses", "configurations",
  // "trajectories", ...), counted inside the policy calls' time.
  std::map<std::string, double> checker_seconds;
  // Configuration and trajectory checks the perceived table plane called
  // colliding (planning::TablePlaneScorer), whatever the checker answered.
  int64_t checks_below_table = 0;
  std::vector<planning::PolicyTransition> transitions;
  std::vector<int> objects_seen;  // clusters per perception

  // The transitions with this cause.
  int CountTransitions(planning::TransitionCause cause) const;
  MppiCallSeconds MppiCalls() const;
};

// The report as JSON text: the fields under their names (states and causes
// by their names: PolicyStateName, TransitionCauseName), and beside them
// "mppi_call_seconds", MppiCalls() when some call planned (for people;
// derived, so the reader skips it).
std::string EpisodeReportJson(const EpisodeReport& report);

// What EpisodeReportJson wrote. InvalidArgument for text that is not JSON
// (the message is the JSON parser's), for a missing field or one of the
// wrong type, and for a transition without a cause (a report from a planner
// before transition causes: its "reason" prose is not parsed into one).
absl::StatusOr<EpisodeReport> ParseEpisodeReportJson(const std::string& text);

// EpisodeReportJson into the file at `path` (WriteFile's errors).
absl::Status WriteReport(const std::string& path, const EpisodeReport& report);

}  // namespace scn::planner
