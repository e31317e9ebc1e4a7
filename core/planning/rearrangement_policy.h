// The rearrangement policy as a pure state machine: observations in,
// commands out, no driver inside (a process wires it to a robot driver and a
// collision service; tests drive it with a fake environment).
//
// States (the paper's five): kReach (MPPI to the pre-grasp configurations of
// the selected grasps) -> kGrasp (onto the pre-grasp exactly, then the TCP
// on a straight line to the grasp, precise, then a gripper grasp) ->
// kLift (a preset straight lift of the TCP) -> kPlace (MPPI with the object
// attached to the configurations of the selected placements) -> kRelease
// (open, then retreat back along the approach) -> kReach on the next object,
// or kDone. Recovery: fingers closed on nothing after a grasp -> kReach
// (the same object, a new grasp selection); fingers closed during kPlace
// (the object was dropped) -> kReach (the object selected again from the
// next perception); either counts as one of max_grasp_attempts per object,
// after which the policy moves on to the next object; MPPI
// without progress for max_no_progress consecutive calls -> the next
// object (from kReach) or kRelease (from kPlace, as the reference gives up);
// no grasp or no placement found -> the next object / kRelease. Every
// transition is recorded with its cause (policy_transition.h), the prose
// detail and the observation's time.
//
// Commands: MPPI states emit a trajectory every call (it replaces the last
// one; execute it until the next call). Discrete steps (gripper moves, the
// approach, the lift, the retreat) carry increasing ids; the policy waits
// (kNone) until an observation reports that id completed.
//
// The scene given to the scorer is set when a target is selected: the
// background and every other object (the target is left out, as the
// reference does, or every grasp would collide with it); only MPPI's reach
// to the pre-grasp also avoids the target (reach_avoids_target). The held object is
// made known to the scorer at the grasp and released after the release.
//
// Looks (PolicyOptions::views > 0): once a target is selected and before its
// grasps are selected, the policy reaches (MPPI, the target in the scene)
// each of `views` wrist-camera viewpoints (viewpoints.h) and asks for a look
// (kLook: capture the wrist camera, fuse it with the views before, the
// process's job); the fused target the next observation brings replaces
// the target's points, normals and inferred surface, and grasps with both
// contacts measured rank first. A viewpoint without IK or without MPPI
// progress is skipped; a look that brings no fused target ends the looks.
// With look_when other than kAlways the looks wait until the external view
// gives the target no grasp (or, kNoGraspOrMiss, until a grasp on it
// misses); the grasps are then selected again on the fused target.
//
// Objects are identified across observations by their centroid: an object
// whose centroid lies within object_match_distance (with placed_match_xy:
// in x-y, and not further above) of a place an object was taken from or put
// at is considered done; with placed_share, so is one
// whose points lie mostly on the cloud of an object where it was put. With
// retry_left, an object left without being moved is taken again once no
// untried object is left and another has been placed since.
//
// Frames: B the robot base; clouds n x 3 float in B. Units: metres, radians,
// seconds, newtons.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "absl/status/statusor.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/grasp_selection.h"
#include "core/planning/mppi.h"
#include "core/planning/placement.h"
#include "core/planning/policy_transition.h"
#include "core/planning/table_plane_scorer.h"
#include "core/planning/thresholds.h"
#include "core/planning/viewpoints.h"

