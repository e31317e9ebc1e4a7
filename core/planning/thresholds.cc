#include "core/planning/thresholds.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace scn::planning {

Thresholds Thresholds::Uniform(double threshold, std::string source) {
  return Thresholds{threshold, threshold, threshold, threshold, std::move(source)};
}

absl::StatusOr<Thresholds> ResolveThresholds(const ThresholdOverrides& o, double scorer_threshold,
                                             const std::string& scorer_source,
                                             const ThresholdOverrides& m) {
  for (const auto& [value, name] : {std::pair{o.all, "threshold"},
                                    std::pair{o.gripper_pose, "gripper threshold"},
                                    std::pair{o.configuration, "configuration threshold"},
                                    std::pair{o.mppi, "MPPI threshold"},
                                    std::pair{m.gripper_pose, "model's gripper threshold"},
                                    std::pair{m.configuration, "model's configuration threshold"},
                                    std::pair{m.mppi, "model's MPPI threshold"}}) {
    if (!(value >= 0 && value < 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("ResolveThresholds: ", name, " ", value, " is not in [0, 1) (0: inherit)"));
    }
  }
  if (!(scorer_threshold > 0 && scorer_threshold < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ResolveThresholds: the scorer's threshold ", scorer_threshold, " is not in (0, 1)"));
  }
  Thresholds t;
  t.object_pose = o.all > 0 ? o.all : scorer_threshold;
  t.source = o.all > 0 ? "options" : scorer_source;
  // The model's point for a question stands in for inheriting, unless the
  // user chose a threshold for every check.
  auto model = [&](double v) { return o.all > 0 ? 0.0 : v; };
  auto pick = [](double user, double from_model, double inherited) {
    return user > 0 ? user : (from_model > 0 ? from_model : inherited);
  };
  t.gripper_pose = pick(o.gripper_pose, model(m.gripper_pose), t.object_pose);
  t.configuration = pick(o.configuration, model(m.configuration), t.object_pose);
  t.mppi = pick(o.mppi, o.configuration > 0 ? 0.0 : model(m.mppi), t.configuration);
  return t;
}

absl::Status ValidateThreshold(double threshold, const char* who, const char* name) {
  if (threshold > 0 && threshold <= 1) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      who, ": ", name, " ", threshold,
      " is not in (0, 1] (planning::ResolveThresholds gives every check's threshold)"));
}

}  // namespace scn::planning
