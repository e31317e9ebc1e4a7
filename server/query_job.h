// One query request as the batcher and executor see it: no proto, only
// pointers into memory that `keepalive` owns, the cache entries it needs
// (held, so eviction cannot pull them away mid-query) and a completion.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/engine/robot_query.h"
#include "core/geometry/types.h"
#include "server/encoding_cache.h"
#include "server/loaded_checker.h"

namespace scn::service {

using Clock = std::chrono::steady_clock;

// n poses X_WO, n x 12 row-major (see collision_checker.h).
struct PoseInput {
  const float* poses_W = nullptr;
  int64_t n = 0;
};

// Q Panda configurations as the edge decodes them (core/engine/robot_query.h),
// with the base X_WB in the client's world W. The executor completes the
// engine's RobotQuery from the cache: X_MB = X_MW * X_WB, and the attached
// encoding from QueryJob::object (X_HO applies when it is set).
struct RobotInput {
  RobotConfigurations configs;
  Pose X_WB = Pose::Identity();
};

// R rollouts as the edge decodes them (core/engine/robot_query.h,
// RobotTrajectories: the float32 joints and counts point into the request),
// with the base X_WB in W; the executor completes the engine's
// TrajectoryQuery as for RobotInput.
struct TrajectoryInput {
  RobotTrajectories rollouts;
  Pose X_WB = Pose::Identity();
};

// The scores (pose queries: n probabilities and out_of_volume flags; robot
// queries: every RobotResult field) and where the time went.
struct QueryOutput : RobotResult {
  TrajectoryResult trajectory;  // trajectory queries
  double queue_seconds = 0;
  double compute_seconds = 0;
  // Robot and trajectory queries, within compute_seconds.
  double kinematics_seconds = 0;
  double scoring_seconds = 0;
  int64_t batch_rows = 0;
  int batch_requests = 0;
};

struct QueryJob {
  using Done = std::function<void(const absl::Status&, QueryOutput&&)>;

  std::shared_ptr<const LoadedChecker> checker;
  std::shared_ptr<const CacheEntry> scene;
  // Pose queries: the posed object. Robot and trajectory queries: the
  // attached object, or null for none.
  std::shared_ptr<const CacheEntry> object;
  bool robot = false;
  bool trajectory = false;  // a trajectory query (robot is then false)
  PoseInput poses;
  RobotInput robot_input;
  TrajectoryInput trajectory_input;
  std::shared_ptr<const void> keepalive;  // owns what poses / robot_input point into

  Clock::time_point enqueued{};
  Clock::time_point deadline = Clock::time_point::max();
  std::shared_ptr<const std::atomic<bool>> cancelled;  // may be null

  // Called exactly once, on a worker thread, unless Batcher::Submit refuses
  // the job (then never).
  Done done;

  // Jobs with equal keys are merged into one engine call.
  std::string key;
  // Pose rows this job adds to an engine call.
  int64_t rows = 0;

  // Calls and clears `done`.
  void Complete(const absl::Status& status, QueryOutput&& output) {
    Done d = std::move(done);
    done = nullptr;
    if (d) d(status, std::move(output));
  }
};

}  // namespace scn::service
