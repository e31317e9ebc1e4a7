// Runs a batch of query jobs that share a key (Batcher::Executor): one engine
// call for the whole group, results split back per job.
//
// Pose jobs: poses X_WO become X_MO = X_MW * X_WO when the scene carries a
// frame and go to CollisionChecker::ScoreValidatedPoses in one call: their
// values were validated once, per request, at the edge (DecodeQuery), so a
// bad request never reaches a batch.
// Robot jobs: each job's configurations become link poses through the
// checker's RobotCollisionChecker (with X_MB = X_MW * X_WB), the group is
// one ScoreLinks call, and each job is summarised (per-configuration
// probability, self-collision) by the same adapter.
// Trajectory jobs run alone through RobotCollisionChecker::CheckTrajectories
// (X_MB = X_MW * X_WB), which batches each wave of every rollout itself.
// When a merged engine call fails (a status or an exception), its jobs run
// again one by one: a request never fails for another's input.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/status.h"
#include "server/loaded_checker.h"
#include "server/query_job.h"

namespace scn::service {

class QueryExecutor {
 public:
  // Called once per engine call: rows, jobs merged, compute seconds.
  using BatchObserver = std::function<void(int64_t rows, int jobs, double compute_seconds)>;

  explicit QueryExecutor(BatchObserver observer = nullptr);
  void Run(std::vector<QueryJob>* jobs) const;

 private:
  void RunPoses(std::vector<QueryJob>* jobs) const;
  void RunRobot(std::vector<QueryJob>* jobs) const;
  void RunTrajectories(std::vector<QueryJob>* jobs) const;
  // After a merged engine call failed: each job that reached it (offset
  // >= 0) runs again on its own, so one request's failure stays its own.
  void RunAlone(std::vector<QueryJob>* jobs, const std::vector<int64_t>& offset) const;
  BatchObserver observer_;
};

}  // namespace scn::service
