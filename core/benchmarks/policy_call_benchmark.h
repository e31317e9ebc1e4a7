// The time of one MPPI policy call (core/planning/mppi.h) over several
// ConfigurationScorers side by side: the same planner options and seed on
// each, call r of every scorer before call r + 1 of any (so a loaded machine
// slows them alike), medians over the repeats. What `scn bench-mppi` runs:
// the in-process scorer against the service's (client/service_scorer.h),
// each through the trajectory query and through the configuration path it
// replaced.
//
// Units: seconds. No gRPC here: a service scorer is handed in by the
// caller, with a function reporting where its calls spent their time.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/mppi.h"
#include "core/robot/panda_model.h"

namespace scn::benchmarks {

// Where a scorer's calls spent their time, summed over the calls since it
// was last asked (seconds); zeros where a scorer cannot tell.
struct ScorerCallSplit {
  double client_encode = 0;  // building the request from the caller's arrays
  double client_decode = 0;  // the answer from the response
  double server_queue = 0;   // waiting in the server's batcher
  double server_kinematics = 0;  // interpolation, forward kinematics, self-collision
  double server_scoring = 0;     // the checker against the scene
  double server_compute = 0;     // the engine call (kinematics + scoring + reduction)
};

struct PolicyScorer {
  std::string name;  // row label
  const planning::ConfigurationScorer* scorer = nullptr;
  planning::ObjectHandle held;  // the held object as this scorer knows it
  // The split since the previous call; null: none to report.
  std::function<ScorerCallSplit()> take_split;
};

// A scorer that checks trajectories as MPPI did before the trajectory
// query: every check interpolated here and scored as a configuration, with
// no cut (ConfigurationScorer's default ScoreTrajectories over `inner`'s
// ScoreConfigurations). The "before" rows.
class ConfigurationPathScorer : public planning::ConfigurationScorer {
 public:
  explicit ConfigurationPathScorer(const planning::ConfigurationScorer* inner) : inner_(inner) {}
  absl::Status SetScene(const float*, int64_t) override;
  absl::StatusOr<planning::ObjectHandle> AddObject(const float*, int64_t) override;
  absl::Status ReleaseObject(const planning::ObjectHandle&) override;
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& query,
                                   RobotResult* result) const override {
    return inner_->ScoreConfigurations(query, result);
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle& object, const float* poses_B,
                                int64_t n, float* probabilities,
                                uint8_t* out_of_volume) const override {
    return inner_->ScoreObjectPoses(object, poses_B, n, probabilities, out_of_volume);
  }
  double threshold() const override { return inner_->threshold(); }

 private:
  const planning::ConfigurationScorer* inner_;
};

struct PolicyCallOptions {
  planning::MppiOptions mppi;  // T, H, C, method, seed, skip_beyond_best
  int repeats = 5;             // timed calls per scorer, after one warm-up call each
};

struct PolicyCallRow {
  std::string scorer;
  int64_t configurations = 0;  // checked by the scorer in the last call
  double median_s = 0, best_s = 0;
  double median_scoring_s = 0;  // inside the scorer's calls
  ScorerCallSplit median_split;  // per part, the median over the calls
  double plan_cost = 0;          // the last call's
  int plan_waypoints = 0;
};

// One row per scorer, in order. Every scorer's planner is created from the
// same options, so each sees the same rollouts: `same_plans` (when given)
// says whether every scorer's last plan was the first's. Errors: MPPI's
// options, or a scorer's status.
absl::StatusOr<std::vector<PolicyCallRow>> TimePolicyCalls(
    const std::vector<PolicyScorer>& scorers, const panda::JointVector& q0,
    const std::vector<panda::JointVector>& goals, double opening, const Pose& X_HO,
    const PolicyCallOptions& options, bool* same_plans = nullptr);

}  // namespace scn::benchmarks