namespace scn::planning {

// One segmented object: points and outward normals in B (n x 3 each).
struct ObservedObject {
  std::vector<float> points_B;   // n x 3, what the camera saw
  std::vector<float> normals_B;  // n x 3
  // The surface the camera could not see, inferred (perception's shape
  // completion; may be empty): grasps close on it and the held object's
  // cloud includes it.
  std::vector<float> inferred_points_B;
  std::vector<float> inferred_normals_B;
  // SIMULATION ONLY, the given-grasps protocol (given_grasps.h): grasps the
  // harness sampled on this object's true mesh, used only with
  // PolicyOptions::given_grasps.
  std::vector<CloudGrasp> given_grasps_B;
  // SIMULATION ONLY, the given-grasps protocol's masks: the simulator's id
  // of the object (-1 otherwise). An object left (placed or given up) is not
  // selected again by id, whatever its centroid says.
  int sim_object_id = -1;
  Vec3 Centroid() const;  // of the observed points
  std::vector<float> SurfacePoints() const;   // observed then inferred
  std::vector<float> SurfaceNormals() const;  // in the same order
};

// What perception supplies: the table and everything that is not an object
// or the robot (n x 3 in B), and the objects.
struct Perception {
  std::vector<float> background_B;  // n x 3: neither the table, an object nor the robot
  std::vector<float> table_B;       // n x 3: the table's points
  double table_z = 0;               // the table plane's height in B (m)
  std::vector<ObservedObject> objects;
  Vec3 camera_B = Vec3::Zero();  // where the camera that saw them stood (the looks' rule)
};

struct PolicyObservation {
  double time_s = 0;
  panda::JointVector q = panda::JointVector::Zero();
  double finger_width = 0;                 // m, total opening measured
  uint64_t completed_command_id = 0;       // the last discrete command finished
  std::optional<bool> grasp_succeeded;     // the gripper's verdict on that command, if a grasp
  const Perception* perception = nullptr;  // fresh perception, when there is one
  // The target after the look command completed_command_id names (the
  // views fused), when that command was a look and fusion found it.
  const ObservedObject* looked_target = nullptr;
  // With looked_target: the other fused points above the table in the
  // look's volume (the target's neighbours as the views together saw
  // them), n x 3 in B.
  const std::vector<float>* looked_scene_B = nullptr;
  // The wrist camera's mount on the hand (the driver's camera info), when
  // the robot has one; looks need it.
  std::optional<Pose> X_HC_wrist;
};

struct TrajectoryWaypoint {
  panda::JointVector q = panda::JointVector::Zero();
  bool precise = false;  // follow tightly (0.001 rad) rather than 0.01 rad
};

struct PolicyCommand {
  // kLook: capture the wrist camera where the arm stands and fuse it with
  // the target's views so far over look_box_B (a discrete command).
  enum class Type { kNone, kTrajectory, kGripperMove, kGripperGrasp, kLook, kDone };
  Type type = Type::kNone;
  uint64_t id = 0;  // discrete commands: wait for completed_command_id >= id; MPPI trajectories: 0
  std::vector<TrajectoryWaypoint> trajectory;
  double width = 0;  // m: move target or grasp width
  double speed = 0;  // m/s
  double force = 0;  // N (grasp)
  // kLook: the volume to fuse (the target's bounds, grown), and where the
  // target was seen (its first view's centroid).
  Aabb look_box_B;
  Vec3 look_target_B = Vec3::Zero();
  // What the command is for ("reach", "approach", "close", "lift", ...):
  // reports attribute what happens while it runs (e.g. a contact) to it.
  const char* purpose = "";
};

struct PolicyOptions {
  // Resolved once in Create against the scorer's threshold
  // (ResolveThresholds); the result replaces the threshold fields of mppi,
  // grasp and placement, whatever they held.
  ThresholdOverrides thresholds;
  MppiOptions mppi;
  GraspSelectionOptions grasp;
  PlacementOptions placement;
  double reach_tolerance = 0.05;  // rad, max joint error to the MPPI goal
  int approach_waypoints = 10;    // of the approach's straight TCP line, all precise
  double lift_height = 0.2;       // m, TCP straight up
  double retreat_distance = 0.1;  // m back along the approach
  int straight_waypoints = 10;    // waypoints of the lift and the retreat
  int max_no_progress = 10;       // MPPI calls without progress
  // Grasp selection scores the gripper against the scene with the table's
  // points too (default: without them, the table tested as a plane).
  bool gripper_check_with_table = false;
  // Grasp selection scores the gripper against a scene that holds the
  // target's measured points too, so a checker that learned grippers around
  // objects (the v3 training mix) judges the fingers against the target's
  // unseen side (default: the target left out; only the sampler tests it).
  bool gripper_check_with_target = false;
  // MPPI's reach also avoids the target (its observed and inferred points;
  // the pre-grasp keeps the gripper pregrasp_offset clear of it). Grasp
  // selection and everything after the reach leave the target out, as the
  // reference does for the whole episode: its hand would otherwise sweep
  // through the target on the way to the pre-grasp, unchecked.
  bool reach_avoids_target = true;
  // Every robot configuration and trajectory check also tests the links
  // against the perceived table plane (table_plane_scorer.h): a link below
  // the table top collides whatever the checker answers.
  bool table_plane_check = true;
  int max_grasp_attempts = 2;     // per object
  double empty_width = 0.002;     // m: both fingers < 1 mm, nothing held
  double open_width = panda::kMaxOpening;
  double gripper_speed = 0.1;           // m/s
  double grasp_force = 40;              // N
  int max_objects = 0;                  // objects to move; 0: all observed
  double object_match_distance = 0.05;  // m
  // An object whose points lie mostly (this share or more) within one
  // placed_voxel_m voxel of where a placed object's cloud (observed and
  // inferred) was put is that object: a placed object seen from its new
  // side has its visible centroid centimetres from where the old view's
  // centroid lands, and was taken again (0: the centroid test alone). Off
  // by default: at 0.5 the learned checker's episodes on the choosing set
  // took placed objects again 9 times fewer but placed 51 objects against
  // 54 (docs/benchmarks.md, "Counted once"), a neighbour of a placed
  // object read as that object.
  double placed_share = 0;
  // The centroid test in x-y, and anywhere below (up to
  // object_match_distance above) the place: a released object falls
  // straight down, and one put centimetres above its rest (the learned
  // checker's lowest free placement) was seen lower and taken again.
  // Off: on the protocol's sets it cut the learned checker's objects taken
  // again from 10-14 to 1-2 per 10 scenes without placing more
  // (docs/benchmarks.md, "Objects taken again, and IK down the ranking").
  bool placed_match_xy = false;
  // Set down (m; 0: released where the placement was reached): once a
  // placement clear of the scene (PlacementOptions::clearance_m) is
  // reached, the hand moves straight down until the held object's bottom
  // lies this far above the height it rested at, then opens. A checker that
  // calls the held object near the table colliding places it centimetres
  // up, and the dropped object is seen lower than it was put. The descent
  // is exact geometry, asked of no checker: the object's disc keeps
  // clearance_m from every scene point in x-y at any height, it stops
  // above the table by this much, and the fingers, which held the object
  // at least the sampler's contact height above the table, stay above it.
  double place_lower_to_m = 0;
  double placed_voxel_m = 0.01;
  // Each placed object claims the one perceived object nearest where it
  // was put, when that lies within the placed object's own extent (its
  // cloud's largest distance from its centroid) rather than only within
  // object_match_distance: a large object seen from its new side has its
  // visible centroid further off than 5 cm, and was taken again; a
  // neighbour is taken for it only where it lies nearer than the placed
  // object itself, or that is out of view.
  bool placed_claims_nearest = false;
  // An object left without being moved (no grasp found, grasps missed, no
  // MPPI progress) is taken again, up to this many times, once every
  // object not yet tried has been and at least one object has been placed
  // since it was left: its neighbours are what refused its grasps, and
  // they move (0: an object left is never taken again). Chosen by the
  // protocol (docs/benchmarks.md, "Objects left, taken again"): 1 placed
  // more with every checker on both the choosing and confirming sets.
  int retry_left = 1;
  // With retry_left: once nothing else is left to take (no untried object,
  // none left with a placement since), an object left is taken again even
  // with nothing placed since it was left: the view, the sampler's draws
  // and the arm's start differ on the next try.
  bool retry_left_when_idle = false;
  // After a missed grasp, plans whose closing axis lies within this angle of
  // a missed one's are tried only when no other plan is left (rad).
  double retry_axis_change_rad = 0.5;
  // Wrist-camera looks at each target before its grasps are selected
  // (0: none, the single external view).
  int views = 0;
  // When a target gets its looks (views > 0): before its first grasp
  // selection; only once the external view gave it no grasp; or then and
  // also after a missed grasp. A look is a second arm motion per object,
  // so looking only where the first view fell short keeps most targets at
  // one motion.
  enum class LookWhen { kAlways, kNoGrasp, kNoGraspOrMiss };
  LookWhen look_when = LookWhen::kAlways;
  // With looks, the sampler also judges each grasp by where the pads will
  // first touch (CloudGraspOptions::predict_pad_contacts): the fused
  // surface rounds edges, and a pair that looks antipodal on it meets the
  // sharp edge (docs/benchmarks.md, "Wrist looks": misses 54% -> 31% of
  // attempts with mc-fcl on the choosing set, 47% -> 32% on 7000-7009).
  bool pad_contacts_with_looks = true;
  // With looks, how the looked-at target's arm check judges the hand and
  // fingers (GraspSelectionOptions::gripper_links; the external view's
  // selection keeps grasp.gripper_links).
  GripperLinksInArmCheck gripper_links_with_looks = GripperLinksInArmCheck::kArmThreshold;
  // With looks, the scene the checker gets takes the fused neighbours in
  // the looks' volume in place of the external view's points there, so
  // the sides of the neighbours that only the wrist saw are checked too.
  bool scene_from_looks = false;
  ViewpointOptions viewpoints;
  double look_margin = 0.05;  // m around the target's bounds: the fused volume
  // Before saying no object is left, go back (MPPI, everything perceived
  // in the scene) to the configuration of the first observation and look
  // again: the arm, wherever the last object left it, hides part of the
  // table from the external camera, and perception sees only what it
  // does not hide. Once per "none left"; the episode started there, so
  // that view saw the table.
  bool clear_view_before_done = true;
  // SIMULATION ONLY, the given-grasps protocol: grasp selection takes the
  // target's given_grasps_B as its candidates instead of sampling them on
  // the cloud (a target given none has no grasp); every collision check is
  // the same.
  bool given_grasps = false;
  uint64_t seed = 0;
};

class RearrangementPolicy {
 public:
  // The scorer must outlive the policy. InvalidArgument for bad options.
  static absl::StatusOr<RearrangementPolicy> Create(ConfigurationScorer* scorer,
                                                    const PolicyOptions& options = {});

