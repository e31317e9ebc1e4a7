// Runs a batch of query jobs that share a key (Batcher::Executor): one engine
// call for the whole group, results split back per job.
//
// Pose jobs: poses X_WO become X_MO = X_MW * X_WO when the scene carries a
// frame, are validated per job (a bad job fails alone, the rest still run)
// and go to CollisionChecker::ScorePoses in one call.
// Robot jobs: forward kinematics per configuration, link poses
// X_ML = X_MW * X_WB * X_BL for the Panda's learned links (plus
// X_MW * X_WB * X_BH * X_HO for an attached object), one ScoreLinks call,
// then self-collision from the published capsules.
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
  ~QueryExecutor();
  void Run(std::vector<QueryJob>* jobs) const;

 private:
  void RunPoses(std::vector<QueryJob>* jobs) const;
  void RunRobot(std::vector<QueryJob>* jobs) const;
  struct Robot;
  BatchObserver observer_;
  const Robot* robot_;
};

// Samples the Panda's link clouds (built-in link model, `points_per_link`
// points each, seed 0) and encodes them as objects with `loaded`'s checker.
absl::Status AttachRobotLinks(LoadedChecker* loaded, int points_per_link);

// Link names in QueryOutput link order (learned links, then "attached").
std::vector<std::string> RobotLinkNames();

}  // namespace scn::service
