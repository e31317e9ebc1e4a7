// RobotCollisionChecker's trajectory queries: interpolation, one forward
// kinematics per check shared by the link poses and the self-collision
// capsules, and scoring in waves of one segment per live rollout, so that a
// rollout stops costing anything once a segment of it has collided.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/engine/robot_checker.h"
#include "core/robot/kinematics.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"

namespace scn {
namespace {

using panda::kNumFrames;
using panda::kNumJoints;
using SteadyTime = std::chrono::steady_clock;

// Checks per segment beyond this are refused: it keeps sum W_r * C far from
// overflow and no planner needs a finer interpolation.
constexpr int kMaxChecksPerSegment = 10'000;
// Configurations in one engine call at most: bounds the per-thread buffers
// (a wave larger than this is scored in slices).
constexpr int64_t kMaxWaveConfigs = 1 << 16;

double Seconds(SteadyTime::time_point a, SteadyTime::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Reused per calling thread, like robot_checker.cc's: a wave's frames and
// poses are megabytes.
struct WaveScratch {
  std::vector<double> joints;  // wave configurations x 7
  std::vector<Pose> frames;    // x kNumFrames
  std::vector<float> poses;    // x links x 12
  std::vector<float> link_probabilities;
  std::vector<uint8_t> link_out_of_volume;
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
  std::vector<panda::SelfCollisionResult> self;
  std::vector<int64_t> live;     // rollouts still running
  std::vector<int64_t> start;    // first joint row of each rollout
  std::vector<int32_t> segment;  // next segment of each rollout
  std::vector<float> steps;      // sum W_r * C step probabilities
  std::vector<int64_t> step_offset;
};
WaveScratch& ThreadWaveScratch() {
  thread_local WaveScratch scratch;
  return scratch;
}

template <typename T>
void Grow(std::vector<T>* v, int64_t n) {
  if (static_cast<int64_t>(v->size()) < n) v->resize(n);
}

bool FinitePose(const Pose& X) { return X.matrix().allFinite(); }

}  // namespace

int64_t RobotCollisionChecker::NumChecks(const RobotTrajectories& t) {
  int64_t checks = 0;
  for (int64_t r = 0; r < t.num_rollouts; ++r)
    checks += static_cast<int64_t>(t.waypoint_counts[r]) * t.checks_per_segment;
  return checks;
}

absl::Status RobotCollisionChecker::ValidateTrajectories(const TrajectoryQuery& q) const {
  if (q.num_rollouts < 0) return absl::InvalidArgumentError("negative rollout count");
  if (q.num_rollouts > 0 && (q.waypoint_counts == nullptr || q.joints == nullptr))
    return absl::InvalidArgumentError("rollout waypoint counts or joints are missing");
  if (q.checks_per_segment < 1 || q.checks_per_segment > kMaxChecksPerSegment)
    return absl::InvalidArgumentError(absl::StrFormat(
        "checks_per_segment %d is not in [1, %d]", q.checks_per_segment, kMaxChecksPerSegment));
  int64_t rows = 0;
  for (int64_t r = 0; r < q.num_rollouts; ++r) {
    if (q.waypoint_counts[r] < 0)
      return absl::InvalidArgumentError(
          absl::StrFormat("rollout %d has %d waypoints", r, q.waypoint_counts[r]));
    rows += 1 + q.waypoint_counts[r];
  }
  for (int64_t i = 0; i < rows * kNumJoints; ++i)
    if (!std::isfinite(q.joints[i]))
      return absl::InvalidArgumentError(absl::StrFormat(
          "joint row %d: joint %d is NaN or infinite", i / kNumJoints, i % kNumJoints + 1));
  if (!(q.opening >= 0.0 && q.opening <= panda::kMaxOpening))
    return absl::InvalidArgumentError(absl::StrFormat(
        "finger opening %g m is outside [0, %g]", q.opening, panda::kMaxOpening));
  if (!(q.threshold >= 0.f && q.threshold <= 1.f))
    return absl::InvalidArgumentError(
        absl::StrFormat("threshold %g is not in [0, 1]", q.threshold));
  const int L = panda::kNumLearnedLinks + (q.attached ? 1 : 0);
  const int64_t max_rows = checker_->limits().max_poses_per_call;
  if (static_cast<int64_t>(q.checks_per_segment) * L > max_rows)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "one segment (%d checks x %d links) exceeds the %d link poses allowed per call",
        q.checks_per_segment, L, max_rows));
  // The frames once, rotations included: every link pose is then a product
  // of rotations and scored without a per-row check (ScoreValidatedLinks).
  float row[12];
  PoseToRow12(q.X_MB, row);
  if (!FinitePose(q.X_MB) || !ValidatePoses(row, 1, 1).ok())
    return absl::InvalidArgumentError("X_MB is not finite, or its rotation is not orthonormal");
  PoseToRow12(q.X_HO, row);
  if (q.attached && (!FinitePose(q.X_HO) || !ValidatePoses(row, 1, 1).ok()))
    return absl::InvalidArgumentError("X_HO is not finite, or its rotation is not orthonormal");
  return absl::OkStatus();
}