  // One policy call. Errors: InvalidArgument for a non-finite observation;
  // the scorer's status (the state is unchanged then, so a retry is safe).
  absl::StatusOr<PolicyCommand> Step(const PolicyObservation& observation);

  PolicyState state() const { return state_; }
  const PolicyOptions& options() const { return options_; }
  // Grasp selection's options on the external view's target, and on the
  // looked-at one (views > 0; else the same).
  const GraspSelectionOptions& grasp_options() const { return grasps_.options(); }
  const GraspSelectionOptions& looked_grasp_options() const {
    return grasps_looked_ ? grasps_looked_->options() : grasps_.options();
  }
  // Every check's threshold, as Create resolved it.
  const Thresholds& thresholds() const { return thresholds_; }
  // Checks the perceived table plane called colliding, whatever the
  // checker answered (PolicyOptions::table_plane_check).
  int64_t checks_below_table() const { return checks_->checks_below_table(); }
  const std::vector<PolicyTransition>& transitions() const { return transitions_; }
  int objects_done() const { return objects_done_; }
  // The last MPPI call's result (for pictures and logs), if any.
  const std::optional<MppiResult>& last_mppi() const { return last_mppi_; }
  const std::optional<GraspPlan>& grasp() const { return grasp_; }
  // The current target's grasp plans (best first) and the MPPI planner,
  // whose rollouts() are the last call's: for pictures.
  const std::vector<GraspPlan>& grasp_plans() const { return grasp_plans_; }
  const MppiPlanner& mppi() const { return mppi_; }

