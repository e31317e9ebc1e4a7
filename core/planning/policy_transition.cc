#include "core/planning/policy_transition.h"

#include "absl/strings/str_cat.h"

namespace scn::planning {
namespace {

// The value of `all` that `name_of` names `name`.
template <typename Enum, size_t n>
absl::StatusOr<Enum> ByName(const Enum (&all)[n], const char* (*name_of)(Enum),
                            const std::string& name, const char* what) {
  for (Enum value : all)
    if (name == name_of(value)) return value;
  return absl::InvalidArgumentError(absl::StrCat("unknown ", what, " '", name, "'"));
}

}  // namespace

const char* PolicyStateName(PolicyState state) {
  switch (state) {
    case PolicyState::kReach:
      return "reach";
    case PolicyState::kGrasp:
      return "grasp";
    case PolicyState::kLift:
      return "lift";
    case PolicyState::kPlace:
      return "place";
    case PolicyState::kRelease:
      return "release";
    case PolicyState::kDone:
      return "done";
  }
  return "?";
}

absl::StatusOr<PolicyState> ParsePolicyState(const std::string& name) {
  return ByName(kPolicyStates, PolicyStateName, name, "policy state");
}

const char* TransitionCauseName(TransitionCause cause) {
  switch (cause) {
    case TransitionCause::kNoObjectsLeft:
      return "no_objects_left";
    case TransitionCause::kNoGraspFound:
      return "no_grasp_found";
    case TransitionCause::kPregraspReached:
      return "pregrasp_reached";
    case TransitionCause::kNoProgress:
      return "no_progress";
    case TransitionCause::kGrasped:
      return "grasped";
    case TransitionCause::kGraspMissed:
      return "grasp_missed";
    case TransitionCause::kLifted:
      return "lifted";
    case TransitionCause::kNoPlacementFound:
      return "no_placement_found";
    case TransitionCause::kObjectDropped:
      return "object_dropped";
    case TransitionCause::kPlacementReached:
      return "placement_reached";
    case TransitionCause::kReleased:
      return "released";
  }
  return "?";
}

absl::StatusOr<TransitionCause> ParseTransitionCause(const std::string& name) {
  return ByName(kTransitionCauses, TransitionCauseName, name, "transition cause");
}

}  // namespace scn::planning
