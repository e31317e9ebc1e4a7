// The robot driver as a planner sees it: the calls of the RobotDriver
// service (proto/scn/robot/v1/robot_driver.proto) that any Franka driver
// speaks, real or simulated. RobotDriverClient (client/robot_driver_client.h)
// implements it over gRPC; a planner (planner::Episode) takes a RobotDriver
// and never the simulator's SimControl service (client/sim_control_client.h).
// No proto or gRPC types here.
//
// Frames and units as in the proto: W world, B base, F flange, T tool
// centre point, H hand, C camera (OpenCV: x right, y down, z forward);
// metres, radians, seconds, newtons. Joint vectors hold joints 1..7.
//
// Errors: absl::Status with the driver's code and message (INVALID_ARGUMENT
// for a bad request, which changes nothing; FAILED_PRECONDITION for a
// request the arm cannot take now, e.g. a motion is running;
// DEADLINE_EXCEEDED when the driver does not answer in time; UNAVAILABLE
// when it cannot be reached).
//
// Thread safety: a driver may be shared by threads; Stop may be called from
// one while another blocks in ExecuteTrajectory.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"
#include "core/world/camera.h"

namespace scn::client {

enum class RobotMotionStatus { kUnknown, kIdle, kMoving, kReached, kStopped, kCollided };

struct RobotJointState {
  double stamp_s = 0;  // robot time since the episode began
  int64_t wall_time_ns = 0;
  uint64_t sequence = 0;
  panda::JointVector q = panda::JointVector::Zero();
  panda::JointVector dq = panda::JointVector::Zero();
  double finger_width = 0;  // m, total
  RobotMotionStatus status = RobotMotionStatus::kUnknown;
  int waypoint_index = -1;
  bool gripper_is_grasped = false;
};

struct RobotInfo {
  std::string arm_model;
  int dof = 0;
  std::vector<std::string> joint_names, link_names;
  panda::JointVector lower = panda::JointVector::Zero(), upper = panda::JointVector::Zero();
  panda::JointVector velocity_limits = panda::JointVector::Zero();
  Pose X_FT = Pose::Identity();
  Pose X_WB = Pose::Identity();
  double control_rate_hz = 0;
  double gripper_max_width = 0, gripper_max_speed = 0, gripper_max_force = 0;
  bool simulated = false;
  std::string robot_geometry;
};

struct RobotWaypoint {
  panda::JointVector q = panda::JointVector::Zero();
  double tolerance_rad = 0.01;  // blend radius; ignored when precise
  bool precise = false;         // stop on it; the last waypoint always is
};

// A contact the simulator reported (simulation only).
struct SimContact {
  std::string type;  // "ROBOT_OBJECT", "ROBOT_TABLE", "SELF", "HELD_OBJECT", "HELD_TABLE"
  std::string link, other_link;
  int object_id = -1;
  double depth_m = 0;
  double time_s = 0;
};

struct TrajectoryResult {
  RobotMotionStatus status = RobotMotionStatus::kUnknown;  // kReached, kStopped or kCollided
  int waypoint_index = -1;
  RobotJointState final_state;
  std::vector<SimContact> contacts;  // simulation only
  int progress_messages = 0;
};

// libfranka's Gripper::grasp: the fingers close at `speed` with `force`
// until they touch; the object is held when they stop within
// [width - epsilon_inner, width + epsilon_outer].
struct GripperGraspRequest {
  double width = 0;              // m, the expected object width
  double speed = 0;              // m/s, (0, gripper_max_speed]
  double force = 0;              // N, [0, gripper_max_force]
  double epsilon_inner = 0.005;  // m, >= 0
  double epsilon_outer = 0.005;  // m, >= 0
};

struct GripperOutcome {
  bool grasped = false;
  double width = 0;
  double duration_s = 0;
  // Simulation extras.
  std::string sim_reason;
  bool released = false, placement_succeeded = false, toppled = false, fell_off_table = false;
};

struct RobotCameraInfo {
  CameraIntrinsics intrinsics;
  std::string attached_to;       // "world" or "hand"
  Pose X_HC = Pose::Identity();  // wrist camera: in the hand frame
  std::string depth_encoding;
  double depth_scale = 1;
  Pose X_BC = Pose::Identity();
  Pose X_WC = Pose::Identity();
};

// One depth image. The sim_ fields ask a simulated driver for what a real
// one does not have; a real driver ignores them, and a planner must not
// need them.
struct DepthCaptureRequest {
  std::string camera;      // "" or "external" (the workcell's), "wrist" (on the hand)
  bool sim_noise = false;  // apply the simulator's depth noise model
  uint64_t sim_noise_seed = 0;
  bool sim_segments = false;  // fill DepthFrame's segments and sim_label_kinds
};

struct DepthFrame {
  DepthImage image;       // depth in metres; segment filled only when sim segments were asked for
  RobotJointState state;  // at capture
  Pose X_BC = Pose::Identity();              // the camera in the base frame at capture
  std::vector<std::string> sim_label_kinds;  // per segment id: "table", "object", "robot"
  std::vector<int> sim_label_object_ids;     // per segment id: the object's id ("object")
};

class RobotDriver {
 public:
  virtual ~RobotDriver() = default;

  // Static facts of the arm, gripper and controller.
  virtual absl::StatusOr<RobotInfo> GetRobotInfo() = 0;
  virtual absl::StatusOr<RobotJointState> GetJointState() = 0;
  // Joint states at rate_hz (wall clock) to `on_state` until it returns
  // false, `duration` passes (neither is an error) or the stream fails.
  virtual absl::Status StreamJointState(
      double rate_hz, std::chrono::milliseconds duration,
      const std::function<bool(const RobotJointState&)>& on_state) = 0;
  // Moves through `waypoints` from the current configuration at
  // velocity_scale (0, 1] of the joint limits and blocks until the motion
  // ends (REACHED, STOPPED or COLLIDED); `on_progress` (may be empty) sees
  // every progress message's state. A rejected request fails before
  // anything moves. If the call goes away (its deadline, the caller's
  // process), the driver stops the arm as Stop does.
  virtual absl::StatusOr<TrajectoryResult> ExecuteTrajectory(
      const std::vector<RobotWaypoint>& waypoints, double velocity_scale,
      const std::function<void(const RobotJointState&)>& on_progress) = 0;
  // Stops the running motion at once (no error when none runs).
  virtual absl::StatusOr<RobotJointState> Stop() = 0;
  // Fingers to `width` (m, total) at `speed` (m/s).
  virtual absl::StatusOr<GripperOutcome> GripperMove(double width, double speed) = 0;
  virtual absl::StatusOr<GripperOutcome> GripperGrasp(const GripperGraspRequest& request) = 0;
  // camera: "" or "external" (the workcell's), "wrist" (on the hand).
  virtual absl::StatusOr<RobotCameraInfo> GetCameraInfo(const std::string& camera) = 0;
  // One depth image, stamped with the joint state at capture.
  virtual absl::StatusOr<DepthFrame> CaptureDepth(const DepthCaptureRequest& request) = 0;
};

}  // namespace scn::client
