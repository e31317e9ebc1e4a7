#include "core/benchmarks/policy_call_benchmark.h"

#include <algorithm>
#include <chrono>
#include <memory>

#include "absl/strings/str_cat.h"

namespace scn::benchmarks {
namespace {

using SteadyTime = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Adds up the time spent inside a scorer's scoring calls, so a policy call
// splits into scoring and the planner's own work.
class TimedScorer : public planning::ConfigurationScorer {
 public:
  explicit TimedScorer(const planning::ConfigurationScorer* inner) : inner_(inner) {}
  absl::Status SetScene(const float*, int64_t) override {
    return absl::FailedPreconditionError("TimedScorer: set the scene on the scorer it times");
  }
  absl::StatusOr<planning::ObjectHandle> AddObject(const float*, int64_t) override {
    return absl::FailedPreconditionError("TimedScorer: add objects to the scorer it times");
  }
  absl::Status ReleaseObject(const planning::ObjectHandle&) override {
    return absl::FailedPreconditionError("TimedScorer: release objects on the scorer it times");
  }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& q,
                                   RobotResult* r) const override {
    const auto t0 = SteadyTime::now();
    absl::Status st = inner_->ScoreConfigurations(q, r);
    seconds += std::chrono::duration<double>(SteadyTime::now() - t0).count();
    return st;
  }
  absl::Status ScoreTrajectories(const planning::TrajectoryScoringQuery& q,
                                 TrajectoryResult* r) const override {
    const auto t0 = SteadyTime::now();
    absl::Status st = inner_->ScoreTrajectories(q, r);
    seconds += std::chrono::duration<double>(SteadyTime::now() - t0).count();
    return st;
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle& o, const float* poses, int64_t n,
                                float* p, uint8_t* oov) const override {
    return inner_->ScoreObjectPoses(o, poses, n, p, oov);
  }
  double threshold() const override { return inner_->threshold(); }
  mutable double seconds = 0;

 private:
  const planning::ConfigurationScorer* inner_;
};

absl::Status NotHere(const char* what) {
  return absl::FailedPreconditionError(
      absl::StrCat("ConfigurationPathScorer: ", what, " on the scorer it wraps"));
}

}  // namespace

absl::Status ConfigurationPathScorer::SetScene(const float*, int64_t) {
  return NotHere("set the scene");
}
absl::StatusOr<planning::ObjectHandle> ConfigurationPathScorer::AddObject(const float*, int64_t) {
  return NotHere("add objects");
}
absl::Status ConfigurationPathScorer::ReleaseObject(const planning::ObjectHandle&) {
  return NotHere("release objects");
}

absl::StatusOr<std::vector<PolicyCallRow>> TimePolicyCalls(
    const std::vector<PolicyScorer>& scorers, const panda::JointVector& q0,
    const std::vector<panda::JointVector>& goals, double opening, const Pose& X_HO,
    const PolicyCallOptions& options, bool* same_plans) {
  if (options.repeats < 1) return absl::InvalidArgumentError("TimePolicyCalls: repeats < 1");
  struct Lane {
    std::unique_ptr<TimedScorer> timed;
    std::unique_ptr<planning::MppiPlanner> planner;
    std::vector<double> total, scoring;
    std::vector<ScorerCallSplit> splits;
    planning::MppiResult last;
  };
  std::vector<Lane> lanes(scorers.size());
  for (size_t i = 0; i < scorers.size(); ++i) {
    if (scorers[i].scorer == nullptr)
      return absl::InvalidArgumentError("TimePolicyCalls: a scorer is missing");
    auto planner = planning::MppiPlanner::Create(options.mppi);
    if (!planner.ok()) return planner.status();
    lanes[i].planner = std::make_unique<planning::MppiPlanner>(*std::move(planner));
    lanes[i].timed = std::make_unique<TimedScorer>(scorers[i].scorer);
  }
  for (int r = 0; r <= options.repeats; ++r) {  // r = 0: warm-up (first touch of buffers)
    for (size_t i = 0; i < scorers.size(); ++i) {
      Lane& lane = lanes[i];
      if (scorers[i].take_split) scorers[i].take_split();  // forget what came before
      lane.timed->seconds = 0;
      const auto t0 = SteadyTime::now();
      auto plan = lane.planner->Plan(*lane.timed, q0, goals, opening, scorers[i].held, X_HO);
      const double s = std::chrono::duration<double>(SteadyTime::now() - t0).count();
      if (!plan.ok())
        return absl::Status(plan.status().code(), absl::StrCat(scorers[i].name, ": ",
                                                               plan.status().message()));
      if (r == 0) continue;
      lane.total.push_back(s);
      lane.scoring.push_back(lane.timed->seconds);
      lane.splits.push_back(scorers[i].take_split ? scorers[i].take_split() : ScorerCallSplit{});
      lane.last = *std::move(plan);
    }
  }
  std::vector<PolicyCallRow> rows;
  for (size_t i = 0; i < scorers.size(); ++i) {
    const Lane& lane = lanes[i];
    PolicyCallRow row;
    row.scorer = scorers[i].name;
    row.configurations = lane.last.configurations_checked;
    row.median_s = Median(lane.total);
    row.best_s = *std::min_element(lane.total.begin(), lane.total.end());
    row.median_scoring_s = Median(lane.scoring);
    auto part = [&](double ScorerCallSplit::*field) {
      std::vector<double> v;
      for (const ScorerCallSplit& s : lane.splits) v.push_back(s.*field);
      return Median(v);
    };
    row.median_split.client_encode = part(&ScorerCallSplit::client_encode);
    row.median_split.client_decode = part(&ScorerCallSplit::client_decode);
    row.median_split.server_queue = part(&ScorerCallSplit::server_queue);
    row.median_split.server_kinematics = part(&ScorerCallSplit::server_kinematics);
    row.median_split.server_scoring = part(&ScorerCallSplit::server_scoring);
    row.median_split.server_compute = part(&ScorerCallSplit::server_compute);
    row.plan_cost = lane.last.cost;
    row.plan_waypoints = static_cast<int>(lane.last.trajectory.size());
    rows.push_back(row);
  }
  if (same_plans != nullptr) {
    *same_plans = true;
    for (const Lane& lane : lanes)
      if (lane.last.trajectory != lanes.front().last.trajectory) *same_plans = false;
  }
  return rows;
}

}  // namespace scn::benchmarks
