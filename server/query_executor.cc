#include "server/query_executor.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_format.h"
#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"
#include "core/robot/self_collision.h"

namespace scn::service {
namespace {

using panda::kNumFrames;
using panda::kNumLearnedLinks;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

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
  std::vector<Pose> frames;
  std::vector<double> openings;
  std::vector<panda::SelfCollisionResult> self;
};
Buffers& ThreadBuffers() {
  thread_local Buffers buffers;
  return buffers;
}

}  // namespace

struct QueryExecutor::Robot {
  panda::SelfCollisionChecker self_collision;
};

QueryExecutor::QueryExecutor(BatchObserver observer)
    : observer_(std::move(observer)), robot_(new Robot()) {}

QueryExecutor::~QueryExecutor() { delete robot_; }

void QueryExecutor::Run(std::vector<QueryJob>* jobs) const {
  if (jobs->empty()) return;
  if (jobs->front().robot)
    RunRobot(jobs);
  else
    RunPoses(jobs);
}

void QueryExecutor::RunPoses(std::vector<QueryJob>* jobs) const {
  Buffers& buf = ThreadBuffers();
  const CacheEntry& scene = *jobs->front().scene;
  const CacheEntry& object = *jobs->front().object;
  const CollisionChecker& checker = *jobs->front().checker->checker;
  const int64_t max_rows = checker.limits().max_poses_per_call;

  // Gather (converting into M) and validate job by job.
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
    const float* poses_M = src;
    if (!direct) {
      float* dst = buf.poses.data() + 12 * rows;
      if (scene.has_frame) {
        // Rows with NaN are caught by the validation below; composing them
        // is harmless.
        for (int64_t i = 0; i < n; ++i) ComposeRow(scene.X_MW, src + 12 * i, dst + 12 * i);
      } else if (n > 0) {
        std::memcpy(dst, src, sizeof(float) * 12 * n);
      }
      poses_M = dst;
    }
    absl::Status st = ValidatePoses(poses_M, n, max_rows);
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
    st = checker.ScorePoses(*scene.scene, *object.object, poses, rows, buf.probabilities.data(),
                            buf.out_of_volume.data());
  const Clock::time_point t1 = Clock::now();
  if (observer_) observer_(rows, live, Seconds(t0, t1));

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
    out.queue_seconds = Seconds(job.enqueued, t0);
    out.compute_seconds = Seconds(t0, t1);
    out.batch_rows = rows;
    out.batch_requests = live;
    job.Complete(absl::OkStatus(), std::move(out));
  }
}

