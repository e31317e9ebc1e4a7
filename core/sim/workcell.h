// A simulated Franka Panda workcell: a table scene from the project's scene
// generator, the arm on a fixed base beside the table, an external depth
// camera, kinematic execution with dense ground-truth collision checking,
// grasping and release rules, and episode metrics. The rules are the
// simulator's physics; docs/sim.md states each one.
//
// Frames: W is the world (table) frame: table top at z = 0, z up, the table
// centred at the origin unless SetTable moves it. B is the robot base
// (link0), at X_WB. H is the hand, O an object's frame (its centre of mass),
// C the camera (OpenCV: x right, y down, z forward). Units: metres,
// radians, seconds. Joint vectors are joints 1..7.
//
// Thread-safety: none. A Workcell is one mutable world; callers serialise
// access (the driver process holds one mutex around it).
#pragma once

#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/png_writer.h"
#include "core/geometry/types.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"
#include "core/sim/sim_types.h"
#include "core/world/camera.h"
#include "core/world/scene.h"
#include "core/world/shapes.h"

namespace scn::sim {

namespace internal {
class Bodies;  // FCL geometry of the robot links
struct Body;   // FCL geometry of one mesh
}  // namespace internal

class Workcell {
 public:
  // Errors: the robot mesh loader's status for a bad robot_meshes_dir,
  // InvalidArgument for bad options (rates, steps, mu not positive).
  static absl::StatusOr<std::unique_ptr<Workcell>> Create(const WorkcellOptions& options);
  ~Workcell();
  Workcell(const Workcell&) = delete;
  Workcell& operator=(const Workcell&) = delete;

  const WorkcellOptions& options() const { return options_; }
  const Pose& X_WB() const { return options_.X_WB; }
  const Camera& camera() const { return options_.camera; }
  const TableSpec& table() const { return table_; }
  const panda::LinkCollisionModel& robot_model() const { return robot_model_; }

  // ---- Scene (simulation control; a planner never calls these) ----------
  // New episode: a generated scene (objects kept inside the reachable
  // placement region, see ReachableRegion), the robot at its start
  // configuration with the fingers open, metrics zeroed. InvalidArgument for
  // a bad spec (unknown category, count outside [0, 30], a user-mesh scene
  // without an objects directory); the workcell is unchanged then.
  absl::Status Reset(const SceneSpec& spec);
  // The scene Reset(spec) places, objects in W at their start poses: a pure
  // function of spec, so an evaluation harness can rebuild the true meshes
  // of an episode the driver ran (the driver serves their poses, not their
  // meshes). Reset's errors.
  static absl::StatusOr<Scene> GenerateEpisodeScene(const SceneSpec& spec);
  // Hand-made scenes: removes every object (the table stays), zeroes metrics.
  void ClearScene();
  // Adds an object at X_WO; returns its id (0, 1, ...).
  int AddObject(std::shared_ptr<const ObjectModel> model, const Pose& X_WO);
  // The table: top at z = 0, centre (cx, cy), size_x by size_y, the layout's
  // thickness. size 0 removes it.
  void SetTable(double center_x, double center_y, double size_x, double size_y);
  // Placement zone (world xy box) that counts a placement as in the zone.
  // Default: the whole table.
  void SetPlacementZone(const Vec3& lower_W, const Vec3& upper_W);
  // Teleports the arm (sim only). InvalidArgument for NaN or beyond limits.
  absl::Status SetJointPositions(const panda::JointVector& q);

  // The region objects are generated in (world xy): inside the table and
  // within the arm's top-down reach of the base.
  static SceneVolume ReachableRegion();
  static Pose DefaultBasePose();
  static Camera DefaultCamera();
  static panda::JointVector StartConfiguration();

  // ---- Robot state --------------------------------------------------------
  RobotState state() const;
  // World poses of every link (panda::Link order), fingers as they are.
  std::array<Pose, panda::kNumLinks> LinkPoses() const;
  Pose TcpPose_W() const;

  // ---- Motion -------------------------------------------------------------
  // Starts executing `waypoints` from the current configuration.
  // InvalidArgument for an empty list, NaN, joints beyond limits, a negative
  // tolerance or a velocity_scale outside (0, 1]; FailedPrecondition while a
  // motion runs. Nothing changes on error.
  absl::Status StartTrajectory(const std::vector<Waypoint>& waypoints, double velocity_scale = 1.0);
  // Advances the active motion by `duration_s` of simulated time (whole
  // control ticks; a remainder carries to the next call). Returns its
  // progress; kIdle when no motion runs.
  MotionProgress Advance(double duration_s);
  // Ends the active motion at once (status kStopped).
  void Stop();
  bool moving() const { return motion_ != nullptr; }
  // Start + Advance until the motion ends (tests and tools).
  absl::StatusOr<MotionProgress> ExecuteTrajectory(const std::vector<Waypoint>& waypoints,
                                                   double velocity_scale = 1.0);