 private:
  RearrangementPolicy(ConfigurationScorer* scorer, const PolicyOptions& options, MppiPlanner mppi,
                      GraspSelector grasps, std::optional<GraspSelector> grasps_looked);
  void Transition(PolicyState to, TransitionCause cause, const std::string& detail, double time_s);
  void NextObject(TransitionCause cause, const std::string& detail, double time_s);
  PolicyCommand Discrete(PolicyCommand command);
  bool Waiting(const PolicyObservation& obs) const { return obs.completed_command_id < pending_; }
  absl::StatusOr<PolicyCommand> StepReach(const PolicyObservation& obs);
  absl::StatusOr<PolicyCommand> StepGrasp(const PolicyObservation& obs);
  absl::StatusOr<PolicyCommand> StepMissedGrasp(const PolicyObservation& obs);
  void RememberDroppedHere(const PolicyObservation& obs);
  // The scorer's scene: the background and every object but the target,
  // plus the table's points unless left out (grasp selection tests the
  // table exactly; they stay when nothing else remains) and the target
  // when asked (its observed and inferred surface, or what was measured of
  // it only).
  enum class TargetInScene { kNone, kSurface, kMeasured };
  absl::Status SetSceneCloud(bool with_table, TargetInScene target = TargetInScene::kNone);
  absl::StatusOr<PolicyCommand> StepLift(const PolicyObservation& obs);
  absl::StatusOr<PolicyCommand> StepPlace(const PolicyObservation& obs);
  absl::StatusOr<PolicyCommand> StepRelease(const PolicyObservation& obs);
  // An MPPI step toward goals; sets *reached when q is within tolerance.
  absl::StatusOr<PolicyCommand> MppiStep(const PolicyObservation& obs,
                                         const std::vector<panda::JointVector>& goals,
                                         double opening, bool* reached, int* goal);
  // The approach from the current configuration: onto the pre-grasp
  // exactly (MPPI stops within reach_tolerance of it), then the straight
  // line to the grasp; `reverse`: from the grasp back out to the pre-grasp.
  std::vector<TrajectoryWaypoint> ApproachLine(const panda::JointVector& q_now,
                                               bool reverse) const;
  // Picks the target among perception's objects and sets the scene.
  absl::Status SelectTarget(const Perception& perception, double time_s, bool* found);

