// The rearrangement policy's states and the causes of its transitions: the
// vocabulary the policy, the planner's report and the benchmark's counts
// share. Apart from rearrangement_policy.h so that a reader of reports needs
// nothing of the planning itself.
#pragma once

#include <cstddef>
#include <iterator>
#include <string>

#include "absl/status/statusor.h"

namespace scn::planning {

enum class PolicyState { kReach, kGrasp, kLift, kPlace, kRelease, kDone };
inline constexpr PolicyState kPolicyStates[] = {PolicyState::kReach,   PolicyState::kGrasp,
                                                PolicyState::kLift,    PolicyState::kPlace,
                                                PolicyState::kRelease, PolicyState::kDone};
// "reach", "grasp", ...: stable (report.json, picture names).
const char* PolicyStateName(PolicyState state);
// The state PolicyStateName names `name`; InvalidArgument for any other name.
absl::StatusOr<PolicyState> ParsePolicyState(const std::string& name);

// Why the policy left a state, one value per kind of transition it makes
// (a caller counts these; the prose with the figures is the transition's
// detail). Moving to the next object goes through reach.
enum class TransitionCause {
  kNoObjectsLeft,     // reach -> done: no object left to move (or max_objects moved)
  kNoGraspFound,      // reach -> reach, next object: grasp selection kept no plan
  kPregraspReached,   // reach -> grasp
  kNoProgress,        // max_no_progress empty MPPI plans: reach -> reach (next object),
                      // place -> release (where the object is)
  kGrasped,           // grasp -> lift
  kGraspMissed,       // grasp -> reach: the grasp did not hold (the fingers closed on
                      // nothing, or the gripper said so); the same object again, or
                      // the next once max_grasp_attempts are used
  kLifted,            // lift -> place: placements were found
  kNoPlacementFound,  // lift -> release
  kObjectDropped,     // place -> reach: the fingers closed while placing; the same object
                      // again, or the next once max_grasp_attempts are used
  kPlacementReached,  // place -> release
  kReleased,          // release -> reach, next object
};
inline constexpr TransitionCause kTransitionCauses[] = {
    TransitionCause::kNoObjectsLeft,   TransitionCause::kNoGraspFound,
    TransitionCause::kPregraspReached, TransitionCause::kNoProgress,
    TransitionCause::kGrasped,         TransitionCause::kGraspMissed,
    TransitionCause::kLifted,          TransitionCause::kNoPlacementFound,
    TransitionCause::kObjectDropped,   TransitionCause::kPlacementReached,
    TransitionCause::kReleased};
static_assert(std::size(kTransitionCauses) == static_cast<size_t>(TransitionCause::kReleased) + 1,
              "kTransitionCauses lists every cause");

// "no_grasp_found", "grasp_missed", ...: stable, for files and counts
// (report.json's "cause"); never reworded.
const char* TransitionCauseName(TransitionCause cause);
// The cause TransitionCauseName names `name`; InvalidArgument for any other name.
absl::StatusOr<TransitionCause> ParseTransitionCause(const std::string& name);

struct PolicyTransition {
  PolicyState from = PolicyState::kReach;
  PolicyState to = PolicyState::kReach;
  TransitionCause cause = TransitionCause::kNoObjectsLeft;
  // For people: the cause in words with its figures, e.g. "no grasp found
  // (812 object points: 400 candidates, ...)"; the policy logs this line.
  std::string detail;
  double time_s = 0;  // the observation's
  int object = 0;     // index of the object being worked on (0, 1, ...)
};

}  // namespace scn::planning
