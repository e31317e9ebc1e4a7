#include "planner/driver_recovery.h"

#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace scn::planner {

std::optional<client::RobotJointState> TrackedDriver::last_state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_;
}

void TrackedDriver::Rebase(const client::RobotJointState& state) {
  std::lock_guard<std::mutex> lock(mu_);
  last_ = state;
}

absl::Status TrackedDriver::Remember(const client::RobotJointState& state) {
  std::lock_guard<std::mutex> lock(mu_);
  if (last_ && state.stamp_s < last_->stamp_s) {
    return absl::UnavailableError(absl::StrFormat(
        "the robot driver restarted: its clock went back from %.3f s to %.3f s",
        last_->stamp_s, state.stamp_s));
  }
  last_ = state;
  return absl::OkStatus();
}

absl::StatusOr<client::RobotJointState> TrackedDriver::GetJointState() {
  absl::StatusOr<client::RobotJointState> s = driver_->GetJointState();
  if (!s.ok()) return s;
  if (absl::Status r = Remember(*s); !r.ok()) return r;
  return s;
}

absl::Status TrackedDriver::StreamJointState(
    double rate_hz, std::chrono::milliseconds duration,
    const std::function<bool(const client::RobotJointState&)>& on_state) {
  absl::Status restarted;
  absl::Status s =
      driver_->StreamJointState(rate_hz, duration, [&](const client::RobotJointState& state) {
        restarted = Remember(state);
        return restarted.ok() && on_state(state);
      });
  return restarted.ok() ? s : restarted;
}

absl::StatusOr<client::TrajectoryResult> TrackedDriver::ExecuteTrajectory(
    const std::vector<client::RobotWaypoint>& waypoints, double velocity_scale,
    const std::function<void(const client::RobotJointState&)>& on_progress) {
  // A motion's progress comes from the driver that took it; only its end
  // is checked against the clock.
  absl::StatusOr<client::TrajectoryResult> r =
      driver_->ExecuteTrajectory(waypoints, velocity_scale, [&](const client::RobotJointState& s) {
        (void)Remember(s);
        if (on_progress) on_progress(s);
      });
  if (!r.ok()) return r;
  if (absl::Status m = Remember(r->final_state); !m.ok()) return m;
  return r;
}

absl::StatusOr<client::RobotJointState> TrackedDriver::Stop() {
  absl::StatusOr<client::RobotJointState> s = driver_->Stop();
  if (!s.ok()) return s;
  if (absl::Status r = Remember(*s); !r.ok()) return r;
  return s;
}

absl::StatusOr<client::DepthFrame> TrackedDriver::CaptureDepth(
    const client::DepthCaptureRequest& request) {
  absl::StatusOr<client::DepthFrame> f = driver_->CaptureDepth(request);
  if (!f.ok()) return f;
  if (absl::Status r = Remember(f->state); !r.ok()) return r;
  return f;
}

bool IsDriverLost(const absl::Status& status) {
  return status.code() == absl::StatusCode::kUnavailable ||
         status.code() == absl::StatusCode::kCancelled;
}

absl::StatusOr<client::RobotJointState> RecoverDriver(
    client::RobotDriver* driver, const std::optional<client::RobotJointState>& last,
    const DriverRecoveryOptions& options, double* waited_s) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  absl::StatusOr<client::RobotInfo> info = driver->GetRobotInfo();
  while (!info.ok() && Clock::now() - t0 < options.wait) {
    std::this_thread::sleep_for(options.poll);
    info = driver->GetRobotInfo();
  }
  *waited_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!info.ok()) {
    return absl::DeadlineExceededError(absl::StrFormat(
        "the robot driver did not answer again within %d ms: %s",
        static_cast<int>(options.wait.count()), info.status().ToString()));
  }
  absl::StatusOr<client::RobotJointState> now = driver->GetJointState();
  if (!now.ok()) return now.status();
  if (!last) {
    return absl::FailedPreconditionError(
        "the robot driver came back, but the planner never knew where the arm was");
  }
  int worst = 0;
  const panda::JointVector off = (now->q - last->q).cwiseAbs();
  off.maxCoeff(&worst);
  if (!(off[worst] <= options.max_joint_offset_rad)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "the robot driver restarted and the arm is not where it was: joint %d at %.4f rad, was "
        "%.4f rad (%.4f rad off, more than %.4f); ending the episode rather than planning on a "
        "changed world",
        worst + 1, now->q[worst], last->q[worst], off[worst], options.max_joint_offset_rad));
  }
  return *now;
}

}  // namespace scn::planner