  ConfigurationScorer* scorer_;  // the caller's (a recorder's tags reach it)
  // Every check goes through it: the caller's scorer, then the perceived
  // table plane (on the heap, so that a moved policy keeps it in place).
  std::unique_ptr<TablePlaneScorer> checks_;
  PolicyOptions options_;
  Thresholds thresholds_;
  MppiPlanner mppi_;
  GraspSelector grasps_;  // on the external view's target
  // With views > 0, on the looked-at target (both contacts measured first,
  // pad contacts predicted): used once the target's looks are over.
  std::optional<GraspSelector> grasps_looked_;
  // The steps within the states that take several calls, each named for
  // what its call does next (the discrete command issued by the step
  // before, if any, has completed by then). Every transition starts the
  // new state at its first step.
  enum class ReachPhase { kOpenGripper, kMppiToPregrasp };
  enum class GraspPhase { kApproach, kClose, kCheckHeld, kBackOut, kRetryOrGiveUp };
  enum class LiftPhase { kLift, kSelectPlacements };
  enum class ReleasePhase { kLower, kOpen, kRetreat, kForgetObject };
  enum class LookPhase { kPlan, kMppiToView, kFused };
  struct Phases {
    ReachPhase reach = ReachPhase::kOpenGripper;
    GraspPhase grasp = GraspPhase::kApproach;
    LiftPhase lift = LiftPhase::kLift;
    ReleasePhase release = ReleasePhase::kLower;
    LookPhase look = LookPhase::kPlan;
  };
  // One step of the looks (PolicyOptions::views): true with *command while
  // looking, false once the looks of this target are over.
  absl::StatusOr<bool> StepLook(const PolicyObservation& obs, PolicyCommand* command);
  // With no target left in view: starts the move back to the start
  // configuration (false when there is none to make: off, done once
  // already, max_objects moved, already there, or nothing perceived), then
  // one MPPI step of it per call.
  bool StartClearView(const PolicyObservation& obs, const Perception& perception);
  // Takes perception's scene: the background and every object but
  // `target` (-1: none left out), the table's points and its plane.
  void TakeScene(const Perception& perception, int target);
  absl::StatusOr<PolicyCommand> StepClearView(const PolicyObservation& obs);
  // Makes the current target's looks due (look_when other than kAlways);
  // false when there are none to take: no views, or already due or over.
  bool WantLooks(const char* why);

