// Value types of the simulated workcell: options, scene specs, robot state,
// motion, gripper, contacts and episode metrics. Frames and units as in
// workcell.h (W world, B base, H hand, O object; metres, radians, seconds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/common/png_writer.h"
#include "core/geometry/types.h"
#include "core/robot/panda_model.h"
#include "core/world/camera.h"
#include "core/world/scene.h"
#include "core/world/shapes.h"
#include "core/world/workcell_layout.h"

namespace scn::sim {

struct WorkcellOptions {
  // Control rate of the kinematic execution (Hz): the state advances one
  // tick at a time, within the Panda's joint velocity limits.
  double control_rate_hz = 1000.0;
  // Dense checking: at most this much motion of any robot point (m) and of
  // any joint (rad) between two checks of an executed path.
  double check_step_m = 0.01;
  double check_step_rad = 0.01;
  // A new contact (or one that deepens by more than 1 mm) ends the motion
  // with kCollided; otherwise contacts are counted and the motion goes on.
  bool stop_on_collision = false;
  // Coulomb friction between finger pads and objects (antipodal test).
  double friction_mu = 0.5;
  // Robot geometry: empty for the built-in link model, else a directory laid
  // out like franka_description (see panda::LinkCollisionModel).
  std::string robot_meshes_dir;
  Pose X_WB = Pose::Identity();  // the workcell layout's (DefaultWorkcellLayout) unless overridden
  bool base_pose_set = false;
  Camera camera;  // Workcell::DefaultCamera() unless camera_set
  bool camera_set = false;
  DepthNoiseOptions depth_noise;
};

// A new episode's scene.
struct SceneSpec {
  uint64_t seed = 0;
  // Objects to draw; 0 gives the generator's range (10 to 20), capped by
  // what fits in the reachable region.
  int num_objects = 0;
  // Procedural categories ("box", "mug", ...); empty: all.
  std::vector<std::string> categories;
  // Directory of user meshes (OBJ, STL, PLY); empty: procedural.
  std::string objects_dir;
  // Objects whose resting footprint is wider than this (m) every way are
  // not drawn (SceneOptions::max_footprint_width); 0: any object.
  double max_footprint_width = 0;
};

// The simulated table (in W); by default the workcell layout's.
struct TableSpec {
  TableSpec() : TableSpec(TableLayout()) {}
  explicit TableSpec(const TableLayout& t)
      : center_x(t.center_x_W_m),
        center_y(t.center_y_W_m),
        size_x(t.size_x_m),
        size_y(t.size_y_m),
        thickness(t.thickness_m) {}
  bool present = true;
  double center_x, center_y;
  double size_x, size_y;
  double thickness;
};

enum class MotionStatus : int {
  kIdle = 0,  // no motion has run, or the last one was reported
  kMoving = 1,
  kReached = 2,   // the last waypoint was reached
  kStopped = 3,   // Stop() ended it
  kCollided = 4,  // stop_on_collision ended it at a contact
};
const char* MotionStatusName(MotionStatus status);

// A joint-space waypoint. Precise waypoints are reached exactly (the arm
// stops on them); others are passed once every joint is within
// `tolerance_rad`, blending into the next segment. The last is always precise.
struct Waypoint {
  panda::JointVector q = panda::JointVector::Zero();
  double tolerance_rad = 0.01;
  bool precise = false;
};

struct RobotState {
  double time_s = 0;  // simulated time since the episode began
  uint64_t sequence = 0;
  panda::JointVector q = panda::JointVector::Zero();
  panda::JointVector dq = panda::JointVector::Zero();  // rad/s over the last tick
  double finger_width = 0;                             // total, m
  MotionStatus status = MotionStatus::kIdle;
  int waypoint_index = -1;  // the waypoint being approached
  int held_object = -1;     // ground truth; not on the real robot's wire
};

enum class ContactType : int {
  kRobotObject = 0,  // a robot link against a scene object
  kRobotTable = 1,   // a robot link against the table
  kSelf = 2,         // two links' published self-collision capsules
  kHeldObject = 3,   // the held object against a scene object
  kHeldTable = 4,    // the held object against the table
};
inline constexpr int kNumContactTypes = 5;
const char* ContactTypeName(ContactType type);

// One contact. For kSelf, `other_link` names the second link and `object`
// is -1; for table contacts `object` is -1.
struct Contact {
  ContactType type = ContactType::kRobotObject;
  std::string link;        // "link3", "hand", "leftfinger", "held"
  std::string other_link;  // kSelf only
  int object = -1;
  double depth = 0;   // m, > 0 (the deepest point found)
  double time_s = 0;  // when it was first seen
};

struct MotionProgress {
  MotionStatus status = MotionStatus::kIdle;
  int waypoint_index = -1;
  int num_waypoints = 0;
  int checks = 0;                     // collision checks made by this call
  std::vector<Contact> new_contacts;  // contact events begun in this call
};

struct ReleaseResult {
  bool released = false;  // an object was held and is now free
  int object = -1;
  bool resting = false;  // came to rest on the table or another object
  bool stable = false;   // statically stable where it landed
  bool toppled = false;  // not stable: moved to a stable pose nearby
  bool fell_off_table = false;
  bool in_zone = false;                // rest position inside the placement zone
  bool collision_free_release = true;  // no overlap with the scene when let go
  double fall_height = 0;              // m
  Pose X_WO = Pose::Identity();
  bool placement_succeeded() const {
    return released && resting && stable && !toppled && in_zone && collision_free_release;
  }
};

struct GripperResult {
  bool held = false;
  int object = -1;
  double width = 0;  // final total width, m
  bool left_contact = false, right_contact = false;
  // What each finger stopped on: an object's index, -2 the table, -1 nothing.
  int left_object = -1, right_object = -1;
  std::string reason;  // why nothing is held, or "held"
  double duration_s = 0;
  ReleaseResult release;
};

struct ObjectState {
  int id = -1;
  std::string name;
  ShapeCategory category = ShapeCategory::kBox;
  Pose X_WO = Pose::Identity();
  Aabb bounds_O;
  bool held = false;
  bool on_floor = false;
};

struct CollisionEvent {
  Contact contact;  // depth: the deepest seen while the contact lasted
};

struct EpisodeMetrics {
  int grasps_attempted = 0, grasps_succeeded = 0;
  int placements_attempted = 0, placements_succeeded = 0, placements_in_zone = 0;
  int toppled = 0, drops = 0;  // drops: objects that fell off the table
  int collisions_by_type[kNumContactTypes] = {};
  double max_depth_by_type[kNumContactTypes] = {};
  std::vector<CollisionEvent> collisions;  // first 1000 events
  double sim_time_s = 0;
  double wall_time_s = 0;     // since the episode began
  double compute_time_s = 0;  // spent inside simulation calls
  int64_t checks = 0;         // collision checks of executed motion
};

// A depth capture with what the simulator knows about each segment id.
struct SegmentLabel {
  enum Kind : int { kTable = 0, kObject = 1, kRobot = 2 } kind = kTable;
  int object = -1;   // kObject
  std::string link;  // kRobot
};
struct DepthCapture {
  DepthImage image;
  Camera camera;     // the camera that took it (its pose at capture)
  RobotState state;  // the joint state at capture
  std::vector<SegmentLabel> labels;
};

}  // namespace scn::sim
