#include "core/planning/timing_scorer.h"

#include <chrono>
#include <utility>

namespace scn::planning {
namespace {

using Clock = std::chrono::steady_clock;

int64_t NanosecondsSince(Clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
}

}  // namespace

const char* ScorerCallName(ScorerCall call) {
  switch (call) {
    case ScorerCall::kSetScene: return "set_scene";
    case ScorerCall::kAddObject: return "add_object";
    case ScorerCall::kReleaseObject: return "release_object";
    case ScorerCall::kPoses: return "poses";
    case ScorerCall::kConfigurations: return "configurations";
    case ScorerCall::kTrajectories: return "trajectories";
  }
  return "unknown";
}

template <typename Fn>
auto TimingScorer::Timed(ScorerCall call, int64_t items, const Fn& fn) const {
  const Clock::time_point t0 = Clock::now();
  auto result = fn();
  Add(call, NanosecondsSince(t0), items);
  return result;
}

void TimingScorer::Add(ScorerCall call, int64_t nanoseconds, int64_t items) const {
  Totals& t = totals_[static_cast<int>(call)];
  t.calls.fetch_add(1, std::memory_order_relaxed);
  t.nanoseconds.fetch_add(nanoseconds, std::memory_order_relaxed);
  t.items.fetch_add(items, std::memory_order_relaxed);
}

ScorerCallTotals TimingScorer::totals(ScorerCall call) const {
  const Totals& t = totals_[static_cast<int>(call)];
  ScorerCallTotals out;
  out.calls = t.calls.load(std::memory_order_relaxed);
  out.seconds = 1e-9 * static_cast<double>(t.nanoseconds.load(std::memory_order_relaxed));
  out.items = t.items.load(std::memory_order_relaxed);
  return out;
}

double TimingScorer::total_seconds() const {
  double s = 0;
  for (int c = 0; c < kNumScorerCalls; ++c) s += totals(static_cast<ScorerCall>(c)).seconds;
  return s;
}

absl::Status TimingScorer::SetScene(const float* cloud_B, int64_t n) {
  return Timed(ScorerCall::kSetScene, n, [&] { return inner()->SetScene(cloud_B, n); });
}

absl::StatusOr<ObjectHandle> TimingScorer::AddObject(const float* cloud_O, int64_t n) {
  return Timed(ScorerCall::kAddObject, n, [&] { return inner()->AddObject(cloud_O, n); });
}

absl::Status TimingScorer::ReleaseObject(const ObjectHandle& object) {
  return Timed(ScorerCall::kReleaseObject, 0, [&] { return inner()->ReleaseObject(object); });
}

absl::Status TimingScorer::ScoreConfigurations(const ConfigurationQuery& query,
                                               RobotResult* result) const {
  return Timed(ScorerCall::kConfigurations, query.num_configs,
               [&] { return inner()->ScoreConfigurations(query, result); });
}

absl::Status TimingScorer::ScoreTrajectories(const TrajectoryScoringQuery& query,
                                             TrajectoryResult* result) const {
  return Timed(ScorerCall::kTrajectories, query.num_rollouts,
               [&] { return inner()->ScoreTrajectories(query, result); });
}

absl::Status TimingScorer::ScoreObjectPoses(const ObjectHandle& object, const float* poses_B,
                                            int64_t n, float* probabilities,
                                            uint8_t* out_of_volume) const {
  return Timed(ScorerCall::kPoses, n, [&] {
    return inner()->ScoreObjectPoses(object, poses_B, n, probabilities, out_of_volume);
  });
}

}  // namespace scn::planning