  // ---- Gripper ------------------------------------------------------------
  // libfranka's Gripper::move: fingers to `width` (m, total) at `speed`
  // (m/s); closing fingers stop at contact. A move to the held width or
  // wider releases a held object (see docs/sim.md). InvalidArgument for width outside
  // [0, 0.08], speed outside (0, 0.2], NaN; FailedPrecondition while moving.
  absl::StatusOr<GripperResult> GripperMove(double width, double speed);
  // libfranka's Gripper::grasp: fingers close until they touch; held when
  // both touch the same object, antipodally within the friction cone, and
  // the final width w satisfies width - epsilon_inner <= w <= width +
  // epsilon_outer. InvalidArgument for bad numbers, FailedPrecondition when
  // already holding, while moving, or when the fingers are narrower than
  // `width` - epsilon_inner.
  absl::StatusOr<GripperResult> GripperGrasp(double width, double speed, double force,
                                             double epsilon_inner = 0.005,
                                             double epsilon_outer = 0.005);

  // ---- Sensing ------------------------------------------------------------
  // Depth image from the external camera, including the robot and a held
  // object. segment ids index `labels` (a simulation extra). Noise from
  // options().depth_noise when `noise` is true, seeded by `noise_seed`.
  DepthCapture CaptureDepth(bool noise = false, uint64_t noise_seed = 0) const;
  // The same from the wrist camera, mounted on the hand at X_HC().
  DepthCapture CaptureWristDepth(bool noise = false, uint64_t noise_seed = 0) const;
  // The wrist camera: on the hand's +x side, 7 cm from its axis, looking
  // along the approach direction (hand z), 424 x 240 pixels.
  static Pose X_HC();
  static CameraIntrinsics WristIntrinsics();
  Camera WristCamera() const;
  // Ground-truth picture: the scene and robot from an overview camera, the
  // depth camera's frustum drawn in.
  RgbImage DrawPicture(int width = 800, int height = 600) const;

  // ---- Ground truth and metrics -------------------------------------------
  std::vector<ObjectState> Objects() const;
  // An object's model (its true mesh in O), for simulation-only ground
  // truth such as the given-grasps protocol's grasps; null for an unknown id.
  std::shared_ptr<const ObjectModel> ObjectModelOf(int id) const;
  const EpisodeMetrics& metrics() const;
  // Contacts at the current state (no metrics change).
  std::vector<Contact> CurrentContacts() const;
  // Contacts of an arbitrary configuration with the current fingers, held
  // object and scene (tests, pictures).
  std::vector<Contact> ContactsAt(const panda::JointVector& q) const;

 private:
  struct Motion;
  struct SimObject {
    std::shared_ptr<const ObjectModel> model;
    std::shared_ptr<const internal::Body> body;
    Pose X_WO = Pose::Identity();
    bool on_floor = false;  // fell off the table: out of the scene
    // Already counted in the metrics' placements: each object once.
    bool placed = false, placed_in_zone = false;
  };
  struct SelfCapsule {
    int link;
    panda::Capsule capsule_L;
  };
  Workcell(const WorkcellOptions& options, panda::LinkCollisionModel model);

  std::array<Pose, panda::kNumLinks> LinkPosesAt(const panda::JointVector& q, double left,
                                                 double right) const;
  Pose HeldPose_W(const std::array<Pose, panda::kNumLinks>& X_WL) const;
  std::vector<Contact> Check(const panda::JointVector& q, double left, double right) const;
  // Records contacts of one check: new ones become events. True when the
  // motion should stop (stop_on_collision and a new or deepening contact).
  bool RecordContacts(const std::vector<Contact>& contacts, std::vector<Contact>* new_contacts);
  // Bound (m) on how far any robot point (held object included) moves when
  // each joint i travels |dq_i|.
  double DisplacementBound(const panda::JointVector& dq_abs) const;
  void RefreshReach();
  void ResetEpisode();
  void AddComputeTime(std::chrono::steady_clock::time_point since);
  // Gripper: closes (or opens) one finger from `from` toward `to` (travel of
  // that finger, m); returns where it stops; *touched: object id, -2 table,
  // -1 nothing.
  double MoveFinger(bool left, double from, double to, int* touched) const;
  ReleaseResult Release();
  DepthCapture CaptureFrom(const Camera& camera, bool noise, uint64_t noise_seed) const;
  bool Stable(int id, const Pose& X_WO) const;
  Pose DropToRest(int id, const Pose& X_WO, bool* resting) const;
  bool CollidesWithWorld(int id, const Pose& X_WO) const;
  bool InZone(const Vec3& p_W) const;

  WorkcellOptions options_;
  panda::LinkCollisionModel robot_model_;
  panda::SelfCollisionChecker self_checker_;
  std::vector<SelfCapsule> self_capsules_;
  std::unique_ptr<internal::Bodies> bodies_;
  std::vector<SimObject> objects_;
  TableSpec table_;
  Vec3 zone_lower_W_ = Vec3::Zero(), zone_upper_W_ = Vec3::Zero();
  bool zone_set_ = false;

  panda::JointVector q_, dq_;
  double finger_left_ = 0.04, finger_right_ = 0.04;  // each finger's travel from the centre
  int held_ = -1;
  Pose X_HO_ = Pose::Identity();  // held object in the hand frame
  double time_s_ = 0;
  uint64_t sequence_ = 0;
  MotionStatus last_status_ = MotionStatus::kIdle;
  std::unique_ptr<Motion> motion_;
  std::array<double, panda::kNumJoints> reach_{};  // DisplacementBound radii (m)
  std::map<std::string, double> active_pairs_;     // contact key -> depth at the last check
  std::map<std::string, int> active_events_;       // contact key -> index into collisions
  mutable EpisodeMetrics metrics_;
  std::chrono::steady_clock::time_point episode_start_;
};

}  // namespace scn::sim
