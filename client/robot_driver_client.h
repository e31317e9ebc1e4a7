// C++ client for the robot driver protocol (scn.robot.v1): the RobotDriver
// service any Franka driver speaks, and the simulation-only SimControl
// service of scn_sim_driver. No proto or gRPC types in this header.
//
// Frames and units as in proto/scn/robot/v1/robot_driver.proto: W world,
// B base, F flange, T tool centre point, C camera (OpenCV); metres,
// radians, seconds. Joint vectors hold joints 1..7.
//
// Errors come back as absl::Status with the driver's code and message
// (INVALID_ARGUMENT for bad requests, FAILED_PRECONDITION for a busy arm,
// DEADLINE_EXCEEDED when the driver does not answer in time, UNAVAILABLE
// when it cannot be reached). Every call has a deadline: options.deadline,
// or for ExecuteTrajectory options.motion_deadline. Thread-safety: a client
// may be shared by threads (Stop from one while another executes).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"
#include "core/world/camera.h"

namespace scn::client {

struct RobotDriverClientOptions {
  std::string target = "localhost:50061";
  std::chrono::milliseconds deadline{10000};          // unary calls
  std::chrono::milliseconds motion_deadline{600000};  // one ExecuteTrajectory
  std::chrono::milliseconds connect_timeout{20000};
};

enum class RobotMotionStatus { kUnknown, kIdle, kMoving, kReached, kStopped, kCollided };

struct RobotJointState {
  double stamp_s = 0;
  int64_t wall_time_ns = 0;
  uint64_t sequence = 0;
  panda::JointVector q = panda::JointVector::Zero();
  panda::JointVector dq = panda::JointVector::Zero();
  double finger_width = 0;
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
  double tolerance_rad = 0.01;
  bool precise = false;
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

struct DepthFrame {
  DepthImage image;       // depth in metres; segment filled only when sim segments were asked for
  RobotJointState state;  // at capture
  Pose X_BC = Pose::Identity();              // the camera in the base frame at capture
  std::vector<std::string> sim_label_kinds;  // per segment id: "table", "object", "robot"
};

struct SimSceneRequest {
  std::string scene;  // "", "procedural", "user", "empty"
  uint64_t seed = 0;
  int num_objects = 0;
  std::vector<std::string> categories;
  double max_object_width = 0;  // m; 0: the driver's default
};

struct SimMetrics {
  int grasps_attempted = 0, grasps_succeeded = 0;
  int placements_attempted = 0, placements_succeeded = 0, placements_in_zone = 0;
  int toppled = 0, drops = 0;
  std::vector<SimContact> collisions;
  std::vector<std::pair<std::string, int>> collisions_by_type;
  double sim_time_s = 0, wall_time_s = 0, compute_time_s = 0;
  int64_t collision_checks = 0;
};

struct SimObjectTruth {
  int id = -1;
  std::string name, category;
  Pose X_WO = Pose::Identity();
  Aabb bounds_O;
  bool held = false, on_floor = false;
};

class RobotDriverClient {
 public:
  static absl::StatusOr<std::unique_ptr<RobotDriverClient>> Connect(
      const RobotDriverClientOptions& options);
  ~RobotDriverClient();

  // grpc.health.v1 for "scn.robot.v1.RobotDriver": OK when serving.
  absl::Status CheckHealth();

  absl::StatusOr<RobotInfo> GetRobotInfo();
  absl::StatusOr<RobotJointState> GetJointState();
  // Streams joint states at rate_hz to `on_state` until it returns false,
  // `duration` passes, or the stream fails.
  absl::Status StreamJointState(double rate_hz, std::chrono::milliseconds duration,
                                const std::function<bool(const RobotJointState&)>& on_state);
  // Blocks until the motion ends; `on_progress` (optional) sees every
  // progress message's state.
  absl::StatusOr<TrajectoryResult> ExecuteTrajectory(
      const std::vector<RobotWaypoint>& waypoints, double velocity_scale = 1.0,
      const std::function<void(const RobotJointState&)>& on_progress = nullptr);
  absl::StatusOr<RobotJointState> Stop();
  absl::StatusOr<GripperOutcome> GripperMove(double width, double speed);
  absl::StatusOr<GripperOutcome> GripperGrasp(double width, double speed, double force,
                                              double epsilon_inner = 0.005,
                                              double epsilon_outer = 0.005);
  // camera: "" or "external" (the workcell's), "wrist" (on the hand).
  absl::StatusOr<RobotCameraInfo> GetCameraInfo(const std::string& camera = "");
  absl::StatusOr<DepthFrame> CaptureDepth(bool sim_noise = false, uint64_t noise_seed = 0,
                                          bool sim_segments = false,
                                          const std::string& camera = "");

  // SimControl (scn_sim_driver only).
  absl::StatusOr<int> SimReset(const SimSceneRequest& request);
  absl::Status SimSetPlacementZone(double min_x, double min_y, double max_x, double max_y);
  absl::StatusOr<SimMetrics> SimGetMetrics();
  absl::StatusOr<std::vector<SimObjectTruth>> SimGetGroundTruth();
  absl::StatusOr<std::string> SimRenderPicture(int width = 800, int height = 600);  // PNG bytes

 private:
  struct Impl;
  explicit RobotDriverClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn::client
