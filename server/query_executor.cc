#include "server/query_executor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <string>

#include "core/common/stopwatch.h"
#include "core/engine/robot_checker.h"

namespace scn::service {
namespace {

// out = X_AB * X_BC for a pose row (12 floats), in double.
void ComposeRow(const Pose& X_AB, const float* X_BC, float* out) {
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = X_BC[3 * r + c];
  const Vec3 t(X_BC[9], X_BC[10], X_BC[11]);
  const Mat3 R_out = X_AB.linear() * R;
  const Vec3 t_out = X_AB.linear() * t + X_AB.translation();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[3 * r + c] = static_cast<float>(R_out(r, c));
  for (int k = 0; k < 3; ++k) out[9 + k] = static_cast<float>(t_out[k]);
}

// Reused per worker thread: large fresh allocations are slow here.
struct Buffers {
  std::vector<float> poses;
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
};
Buffers& ThreadBuffers() {
  thread_local Buffers buffers;
  return buffers;
}

// One engine call, exceptions turned into a status so that the caller can
// still isolate the jobs that were merged into it.
template <typename F>
absl::Status EngineCall(F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("query failed: ") + e.what());
  } catch (...) {
    return absl::InternalError("query failed with an unknown exception");
  }
}

}  // namespace

QueryExecutor::QueryExecutor(BatchObserver observer) : observer_(std::move(observer)) {}

void QueryExecutor::Run(std::vector<QueryJob>* jobs) const {
  if (jobs->empty()) return;
  if (jobs->front().trajectory)
    RunTrajectories(jobs);
  else if (jobs->front().robot)
    RunRobot(jobs);
  else
    RunPoses(jobs);
}

void QueryExecutor::RunTrajectories(std::vector<QueryJob>* jobs) const {
  // Never merged (unique keys), but run each job of a group on its own all
  // the same: a trajectory query is already one engine pass per wave.
  for (QueryJob& job : *jobs) {
    const RobotCollisionChecker& robot = *job.checker->robot;
    const CacheEntry& scene = *job.scene;
    TrajectoryQuery q;
    static_cast<RobotTrajectories&>(q) = job.trajectory_input.rollouts;
    q.X_MB = scene.X_MW * job.trajectory_input.X_WB;
    q.attached = job.object ? job.object->object.get() : nullptr;
    QueryOutput out;
    const Clock::time_point t0 = Clock::now();
    absl::Status st =
        EngineCall([&] { return robot.CheckTrajectories(*scene.scene, q, &out.trajectory); });
    const Clock::time_point t1 = Clock::now();
    const int links = robot.NumLinks(RobotQuery{{}, q.X_MB, q.attached});
    const int64_t rows = out.trajectory.checks_scored * links;
    if (observer_) observer_(rows, 1, SecondsBetween(t0, t1));
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    out.queue_seconds = SecondsBetween(job.enqueued, t0);
    out.compute_seconds = SecondsBetween(t0, t1);
    out.kinematics_seconds = out.trajectory.kinematics_seconds;
    out.scoring_seconds = out.trajectory.scoring_seconds;
    out.batch_rows = rows;
    out.batch_requests = 1;
    job.Complete(absl::OkStatus(), std::move(out));
  }
}

void QueryExecutor::RunPoses(std::vector<QueryJob>* jobs) const {
  Buffers& buf = ThreadBuffers();
  const CacheEntry& scene = *jobs->front().scene;
  const CacheEntry& object = *jobs->front().object;
  const CollisionChecker& checker = *jobs->front().checker->checker;
  const int64_t max_rows = checker.limits().max_poses_per_call;

  // Gather (converting into M) job by job. The pose values were validated
  // at the edge (DecodeQuery); only each job's count against the engine's
  // limit is checked here, so an oversized job fails alone.
  std::vector<int64_t> offset(jobs->size(), -1);
  int64_t rows = 0;
  const bool direct = jobs->size() == 1 && !scene.has_frame;
  if (!direct) {
    int64_t total = 0;
    for (const QueryJob& job : *jobs) total += job.poses.n;
    if (static_cast<int64_t>(buf.poses.size()) < 12 * total) buf.poses.resize(12 * total);
  }
  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    const float* src = job.poses.poses_W;
    const int64_t n = job.poses.n;
    if (!direct) {
      float* dst = buf.poses.data() + 12 * rows;
      if (scene.has_frame) {
        for (int64_t i = 0; i < n; ++i) ComposeRow(scene.X_MW, src + 12 * i, dst + 12 * i);
      } else if (n > 0) {
        std::memcpy(dst, src, sizeof(float) * 12 * n);
      }
    }
    absl::Status st = ValidatePoseCount(src, n, max_rows);
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    offset[j] = rows;
    rows += n;
  }
  int live = 0;
  for (int64_t o : offset) live += o >= 0;
  if (live == 0) return;
  if (static_cast<int64_t>(buf.probabilities.size()) < rows) {
    buf.probabilities.resize(rows);
    buf.out_of_volume.resize(rows);
  }
  // Valid jobs were gathered back to back (a failed job's rows are
  // overwritten by the next one), so the buffer is contiguous.
  const float* poses = direct ? jobs->front().poses.poses_W : buf.poses.data();
  const Clock::time_point t0 = Clock::now();
  absl::Status st = absl::OkStatus();
  if (rows > 0)
    st = EngineCall([&] {
      return checker.ScoreValidatedPoses(*scene.scene, *object.object, poses, rows,
                                         buf.probabilities.data(), buf.out_of_volume.data());
    });
  const Clock::time_point t1 = Clock::now();
  if (observer_) observer_(rows, live, SecondsBetween(t0, t1));
  if (!st.ok() && live > 1) return RunAlone(jobs, offset);

  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    if (offset[j] < 0) continue;
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    QueryOutput out;
    const int64_t o = offset[j], n = job.poses.n;
    out.probabilities.assign(buf.probabilities.begin() + o, buf.probabilities.begin() + o + n);
    out.out_of_volume.assign(buf.out_of_volume.begin() + o, buf.out_of_volume.begin() + o + n);
    out.queue_seconds = SecondsBetween(job.enqueued, t0);
    out.compute_seconds = SecondsBetween(t0, t1);
    out.batch_rows = rows;
    out.batch_requests = live;
    job.Complete(absl::OkStatus(), std::move(out));
  }
}