void QueryExecutor::RunRobot(std::vector<QueryJob>* jobs) const {
  Buffers& buf = ThreadBuffers();
  const LoadedChecker& loaded = *jobs->front().checker;
  const CacheEntry& scene = *jobs->front().scene;
  const CollisionChecker& checker = *loaded.checker;
  const bool attached = jobs->front().object != nullptr;
  const int L = kNumLearnedLinks + (attached ? 1 : 0);

  std::vector<const ObjectEncoding*> links;
  for (const auto& e : loaded.robot_links) links.push_back(e.get());
  if (attached) links.push_back(jobs->front().object->object.get());

  // Validate and lay out every job's link poses, configuration-major.
  std::vector<int64_t> offset(jobs->size(), -1);
  int64_t configs = 0;
  int64_t total = 0;
  for (const QueryJob& job : *jobs) total += job.robot_input.num_configs;
  if (static_cast<int64_t>(buf.poses.size()) < 12 * L * total) buf.poses.resize(12 * L * total);
  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    const RobotInput& in = job.robot_input;
    const int64_t Q = in.num_configs;
    absl::Status st = absl::OkStatus();
    for (int64_t i = 0; i < Q * panda::kNumJoints && st.ok(); ++i)
      if (!std::isfinite(in.joints[i]))
        st = absl::InvalidArgumentError(
            absl::StrFormat("configuration %d: joint %d is NaN or infinite", i / panda::kNumJoints,
                            i % panda::kNumJoints + 1));
    buf.openings.assign(Q, panda::kMaxOpening);
    for (int64_t i = 0; i < Q && st.ok(); ++i) {
      if (in.num_openings == 0) break;
      const double w = in.openings[in.num_openings == 1 ? 0 : i];
      if (!(w >= 0.0 && w <= panda::kMaxOpening))
        st = absl::InvalidArgumentError(absl::StrFormat(
            "configuration %d: finger opening %g m is outside [0, %g]", i, w, panda::kMaxOpening));
      buf.openings[i] = w;
    }
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    if (static_cast<int64_t>(buf.frames.size()) < Q * kNumFrames) buf.frames.resize(Q * kNumFrames);
    panda::ForwardKinematicsBatch(in.joints, buf.openings.data(), Q, buf.frames.data());
    const Pose X_MB = scene.X_MW * in.X_WB;
    float* dst = buf.poses.data() + 12 * L * configs;
    for (int64_t q = 0; q < Q; ++q) {
      const Pose* X_BF = buf.frames.data() + q * kNumFrames;
      for (int l = 0; l < kNumLearnedLinks; ++l) {
        const int f = panda::LinkFrameIndex(panda::kLearnedLinks[l]);
        PoseToRow12(X_MB * X_BF[f], dst + 12 * (q * L + l));
      }
      if (attached) {
        const Pose& X_BH = X_BF[static_cast<int>(panda::Frame::kHand)];
        PoseToRow12(X_MB * X_BH * in.X_HO, dst + 12 * (q * L + kNumLearnedLinks));
      }
    }
    offset[j] = configs;
    configs += Q;
  }
  int live = 0;
  for (int64_t o : offset) live += o >= 0;
  if (live == 0) return;

  const int64_t rows = configs * L;
  if (static_cast<int64_t>(buf.probabilities.size()) < rows) {
    buf.probabilities.resize(rows);
    buf.out_of_volume.resize(rows);
  }
  const Clock::time_point t0 = Clock::now();
  absl::Status st = absl::OkStatus();
  if (configs > 0)
    st = checker.ScoreLinks(*scene.scene, links.data(), L, buf.poses.data(), configs,
                            buf.probabilities.data(), buf.out_of_volume.data());
  const Clock::time_point t_links = Clock::now();

  for (size_t j = 0; j < jobs->size(); ++j) {
    QueryJob& job = (*jobs)[j];
    if (offset[j] < 0) continue;
    if (!st.ok()) {
      job.Complete(st, {});
      continue;
    }
    const RobotInput& in = job.robot_input;
    const int64_t Q = in.num_configs;
    QueryOutput out;
    out.probabilities.assign(Q, 0.f);
    out.out_of_volume.assign(Q, 1);
    out.self_collision.assign(Q, 0);
    out.within_limits.assign(Q, 1);
    for (int64_t q = 0; q < Q; ++q) {
      const int64_t base = (offset[j] + q) * L;
      float p = 0.f;
      bool any_in = false;
      for (int l = 0; l < L; ++l) {
        if (buf.out_of_volume[base + l]) continue;
        any_in = true;
        p = std::max(p, buf.probabilities[base + l]);
      }
      out.probabilities[q] = p;
      out.out_of_volume[q] = any_in ? 0 : 1;
    }
    if (in.return_links) {
      out.num_links = L;
      const int64_t base = offset[j] * L;
      out.link_probabilities.assign(buf.probabilities.begin() + base,
                                    buf.probabilities.begin() + base + Q * L);
      out.link_out_of_volume.assign(buf.out_of_volume.begin() + base,
                                    buf.out_of_volume.begin() + base + Q * L);
    }
    if (in.self_collision) {
      if (static_cast<int64_t>(buf.self.size()) < Q) buf.self.resize(Q);
      robot_->self_collision.CheckBatch(in.joints, Q, 0.0, buf.self.data());
      for (int64_t q = 0; q < Q; ++q) {
        out.self_collision[q] = buf.self[q].in_collision ? 1 : 0;
        out.within_limits[q] = buf.self[q].within_limits ? 1 : 0;
      }
    } else {
      for (int64_t q = 0; q < Q; ++q)
        out.within_limits[q] = panda::WithinLimits(in.joints + q * panda::kNumJoints) ? 1 : 0;
    }
    out.queue_seconds = Seconds(job.enqueued, t0);
    out.compute_seconds = Seconds(t0, Clock::now());
    out.batch_rows = rows;
    out.batch_requests = live;
    job.Complete(absl::OkStatus(), std::move(out));
  }
  if (observer_) observer_(rows, live, Seconds(t0, t_links));
}

absl::Status AttachRobotLinks(LoadedChecker* loaded, int points_per_link) {
  auto clouds = panda::SampleLinkPointClouds(panda::LinkCollisionModel::BuiltIn(), points_per_link,
                                             /*seed=*/0);
  if (!clouds.ok()) return clouds.status();
  loaded->robot_links.clear();
  for (const panda::LinkPointCloud& c : *clouds) {
    auto enc = loaded->checker->EncodeObject(c.points_L.data(), c.points_L.rows());
    if (!enc.ok())
      return absl::Status(enc.status().code(),
                          absl::StrFormat("encoding robot link %s: %s", panda::LinkName(c.link),
                                          enc.status().message()));
    loaded->robot_links.push_back(*std::move(enc));
  }
  loaded->robot_points_per_link = points_per_link;
  return absl::OkStatus();
}

std::vector<std::string> RobotLinkNames() {
  std::vector<std::string> names;
  for (panda::Link l : panda::kLearnedLinks) names.push_back(panda::LinkName(l));
  names.push_back("attached");
  return names;
}

}  // namespace scn::service
