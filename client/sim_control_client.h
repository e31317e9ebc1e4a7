// A client of the simulation-only SimControl service (scn.robot.v1) that
// scn_sim_driver serves beside its RobotDriver: episodes, metrics, ground
// truth and pictures, for evaluation harnesses (scn_bench_rearrange, the
// tests). A planner under evaluation must not use it: it drives the robot
// through client/robot_driver.h alone; the one exception is SimGraspHints,
// under the simulation-only given-grasps protocol. No proto or gRPC types
// here.
//
// Every method carries the Sim prefix so that a call of one reads as
// simulation-only where it is made.
//
// Frames and units as in proto/scn/robot/v1/robot_driver.proto: W the
// workcell's world frame (the table top at z = 0, z up), B the robot base,
// O an object's frame; metres, radians, seconds.
//
// Errors: absl::Status with the driver's code and message (INVALID_ARGUMENT
// for a bad request, which changes nothing; DEADLINE_EXCEEDED after
// options.deadline; UNAVAILABLE when the driver cannot be reached).
// Thread-safety: a client may be shared by threads.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/robot_driver.h"
#include "core/geometry/types.h"
#include "core/world/workcell_layout.h"

namespace scn::client {

struct SimControlClientOptions {
  std::string target = "localhost:50061";     // the simulated driver
  std::chrono::milliseconds deadline{10000};  // every call
  std::chrono::milliseconds connect_timeout{20000};
};

struct SimSceneRequest {
  std::string scene;  // "", "procedural", "user", "empty"
  uint64_t seed = 0;
  int num_objects = 0;
  std::vector<std::string> categories;
  double max_object_width = 0;  // m; 0: the driver's default
};

// An xy box in W: a placement counts when the object's centre of mass comes
// to rest inside it.
struct SimPlacementZone {
  double min_x_W = 0, min_y_W = 0;  // m
  double max_x_W = 0, max_y_W = 0;  // m
};

struct SimMetrics {
  int grasps_attempted = 0, grasps_succeeded = 0;
  int placements_attempted = 0, placements_succeeded = 0, placements_in_zone = 0;
  int toppled = 0, drops = 0;
  std::vector<SimContact> collisions;
  std::vector<std::pair<std::string, int>> collisions_by_type;
  double sim_time_s = 0, wall_time_s = 0, compute_time_s = 0;
  int64_t collision_checks = 0;
  int watchdog_stops = 0;  // motions stopped because their caller went away
};

struct SimObjectTruth {
  int id = -1;
  std::string name, category;
  Pose X_WO = Pose::Identity();
  Aabb bounds_O;
  bool held = false, on_floor = false;
};

// The world after one gripper command (GroundTruth.history).
struct SimWorldSnapshot {
  std::string command;  // "gripper-move" or "gripper-grasp"
  double time_s = 0;    // sim time after it
  std::vector<SimObjectTruth> objects;
  int held_id = -1;              // the object in the hand, -1 none
  Pose X_HO = Pose::Identity();  // it in the hand frame H
};

struct SimGroundTruth {
  std::vector<SimObjectTruth> objects;
  // The world after each gripper command since the last Reset, in order
  // (objects move only at those).
  std::vector<SimWorldSnapshot> history;
  std::optional<TableLayout> table;  // in W; none: the scene has no table
  Pose X_WB = Pose::Identity();        // the robot base in W
  RobotJointState state;               // the robot at the time of the call
};

// SIMULATION ONLY, the given-grasps protocol (core/planning/given_grasps.h).
struct SimGraspHintsRequest {
  std::vector<int> object_ids;  // 1 to 30, as the depth frame's segment labels
  int grasps_per_object = 0;    // [0, 1000]; 0: 100
  uint64_t seed = 0;
  double opening = 0;           // m; 0: fully open
  double pregrasp_offset = 0.1;  // m, [0, 0.3]: the approach the grasp must clear
};
struct SimGrasp {
  Pose X_WH = Pose::Identity();  // the hand in W
  double width = 0, standoff = 0;  // m
  Vec3 contact1_W = Vec3::Zero(), contact2_W = Vec3::Zero();
};
struct SimObjectGrasps {
  int object_id = -1;
  std::vector<SimGrasp> grasps;  // empty for a held or fallen object
};

class SimControlClient {
 public:
  // Waits up to options.connect_timeout for the channel to connect
  // (UNAVAILABLE after it); InvalidArgument for an empty target.
  static absl::StatusOr<std::unique_ptr<SimControlClient>> Connect(
      const SimControlClientOptions& options);
  ~SimControlClient();

  // A new episode: the scene, the robot at its start configuration, the
  // metrics zeroed. The number of objects placed.
  absl::StatusOr<int> SimReset(const SimSceneRequest& request);
  // InvalidArgument unless the values are finite and min < max on both axes.
  absl::Status SimSetPlacementZone(const SimPlacementZone& zone);
  // The episode's metrics since the last SimReset.
  absl::StatusOr<SimMetrics> SimGetMetrics();
  // Objects, table, base and robot state now: for pictures and scoring.
  absl::StatusOr<SimGroundTruth> SimGetGroundTruth();
  // A PNG (its bytes) of the workcell from ground truth; width and height
  // in [16, 4096] pixels.
  absl::StatusOr<std::string> SimRenderPicture(int width = 800, int height = 600);
  // SIMULATION ONLY, the given-grasps protocol: antipodal grasps on each
  // object's true mesh at its current pose, in the request's order.
  // InvalidArgument for bad options, NotFound for an unknown id.
  absl::StatusOr<std::vector<SimObjectGrasps>> SimGraspHints(const SimGraspHintsRequest& request);

 private:
  struct Impl;
  explicit SimControlClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn::client
