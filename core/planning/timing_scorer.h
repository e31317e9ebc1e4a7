// A ConfigurationScorer that forwards every call unchanged to another and
// keeps, per method, how many calls it made and the wall time they took:
// the share of a planner's time spent waiting on its collision checker
// (uploads and encodings, pose, configuration and trajectory queries), the
// rest being the planner's own work (perception, grasp sampling, IK, MPPI's
// sampling). The inner scorer must outlive it. Wrapped around the scorer that
// talks to the checker (innermost), so that decorators which the policy
// finds by type (a RecordingScorer) stay outermost.
//
// Thread safety: as the inner scorer's; the totals are atomic, so
// concurrent Score* calls are counted exactly (their times overlap).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "core/planning/forwarding_scorer.h"

namespace scn::planning {

enum class ScorerCall { kSetScene, kAddObject, kReleaseObject, kPoses, kConfigurations, kTrajectories };
inline constexpr int kNumScorerCalls = 6;
// "set_scene", "add_object", "release_object", "poses", "configurations",
// "trajectories": the keys of reports.
const char* ScorerCallName(ScorerCall call);

struct ScorerCallTotals {
  int64_t calls = 0;
  double seconds = 0;
  int64_t items = 0;  // points uploaded, poses, configurations or rollouts
};

class TimingScorer : public ForwardingScorer {
 public:
  explicit TimingScorer(ConfigurationScorer* inner) : ForwardingScorer(inner) {}

  ScorerCallTotals totals(ScorerCall call) const;
  double total_seconds() const;

  absl::Status SetScene(const float* cloud_B, int64_t n) override;
  absl::StatusOr<ObjectHandle> AddObject(const float* cloud_O, int64_t n) override;
  absl::Status ReleaseObject(const ObjectHandle& object) override;
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override;
  absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                 TrajectoryResult* result) const override;
  absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                float* probabilities, uint8_t* out_of_volume) const override;

 private:
  struct Totals {
    std::atomic<int64_t> calls{0};
    std::atomic<int64_t> nanoseconds{0};
    std::atomic<int64_t> items{0};
  };
  void Add(ScorerCall call, int64_t nanoseconds, int64_t items) const;
  // fn()'s result, its wall time added to `call` with `items`.
  template <typename Fn>
  auto Timed(ScorerCall call, int64_t items, const Fn& fn) const;

  mutable std::array<Totals, kNumScorerCalls> totals_;
};

}  // namespace scn::planning