  PolicyState state_ = PolicyState::kReach;
  Phases phases_;
  uint64_t next_id_ = 1, pending_ = 0;
  int no_progress_ = 0;
  int grasp_attempts_ = 0;
  double missed_width_ = 0;  // m, the fingers' width after the last missed grasp
  std::vector<Vec3> missed_axes_B_;  // closing axes of the target's missed grasps
  std::vector<float> scene_B_, table_B_;  // the target's scene without / the table's points
  double table_z_ = 0;  // m, the perceived table top's height in B
  int objects_done_ = 0, object_index_ = 0;
  std::vector<PolicyTransition> transitions_;
  std::vector<Vec3> done_places_B_;
  // With placed_share: voxel keys (placed_voxel_m) of every placed
  // object's cloud where it was put, and the held object's cloud in its
  // frame O.
  std::unordered_set<int64_t> placed_voxels_B_;
  // With placed_claims_nearest: where each placed object was put (its
  // selecting view's centroid) and its extent; the held object's extent.
  struct PlacedObject {
    Vec3 seen_at_B = Vec3::Zero();
    double radius_m = 0;
  };
  std::vector<PlacedObject> placed_;
  double held_radius_m_ = 0;
  // The straight descent after the placement reached (place_lower_to_m),
  // 0 when the object is released where it is.
  double lower_by_m_ = 0;
  std::vector<float> held_cloud_O_;
  // Whether a perceived centroid is the object put (or left) at done_B.
  bool IsSeenAt(const Vec3& centroid_B, const Vec3& done_B) const;
  bool OnAPlacedObject(const std::vector<float>& points_B) const;
  std::optional<panda::JointVector> start_q_;  // the first observation's configuration
  bool clearing_view_ = false;  // moving back to start_q_ to perceive again
  bool view_cleared_ = false;   // back there since the last target was found
  std::vector<int> done_sim_ids_;  // ObservedObject::sim_object_id of the objects left
  // With retry_left: the objects left without being moved, where they were
  // seen, and the current target's entry while it is being taken again.
  struct LeftObject {
    Vec3 seen_at_B = Vec3::Zero();
    int sim_object_id = -1;
    int placed_before = 0;  // objects_done_ when it was left
    int retries = 0;
  };
  std::vector<LeftObject> left_;
  std::optional<LeftObject> retrying_;
  // The entry of left_ an observed object is (-1: none).
  int LeftIndexOf(const ObservedObject& o) const;
  // The current target and what was planned for it.
  std::optional<ObservedObject> target_;
  Vec3 target_seen_at_B_ = Vec3::Zero();  // its centroid when selected: how later views match it
  Vec3 camera_B_ = Vec3::Zero();          // the camera the target was selected from
  int looks_done_ = 0;                    // looks tried at the current target
  bool looks_wanted_ = false;             // the current target's looks are due
  bool looks_over_ = false;
  std::vector<panda::JointVector> look_goals_;
  Aabb look_box_B_;  // the looks' volume: the target's extent when selected, grown
  Vec3 seen_O_ = Vec3::Zero();  // the selecting view's centroid in the held object's frame O
  std::vector<GraspPlan> grasp_plans_;
  std::optional<GraspPlan> grasp_;
  ObjectHandle held_;
  Pose X_HO_ = Pose::Identity(), X_BO_rest_ = Pose::Identity();
  std::vector<Placement> placements_;
  std::optional<MppiResult> last_mppi_;
};

}  // namespace scn::planning