absl::Status RobotCollisionChecker::CheckTrajectories(const SceneEncoding& scene,
                                                      const TrajectoryQuery& q,
                                                      TrajectoryResult* result) const {
  SCN_CHECK(result != nullptr);
  SCN_RETURN_IF_ERROR(ValidateTrajectories(q));
  WaveScratch& s = ThreadWaveScratch();
  const int64_t R = q.num_rollouts;
  const int C = q.checks_per_segment;
  const int L = panda::kNumLearnedLinks + (q.attached ? 1 : 0);

  TrajectoryResult out;
  out.first_collision.assign(R, -1);
  out.cause.assign(R, static_cast<uint8_t>(CollisionCause::kNone));
  out.max_probability.assign(R, 0.f);
  Grow(&s.start, R);
  Grow(&s.segment, R);
  s.live.clear();
  s.step_offset.assign(R + 1, 0);
  for (int64_t r = 0, row = 0; r < R; ++r) {
    s.start[r] = row;
    row += 1 + q.waypoint_counts[r];
    s.segment[r] = 0;
    s.step_offset[r + 1] = s.step_offset[r] + static_cast<int64_t>(q.waypoint_counts[r]) * C;
    if (q.waypoint_counts[r] > 0) s.live.push_back(r);
  }
  if (q.return_step_probabilities) Grow(&s.steps, s.step_offset[R]);

  // One engine call scores at most this many configurations.
  const int64_t max_rows = checker_->limits().max_poses_per_call;
  const int64_t slice_rollouts =
      std::max<int64_t>(1, std::min(max_rows / (static_cast<int64_t>(C) * L), kMaxWaveConfigs / C));
  const std::vector<const ObjectEncoding*> links = LinkEncodings(RobotQuery{{}, q.X_MB, q.attached});
  RobotQuery wave;  // the wave's configurations, in the configuration query's terms
  wave.openings = &q.opening;
  wave.num_openings = 1;
  wave.X_MB = q.X_MB;
  wave.attached = q.attached;
  wave.X_HO = q.X_HO;

  while (!s.live.empty()) {
    // Rollouts collided or finished in this wave drop out of the next.
    size_t kept = 0;
    for (size_t first = 0; first < s.live.size(); first += slice_rollouts) {
      const size_t last = std::min(s.live.size(), first + static_cast<size_t>(slice_rollouts));
      const int64_t n = static_cast<int64_t>(last - first) * C;
      const SteadyTime::time_point t0 = SteadyTime::now();
      Grow(&s.joints, n * kNumJoints);
      Grow(&s.frames, n * kNumFrames);
      Grow(&s.poses, n * L * 12);
      Grow(&s.link_probabilities, n * L);
      Grow(&s.link_out_of_volume, n * L);
      Grow(&s.probabilities, n);
      Grow(&s.out_of_volume, n);
      Grow(&s.self, n);
      // Interpolate in double from the float32 rows: a = waypoint k - 1,
      // b = waypoint k, checks at t = s / C for s = 1..C. (Kinematics stay
      // on this thread: spreading a wave of a few thousand checks over the
      // shared pool, between the checker's own parallel calls, was ten
      // times slower here.)
      double* c = s.joints.data();
      for (size_t i = first; i < last; ++i) {
        const int64_t r = s.live[i];
        const float* a = q.joints + (s.start[r] + s.segment[r]) * kNumJoints;
        const float* b = a + kNumJoints;
        for (int k = 1; k <= C; ++k, c += kNumJoints) TrajectoryCheck(a, b, k, C, c);
      }
      wave.joints = s.joints.data();
      wave.num_configs = n;
      panda::ForwardKinematicsBatch(s.joints.data(), n, q.opening, s.frames.data());
      LinkPosesFromFrames(wave, s.frames.data(), n, s.poses.data());
      if (q.self_collision) {
        self_collision_->CheckBatch(s.joints.data(), s.frames.data(), n, 0.0, s.self.data());
      } else {
        for (int64_t m = 0; m < n; ++m) {
          s.self[m] = panda::SelfCollisionResult();
          s.self[m].within_limits = panda::WithinLimits(s.joints.data() + m * kNumJoints);
        }
      }
      const SteadyTime::time_point t1 = SteadyTime::now();
      SCN_RETURN_IF_ERROR(checker_->ScoreValidatedLinks(scene, links.data(), L, s.poses.data(), n,
                                               s.link_probabilities.data(),
                                               s.link_out_of_volume.data()));
      ReduceLinks(n, L, s.link_probabilities.data(), s.link_out_of_volume.data(),
                  s.probabilities.data(), s.out_of_volume.data());
      const SteadyTime::time_point t2 = SteadyTime::now();
      out.kinematics_seconds += Seconds(t0, t1);
      out.scoring_seconds += Seconds(t1, t2);
      out.checks_scored += n;

      // Each rollout's checks in order; the first colliding one ends it.
      for (size_t i = first; i < last; ++i) {
        const int64_t r = s.live[i];
        const int64_t base = static_cast<int64_t>(i - first) * C;
        const int32_t first_check = s.segment[r] * C;
        CollisionCause cause = CollisionCause::kNone;
        int k = 0;
        for (; k < C; ++k) {
          const float p = s.probabilities[base + k];
          const panda::SelfCollisionResult& self = s.self[base + k];
          if (q.return_step_probabilities) s.steps[s.step_offset[r] + first_check + k] = p;
          if (p > q.threshold)
            cause = CollisionCause::kScene;
          else if (self.in_collision)
            cause = CollisionCause::kSelf;
          else if (!self.within_limits)
            cause = CollisionCause::kLimits;
          if (cause != CollisionCause::kNone) break;
          out.max_probability[r] = std::max(out.max_probability[r], p);
        }
        if (cause != CollisionCause::kNone) {
          out.first_collision[r] = first_check + k;
          out.cause[r] = static_cast<uint8_t>(cause);
        } else if (++s.segment[r] < q.waypoint_counts[r]) {
          s.live[kept++] = r;  // kept <= i: compaction in place is safe
        }
      }
    }
    s.live.resize(kept);
  }

  if (q.return_step_probabilities) {
    for (int64_t r = 0; r < R; ++r) {
      const int64_t n = out.first_collision[r] >= 0 ? out.first_collision[r] + 1
                                                    : s.step_offset[r + 1] - s.step_offset[r];
      out.step_probabilities.insert(out.step_probabilities.end(),
                                    s.steps.begin() + s.step_offset[r],
                                    s.steps.begin() + s.step_offset[r] + n);
    }
  }
  *result = std::move(out);
  return absl::OkStatus();
}

}  // namespace scn
