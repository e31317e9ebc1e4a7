// Results of the rearrangement benchmark (the paper's Table III protocol):
// one EpisodeResult per scene and method, read from the driver's ground
// truth (SimGetMetrics: grasps, placements, collisions by type and depth,
// drops) and the planner's report (times, policy calls), summed per method
// and written as markdown, JSON and a PNG bar chart.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "planner/episode_report.h"

namespace scn::planner {

// A method: a checker served by the service, an MPPI variant and the
// threshold the planner applies to the checker's probabilities.
struct RearrangeMethod {
  std::string checker;  // the service's checker name
  std::string variant;  // "default" (the paper's sampler) or "weighted"
  double threshold = 0;  // 0: the checker's own (the model file's)
  // "checker/variant", with "@threshold" when one is set.
  std::string Name() const;
  // The checker and variant alone: the methods a threshold sweep draws as one curve.
  std::string Group() const { return checker + "/" + variant; }
};

// Every method at every threshold (each in (0, 1)), methods outer; no
// thresholds: the methods unchanged. InvalidArgument names a bad value.
absl::StatusOr<std::vector<RearrangeMethod>> WithThresholds(
    const std::vector<RearrangeMethod>& methods, const std::string& thresholds);

struct EpisodeResult {
  int scene = 0;
  int objects = 0;  // on the table at the start
  int planner_exit = -1;
  std::string outcome;  // the planner report's ("done", "time limit", ...)
  int grasps_attempted = 0, grasps_succeeded = 0;
  int placements_attempted = 0, placements_succeeded = 0, placements_in_zone = 0;
  int drops = 0, toppled = 0;
  std::map<std::string, int> collisions;           // by type: ROBOT_OBJECT, SELF, ...
  std::map<std::string, double> max_depth_m;       // by type
  int robot_scene_deeper_than_1cm = 0;             // ROBOT_OBJECT and ROBOT_TABLE
  // Every contact the driver counted: "TYPE link[/other] depth_mm at t s
  // during PURPOSE".
  std::vector<std::string> collision_list;
  // Contacts by the purpose of the planner's command running when each
  // began (ContactPurposes), and those deeper than 1 cm.
  std::map<std::string, int> contacts_by_purpose, deep_contacts_by_purpose;
  double wall_s = 0;        // the planner's episode wall time
  double planning_s = 0;    // summed policy-call time
  // Of it, the time waiting on the collision checker, per scorer call kind
  // (the planner report's checker_seconds; empty from older reports).
  std::map<std::string, double> checker_s;
  double perception_s = 0;
  int policy_calls = 0;
  double mppi_call_median_s = 0;
  // Where objects were lost (the planner's transitions by cause).
  int no_grasp_found = 0, grasp_missed = 0, no_placement_found = 0, no_progress = 0;

  // Robot-scene contacts: ROBOT_OBJECT and ROBOT_TABLE, as the sweeps count them.
  int RobotSceneContacts() const;
};

// A command the planner issued, on the robot's clock (the planner
// report's policy calls that returned one).
struct IssuedCommand {
  double robot_time_s = 0;
  std::string purpose;
};

// The planner report's share of an episode's result: the outcome, times,
// policy calls and where objects were lost (transitions counted by cause).
void AddPlannerReport(const EpisodeReport& report, EpisodeResult* result);

// The commands the report's policy calls issued (not "none", not "done"),
// sorted by robot time (for PurposeAt).
std::vector<IssuedCommand> IssuedCommands(const EpisodeReport& report);

// The purpose of the command running at robot time t: the last one issued
// at or before t ("before the first command" when none was). The planner
// waits for a discrete command to finish before it issues the next, and
// MPPI trajectories are replaced every call, so the last one issued is the
// one moving the robot. `commands` sorted by time.
std::string PurposeAt(const std::vector<IssuedCommand>& commands, double t);

struct MethodSummary {
  RearrangeMethod method;
  std::vector<EpisodeResult> episodes;
  int Sum(int EpisodeResult::*field) const;
  double Sum(double EpisodeResult::*field) const;
  int Collisions(const std::string& type) const;
  double MaxDepth(const std::string& type) const;
  double MedianMppiCall() const;
  // contacts_by_purpose (or deep_...) summed over the episodes.
  std::map<std::string, int> ContactsByPurpose(bool deep) const;
};

struct RearrangeRun {
  int scenes = 0, objects_per_scene = 0;
  uint64_t seed = 0;
  std::string model;
  std::vector<std::string> planner_args;
  std::vector<MethodSummary> methods;
  // "perception" (the default) or "given-grasps" (SIMULATION ONLY: the
  // simulator's masks and grasps on the true meshes; planner/given_grasps.h).
  std::string protocol = "perception";
};

absl::Status WriteRearrangeJson(const std::string& path, const RearrangeRun& run);
// Reads what WriteRearrangeJson wrote (an earlier run, to compare with);
// InvalidArgument names the file for a malformed one, NotFound for none.
absl::StatusOr<RearrangeRun> ReadRearrangeJson(const std::string& path);
// A short name for a run's model in legends: the folder of ".../NAME/model.scnmodel",
// else the file's stem; "" without a model.
std::string ModelLabel(const std::string& model_path);
std::string RearrangeMarkdown(const RearrangeRun& run);
absl::Status WriteRearrangePng(const std::string& path, const RearrangeRun& run);
// True when some checker/variant ran at two thresholds or more.
bool HasThresholdSweep(const RearrangeRun& run);
// The sweep, one curve per checker/variant through its thresholds: objects
// placed and robot-scene contacts (all, and deeper than 1 cm) against the
// threshold, and objects placed against contacts, the trade-off on which
// models compare whatever their thresholds mean. `compared` (earlier runs'
// sweeps, on the same scenes for a fair picture) join every panel, thinner.
absl::Status WriteThresholdSweepPng(const std::string& path, const RearrangeRun& run,
                                    const std::vector<RearrangeRun>& compared = {});

}  // namespace scn::planner
