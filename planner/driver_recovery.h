// What the planner does when its robot driver goes away mid-episode (a
// crash, a controller restart): it waits a bounded time for the driver to
// answer again, re-reads the robot's facts and joint state, and goes on only
// if the arm is where it last was. A restarted controller has lost the
// motion it was running and may have lost the arm's state with it (the
// simulated driver restarts at its initial configuration and scene), so
// anything else ends the episode with an error saying so: planning on from
// a world that changed under the planner is not safe.
//
// TrackedDriver remembers the last joint state any driver answer carried,
// which is where the arm last was as far as the planner knows, and notices a
// driver that restarted between two calls (no call failed): the robot's
// clock (the joint state's stamp) went back. That answer becomes an
// Unavailable error, so the recovery above runs for it too.
#pragma once

#include <chrono>
#include <mutex>
#include <optional>

#include "absl/status/status.h"
#include "client/robot_driver.h"

namespace scn::planner {

// Forwards every call to `driver` (not owned) unchanged; thread-safe as the
// driver it wraps.
class TrackedDriver final : public client::RobotDriver {
 public:
  explicit TrackedDriver(client::RobotDriver* driver) : driver_(driver) {}

  std::optional<client::RobotJointState> last_state() const;
  // After a recovery: `state`, from the driver as it is now, is where the
  // arm is (the clock check starts again from its stamp).
  void Rebase(const client::RobotJointState& state);
  client::RobotDriver* inner() const { return driver_; }

  absl::StatusOr<client::RobotInfo> GetRobotInfo() override { return driver_->GetRobotInfo(); }
  absl::StatusOr<client::RobotJointState> GetJointState() override;
  absl::Status StreamJointState(
      double rate_hz, std::chrono::milliseconds duration,
      const std::function<bool(const client::RobotJointState&)>& on_state) override;
  absl::StatusOr<client::TrajectoryResult> ExecuteTrajectory(
      const std::vector<client::RobotWaypoint>& waypoints, double velocity_scale,
      const std::function<void(const client::RobotJointState&)>& on_progress) override;
  absl::StatusOr<client::RobotJointState> Stop() override;
  absl::StatusOr<client::GripperOutcome> GripperMove(double width, double speed) override {
    return driver_->GripperMove(width, speed);
  }
  absl::StatusOr<client::GripperOutcome> GripperGrasp(
      const client::GripperGraspRequest& request) override {
    return driver_->GripperGrasp(request);
  }
  absl::StatusOr<client::RobotCameraInfo> GetCameraInfo(const std::string& camera) override {
    return driver_->GetCameraInfo(camera);
  }
  absl::StatusOr<client::DepthFrame> CaptureDepth(
      const client::DepthCaptureRequest& request) override;

 private:
  // Unavailable when `state` is stamped before the last one: a restart.
  absl::Status Remember(const client::RobotJointState& state);

  client::RobotDriver* driver_;
  mutable std::mutex mu_;
  std::optional<client::RobotJointState> last_;
};

struct DriverRecoveryOptions {
  // How long the driver may take to answer again (0: no recovery; a lost
  // driver ends the episode with the call's error).
  std::chrono::milliseconds wait{10000};
  std::chrono::milliseconds poll{100};
  // How far (per joint) the arm may be from where it was to go on.
  double max_joint_offset_rad = 0.01;
};

// A status that means the driver itself went away (UNAVAILABLE: no
// connection; CANCELLED: the driver shut down under a running call), as
// opposed to a refused request or a planner error.
bool IsDriverLost(const absl::Status& status);

// Polls GetRobotInfo of `driver` (the driver itself, not a TrackedDriver)
// every options.poll until it answers (DeadlineExceeded, with the last
// error, after options.wait), then reads the joint state and compares it
// with `last` (none known: FailedPrecondition). The state now when every
// joint is within max_joint_offset_rad; FailedPrecondition naming the joint
// furthest off otherwise. `waited_s` receives the time until the driver
// answered.
absl::StatusOr<client::RobotJointState> RecoverDriver(
    client::RobotDriver* driver, const std::optional<client::RobotJointState>& last,
    const DriverRecoveryOptions& options, double* waited_s);

}  // namespace scn::planner
