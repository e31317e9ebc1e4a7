// The probabilities above which each of the planner's checks collides,
// resolved once (ResolveThresholds) against the scorer's threshold and
// passed down to grasp selection, placement selection and MPPI, which take
// them as given. The "0: inherit" rules of the user's overrides live in
// ResolveThresholds and nowhere else.
#pragma once

#include <string>

#include "absl/status/statusor.h"

namespace scn::planning {

// The value of a module's threshold option before ResolveThresholds has
// set it: not a threshold, so the module's validation refuses it.
inline constexpr double kUnsetThreshold = -1;

// Resolved thresholds: each in (0, 1).
struct Thresholds {
  double object_pose;    // placement samples: the held object alone against the scene
  double gripper_pose;   // grasp selection: the gripper (and approach) poses
  double configuration;  // arm, hand and held object at grasps, pre-grasps and placements
  double mppi;           // every MPPI rollout check
  // Where object_pose came from: "options" (an override), or the scorer's
  // source (e.g. "planner_threshold", "default_threshold").
  std::string source;

  // One threshold for every check (tests and tools without overrides).
  static Thresholds Uniform(double threshold, std::string source = "uniform");
};

// What a user asks for; 0 inherits, as each field says.
struct ThresholdOverrides {
  double all = 0;            // every check; 0: the scorer's threshold
  double gripper_pose = 0;   // 0: all's
  double configuration = 0;  // 0: all's
  double mppi = 0;           // 0: configuration's
};

// InvalidArgument for an override outside [0, 1) or a scorer threshold
// outside (0, 1). `scorer_source` names where the scorer's threshold came
// from (kept in Thresholds::source when no override replaces it).
// `model`: the scorer's per-question operating points
// (ConfigurationScorer::question_thresholds; `all` unused), which take the
// place of inheriting where the user set neither that question's threshold
// nor one for every check: the user's flags, then the model's per-question
// points, then the one threshold.
absl::StatusOr<Thresholds> ResolveThresholds(const ThresholdOverrides& overrides,
                                             double scorer_threshold,
                                             const std::string& scorer_source,
                                             const ThresholdOverrides& model = {});

// InvalidArgument unless every threshold is in (0, 1]; `who` names the caller.
absl::Status ValidateThreshold(double threshold, const char* who, const char* name);

}  // namespace scn::planning
