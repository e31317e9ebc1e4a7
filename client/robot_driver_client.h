// The RobotDriver interface (client/robot_driver.h, where the frames,
// units and errors are written) over gRPC: a client of the scn.robot.v1
// RobotDriver service that any Franka driver speaks. The simulation-only
// SimControl service of scn_sim_driver has its own client
// (client/sim_control_client.h). No proto or gRPC types in this header.
//
// Every call has a deadline: options.deadline, or for ExecuteTrajectory
// options.motion_deadline (DEADLINE_EXCEEDED when it passes). Thread-safety:
// a client may be shared by threads (Stop from one while another executes).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/robot_driver.h"

namespace scn::client {

struct RobotDriverClientOptions {
  std::string target = "localhost:50061";
  std::chrono::milliseconds deadline{10000};          // unary calls
  std::chrono::milliseconds motion_deadline{600000};  // one ExecuteTrajectory
  std::chrono::milliseconds connect_timeout{20000};
};

class RobotDriverClient : public RobotDriver {
 public:
  // Waits up to options.connect_timeout for the channel to connect
  // (UNAVAILABLE after it); InvalidArgument for an empty target.
  static absl::StatusOr<std::unique_ptr<RobotDriverClient>> Connect(
      const RobotDriverClientOptions& options);
  ~RobotDriverClient() override;

  // grpc.health.v1 for "scn.robot.v1.RobotDriver": OK when serving.
  absl::Status CheckHealth();

  absl::StatusOr<RobotInfo> GetRobotInfo() override;
  absl::StatusOr<RobotJointState> GetJointState() override;
  absl::Status StreamJointState(
      double rate_hz, std::chrono::milliseconds duration,
      const std::function<bool(const RobotJointState&)>& on_state) override;
  absl::StatusOr<TrajectoryResult> ExecuteTrajectory(
      const std::vector<RobotWaypoint>& waypoints, double velocity_scale,
      const std::function<void(const RobotJointState&)>& on_progress) override;
  absl::StatusOr<RobotJointState> Stop() override;
  absl::StatusOr<GripperOutcome> GripperMove(double width, double speed) override;
  absl::StatusOr<GripperOutcome> GripperGrasp(const GripperGraspRequest& request) override;
  absl::StatusOr<RobotCameraInfo> GetCameraInfo(const std::string& camera) override;
  absl::StatusOr<DepthFrame> CaptureDepth(const DepthCaptureRequest& request) override;

 private:
  struct Impl;
  explicit RobotDriverClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn::client