void QueryExecutor::RunRobot(std::vector<QueryJob>* jobs) const {
  Buffers& buf = ThreadBuffers();
  const RobotCollisionChecker& robot = *jobs->front().checker->robot;
  const CacheEntry& scene = *jobs->front().scene;
  const ObjectEncoding* attached =
      jobs->front().object ? jobs->front().object->object.get() : nullptr;

  // Validate and lay out every job's link poses, configuration-major, so
  // the whole group is one ScoreLinks call.
  std::vector<RobotQuery> queries(jobs->size());
  std::vector<int64_t> offset(jobs->size(), -1);
  int64_t configs = 0, total = 0;
  for (const QueryJob& job : *jobs) total += job.robot_input.configs.num_configs;
  RobotQuery probe;
  probe.attached = attached;
  const int L = robot.NumLinks(probe);
  const Clock::time_point t_fk = Clock::now();
  if (static_cast<int64_t>(buf.poses.size()) < 12 * L * total) buf.poses.resize(12 * L * total);
  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    const RobotInput& in = job.robot_input;
    RobotQuery& q = queries[j];
    q = RobotQuery{in.configs, scene.X_MW * in.X_WB, attached};
    absl::Status st = robot.ValidateQuery(q);
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    robot.LinkPoses(q, buf.poses.data() + 12 * L * configs);
    offset[j] = configs;
    configs += q.num_configs;
  }
  int live = 0;
  for (int64_t o : offset) live += o >= 0;
  if (live == 0) return;

  const int64_t rows = configs * L;
  if (static_cast<int64_t>(buf.probabilities.size()) < rows) {
    buf.probabilities.resize(rows);
    buf.out_of_volume.resize(rows);
  }
  const std::vector<const ObjectEncoding*> links = robot.LinkEncodings(probe);
  const Clock::time_point t0 = Clock::now();
  absl::Status st = absl::OkStatus();
  if (configs > 0)
    st = EngineCall([&] {
      return robot.checker().ScoreLinks(*scene.scene, links.data(), L, buf.poses.data(), configs,
                                        buf.probabilities.data(), buf.out_of_volume.data());
    });
  const Clock::time_point t_links = Clock::now();
  // The call is recorded before any job is answered: a client that reads
  // the metrics after its answer finds its batch in them.
  if (observer_) observer_(rows, live, SecondsBetween(t0, t_links));
  if (!st.ok() && live > 1) return RunAlone(jobs, offset);

  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    if (offset[j] < 0) continue;
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    QueryOutput out;  // a RobotResult: summarised in place
    const Clock::time_point t_summary = Clock::now();
    robot.Summarize(queries[j], buf.probabilities.data() + offset[j] * L,
                    buf.out_of_volume.data() + offset[j] * L, &out);
    // Kinematics: the group's link poses, and this job's self-collision.
    out.kinematics_seconds = SecondsBetween(t_fk, t0) + SecondsBetween(t_summary, Clock::now());
    out.scoring_seconds = SecondsBetween(t0, t_links);
    out.queue_seconds = SecondsBetween(job.enqueued, t_fk);  // not its link poses
    out.compute_seconds = SecondsBetween(t0, Clock::now());
    out.batch_rows = rows;
    out.batch_requests = live;
    job.Complete(absl::OkStatus(), std::move(out));
  }
}

void QueryExecutor::RunAlone(std::vector<QueryJob>* jobs, const std::vector<int64_t>& offset) const {
  for (size_t j = 0; j < jobs->size(); ++j) {
    if (offset[j] < 0) continue;
    std::vector<QueryJob> one;
    one.push_back(std::move((*jobs)[j]));
    (*jobs)[j].done = nullptr;  // answered by the run below
    Run(&one);
    // A job the run left unanswered (it threw) fails alone.
    if (one.front().done) one.front().Complete(absl::InternalError("the query failed"), {});
  }
}

}  // namespace scn::service
